"""The GLSL loader: includes (once-only, relative and root lookup, cycles), defines, #line mapping of errors."""

from __future__ import annotations

import re

import numpy as np
import pytest

from curvepatch import shaders
from curvepatch.shaders import LINE_STRIDE, ShaderError, ShaderLocation, compile_compute, compile_program, preprocess


@pytest.fixture()
def shader_tree(tmp_path, monkeypatch):
    """A private shader root with a small include graph."""
    root = tmp_path / "shaders"
    (root / "lib").mkdir(parents=True)
    (root / "kernels").mkdir()
    (root / "lib" / "base.glsl").write_text("// base\nfloat base_value() { return 2.0; }\n")
    (root / "lib" / "twice.glsl").write_text(
        '#include "base.glsl"\n// twice: includes base relative to lib/\nfloat twice() { return 2.0 * base_value(); }\n'
    )
    (root / "lib" / "broken.glsl").write_text(
        "// a library function with a typo on line 3\nfloat broken() {\n    return undeclared_name;\n}\n"
    )
    (root / "lib" / "cycle_a.glsl").write_text('#include "cycle_b.glsl"\n')
    (root / "lib" / "cycle_b.glsl").write_text('// b\n#include "lib/cycle_a.glsl"\n')
    (root / "kernels" / "main.comp").write_text(
        "#version 430\n"
        '#include "lib/base.glsl"\n'
        '#include "lib/twice.glsl"\n'
        '#include "lib/base.glsl"\n'
        "layout(local_size_x = 1) in;\n"
        "layout(std430, binding = 0) buffer Out { float values[]; };\n"
        "void main() { values[0] = twice() + float(SCALE); }\n"
    )
    (root / "kernels" / "broken.comp").write_text(
        "#version 430\n"
        "// line 2\n"
        '#include "lib/broken.glsl"\n'
        "layout(local_size_x = 1) in;\n"
        "void main() { float x = broken(); }\n"
    )
    (root / "kernels" / "broken_main.comp").write_text(
        "#version 430\nlayout(local_size_x = 1) in;\n\nvoid main() {\n    float y = not_declared_here;\n}\n"
    )
    monkeypatch.setattr(shaders, "SHADER_ROOT", root.resolve())
    return root


def test_include_once_and_relative_lookup(shader_tree):
    source = shaders.load("kernels/main.comp", defines={"SCALE": 3})
    assert source.count("float base_value()") == 1  # included three times, emitted once
    assert source.count("float twice()") == 1
    assert source.files == ("shaders/kernels/main.comp", "shaders/lib/base.glsl", "shaders/lib/twice.glsl")


def test_defines_follow_version(shader_tree):
    source = shaders.load("kernels/main.comp", defines={"SCALE": 3, "FLAG": None})
    lines = source.splitlines()
    assert lines[0] == "#version 430"
    assert lines[1:3] == ["#define SCALE 3", "#define FLAG"]
    assert lines[3] == "#line 2 0"  # back to line 2 of the root file


def test_line_directives_map_every_line_back(shader_tree):
    source = shaders.load("kernels/main.comp", defines={"SCALE": 1})
    text_lines = source.splitlines()
    originals = {
        name: (shader_tree / name.removeprefix("shaders/")).read_text().splitlines() for name in source.files
    }
    # Re-derive each line's location from the #line directives alone, as a driver does.
    current_file, current_line = 0, 1
    for text, where in zip(text_lines, source.lines):
        match = re.match(r"#line (\d+) (\d+)$", text)
        if match:
            encoded, file_id = int(match.group(1)), int(match.group(2))
            assert encoded // LINE_STRIDE == file_id
            current_file, current_line = file_id, encoded % LINE_STRIDE
            continue
        if where is not None:
            assert where == ShaderLocation(source.files[current_file], current_line)
            original = originals[where.file][where.line - 1]
            assert text == original or text.startswith("// (already included: ")
        current_line += 1


