"""A plain `pip install .` ships one namespace, `curvepatch`, with every module, shader and data file
(an editable install would hide gaps)."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: repository folders that are subpackages of the curvepatch namespace
SHIPPED = ("geometry", "renderer", "shaders", "benchmarks")
DATA_SUFFIXES = {".py", ".glsl", ".vert", ".tesc", ".tese", ".geom", ".frag", ".comp", ".json", ".txt", ".bpt", ".sh"}


def _wheel_names(tmp_path) -> set[str]:
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True, capture_output=True, cwd=tmp_path,
    )
    wheel = next(tmp_path.glob("curvepatch-*.whl"))
    return set(zipfile.ZipFile(wheel).namelist())


def test_wheel_is_one_namespace_with_every_source_shader_and_data_file(tmp_path):
    shipped = _wheel_names(tmp_path)
    expected = {"curvepatch/__init__.py"} | {
        "curvepatch/" + path.relative_to(ROOT).as_posix()
        for top in SHIPPED
        for path in (ROOT / top).rglob("*")
        if path.is_file() and path.suffix in DATA_SUFFIXES and "__pycache__" not in path.parts
    }
    missing = sorted(expected - shipped)
    assert not missing, f"pip install . would leave out: {missing[:10]}"
    tops = {name.split("/")[0] for name in shipped}
    assert tops == {"curvepatch", "curvepatch-0.1.0.dist-info"}, f"site-packages would get more than curvepatch: {tops}"


def test_every_python_package_folder_is_listed_in_the_packaging():
    """pyproject.toml lists the subpackages by name (the top level is mapped, not found): none is forgotten."""
    block = re.search(r"^packages = \[(.*?)\]", (ROOT / "pyproject.toml").read_text(), flags=re.S | re.M).group(1)
    listed = set(re.findall(r'"([\w.]+)"', block))
    found = {"curvepatch"} | {
        "curvepatch." + ".".join(init.parent.relative_to(ROOT).parts)
        for top in SHIPPED
        for init in (ROOT / top).rglob("__init__.py")
    }
    assert found == listed


def test_import_curvepatch_loads_no_gl_and_reexports_the_everyday_api():
    code = (
        "import sys, curvepatch as cp\n"
        "assert 'moderngl' not in sys.modules and 'curvepatch.renderer' not in sys.modules\n"
        "from curvepatch import geometry, renderer, shaders\n"
        "assert cp.BezierCurve is geometry.BezierCurve and cp.Scene is renderer.Scene\n"
        "assert cp.render is renderer.render and cp.GpuEvaluator is renderer.GpuEvaluator\n"
        "assert 'moderngl' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd="/")


def test_no_module_imports_a_subpackage_outside_the_namespace():
    """`import geometry` from the repository root would load a second copy of the package beside curvepatch's."""
    pattern = re.compile(r"^\s*(from|import) (geometry|renderer|shaders|benchmarks)\b", flags=re.M)
    offenders = [
        f"{path.relative_to(ROOT)}:{source[:match.start()].count(chr(10)) + 1}"
        for path in ROOT.rglob("*.py")
        if ".venv" not in path.parts and "build" not in path.parts
        for source in [path.read_text(encoding="utf-8")]
        for match in pattern.finditer(source)
    ]
    assert not offenders, f"use curvepatch.<subpackage> (or a relative import): {offenders[:10]}"