def test_cycle_names_the_chain(shader_tree):
    with pytest.raises(ShaderError, match=r"#include cycle: shaders/lib/cycle_a\.glsl -> shaders/lib/cycle_b\.glsl -> shaders/lib/cycle_a\.glsl"):
        shaders.load("lib/cycle_a.glsl")


def test_missing_include_names_file_and_line(shader_tree):
    (shader_tree / "kernels" / "missing.comp").write_text('#version 430\n\n#include "lib/nowhere.glsl"\n')
    with pytest.raises(ShaderError, match=r'shaders/kernels/missing\.comp:3: #include "lib/nowhere\.glsl": file not found'):
        shaders.load("kernels/missing.comp")


def test_bad_defines_are_rejected(shader_tree):
    with pytest.raises(ShaderError, match="not a valid GLSL macro name"):
        shaders.load("kernels/main.comp", defines={"2BAD": 1})
    with pytest.raises(ShaderError, match="one line"):
        shaders.load("kernels/main.comp", defines={"X": "1\n#define Y"})


def test_version_rules(shader_tree):
    (shader_tree / "lib" / "versioned.glsl").write_text("#version 430\n")
    (shader_tree / "kernels" / "inc_version.comp").write_text('#version 430\n#include "lib/versioned.glsl"\n')
    with pytest.raises(ShaderError, match=r"shaders/lib/versioned\.glsl:1: #version in an included file"):
        shaders.load("kernels/inc_version.comp")
    (shader_tree / "kernels" / "late_version.comp").write_text("float x;\n#version 430\n")
    with pytest.raises(ShaderError, match="#version must come before"):
        shaders.load("kernels/late_version.comp")


def test_compiled_kernel_runs(shader_tree, gl_context):
    shader = compile_compute(gl_context, "kernels/main.comp", defines={"SCALE": 5}, cache=False)
    buffer = gl_context.buffer(np.full(1, np.nan, dtype=np.float32).tobytes())
    buffer.bind_to_storage_buffer(0)
    shader.run(1)
    gl_context.memory_barrier()
    assert np.frombuffer(buffer.read(), dtype=np.float32)[0] == 2.0 * 2.0 + 5.0


def test_error_in_included_file_names_original_line(shader_tree, gl_context):
    with pytest.raises(ShaderError) as caught:
        compile_compute(gl_context, "kernels/broken.comp", cache=False)
    message = str(caught.value)
    assert re.search(r"^shaders/lib/broken\.glsl:3:\d+: error: .*undeclared_name", message, re.M), message
    assert "| return undeclared_name;" in message


def test_error_in_root_file_names_original_line(shader_tree, gl_context):
    with pytest.raises(ShaderError) as caught:
        compile_compute(gl_context, "kernels/broken_main.comp", cache=False)
    assert re.search(r"^shaders/kernels/broken_main\.comp:5:\d+: error: .*not_declared_here", str(caught.value), re.M)


def test_program_error_names_stage_and_file(gl_context):
    vertex = preprocess("#version 430\nvoid main() { gl_Position = vec4(0.0); }\n", name="<vertex>")
    fragment = preprocess("#version 430\nout vec4 color;\n\nvoid main() { color = vec4(missing_value); }\n", name="<fragment>")
    with pytest.raises(ShaderError) as caught:
        compile_program(gl_context, vertex=vertex, fragment=fragment, cache=False)
    message = str(caught.value)
    assert "fragment_shader (<fragment>)" in message
    assert re.search(r"^<fragment>:4:\d+: error: .*missing_value", message, re.M), message


def test_driver_log_formats_are_decoded():
    source = preprocess('#version 430\n#include "lib/precision.glsl"\nvoid main() {}\n', name="<k>")
    file_id = source.files.index("shaders/lib/precision.glsl")
    encoded = file_id * LINE_STRIDE + 7
    for log in (f"0:{encoded}(3): error: x", f"{file_id}(7) : error C0000: x", f"ERROR: 0:{encoded}: x"):
        rewritten = shaders._rewrite_log_line(log, source)
        assert rewritten.startswith("shaders/lib/precision.glsl:7"), (log, rewritten)


def test_program_cache_returns_same_object(gl_context):
    source = preprocess(
        "#version 430\nlayout(local_size_x = 1) in;\nlayout(std430, binding = 0) buffer B { float v[]; };\n"
        "void main() { v[0] = 1.0; }\n",
        name="<cached>",
    )
    assert compile_compute(gl_context, source) is compile_compute(gl_context, source)


def test_prelude_follows_the_defines_and_maps_its_lines(shader_tree):
    prelude = '#include "lib/base.glsl"\nfloat generated() { return 7.0; }\n'
    source = shaders.load("kernels/main.comp", defines={"SCALE": 3}, prelude=prelude, prelude_name="<curve GLSL>")
    lines = source.splitlines()
    assert lines[:2] == ["#version 430", "#define SCALE 3"]
    generated = lines.index("float generated() { return 7.0; }")
    assert source.lines[generated] == ShaderLocation("<curve GLSL>", 2)
    # The prelude's include counts for the file: the root's own includes of lib/base.glsl are skipped.
    assert source.count("float base_value()") == 1 and source.index("float base_value()") < source.index("float generated()")
    assert source.index("float generated()") < source.index("float twice()")
    assert source.files[:2] == ("shaders/kernels/main.comp", "<curve GLSL>")
    with pytest.raises(ShaderError, match=r"<curve GLSL>:1: #version in an included file"):
        shaders.load("kernels/main.comp", prelude="#version 430\n", prelude_name="<curve GLSL>")
    with pytest.raises(ShaderError, match="prelude: expected GLSL text"):
        shaders.load("kernels/main.comp", prelude=3)


def test_prelude_errors_name_the_generated_line(shader_tree, gl_context):
    with pytest.raises(ShaderError) as caught:
        compile_compute(gl_context, shaders.load("kernels/main.comp", {"SCALE": 1}, prelude="// one\nfloat bad() { return nope; }\n",
                                                 prelude_name="<generated>"), cache=False)
    assert re.search(r"^<generated>:2:\d+: error: .*nope", str(caught.value), re.M), str(caught.value)


_SHADER_SUFFIXES = {".glsl", ".vert", ".tesc", ".tese", ".geom", ".frag", ".comp"}


def _package_shaders():
    return sorted(p for p in shaders.SHADER_ROOT.rglob("*") if p.suffix in _SHADER_SUFFIXES)


def test_every_storage_binding_is_a_buffers_glsl_constant():
    """One home for the binding points: lib/buffers.glsl's constants, distinct numbers, each used by name
    (never a literal number) in every shader, and read by the host with shaders.binding()."""
    table = shaders.bindings()
    assert {"PRIMITIVES", "CONTROL_POINTS", "OUTPUT", "SAMPLE_PRIMITIVES", "SAMPLE_PARAMETERS"} <= set(table)
    assert len(set(table.values())) == len(table), table
    assert shaders.binding("OUTPUT") == table["OUTPUT"]
    with pytest.raises(ShaderError, match="binding: 'NOPE' is not one of"):
        shaders.binding("NOPE")
    declarations = 0
    for path in _package_shaders():
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            match = re.search(r"\bbinding\s*=\s*(\w+)", line)
            if match is None:
                continue
            declarations += 1
            name = match.group(1)
            assert name.startswith("CURVEPATCH_BINDING_") and name.removeprefix("CURVEPATCH_BINDING_") in table, (
                f"{path.relative_to(shaders.SHADER_ROOT)}:{number}: binding {name} is not a lib/buffers.glsl constant")
    assert declarations >= 10


def test_render_holds_render_stages_only():
    """shaders/render/ holds the render stages and their includes; compute kernels live in compute/."""
    render = shaders.SHADER_ROOT / "render"
    assert not sorted(render.glob("*.comp")) and not sorted(render.glob("*.tese")) and not sorted(render.glob("*.tesc"))
    assert {p.name for p in (shaders.SHADER_ROOT / "compute").glob("mesh_*.comp")} == {
        "mesh_curves.comp", "mesh_parametric.comp", "mesh_patches.comp"}
