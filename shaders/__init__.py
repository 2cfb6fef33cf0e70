"""GLSL sources of curvepatch and their loader.

``load(name, defines={...})`` reads ``shaders/<name>`` and returns one source
string ready for the driver:

* ``#include "file"`` lines are replaced by the file's text. ``file`` is looked
  up relative to the including file's folder, then relative to this package's
  root (so ``#include "lib/bernstein.glsl"`` works from anywhere). Every file
  is included at most once per shader (an implicit ``#pragma once``); a file
  that includes itself through a chain is an error naming the chain.
* ``defines`` become ``#define NAME VALUE`` lines right after ``#version``.
* ``prelude``: generated GLSL (an expression curve's
  :meth:`geometry.ParametricCurve.glsl`) goes right after the defines, before
  the file's first line, as a file of its own in the ``#line`` numbering; it
  may ``#include`` package files but has no ``#version``. This is the one way
  generated code enters a shader.
* ``#line`` directives keep line numbers. Each file gets a number ``id``
  (the root file 0, includes 1, 2, ... in order of first inclusion) and its
  line ``n`` is announced as ``#line id * LINE_STRIDE + n id``. Drivers that
  print the source-string number (NVIDIA: ``3(12)``) and drivers that print
  only the line (Mesa: ``0:300012(5)``) can both be decoded back to
  ``(file, line)``; :func:`compile_program` and :func:`compile_compute`
  rewrite the driver's log into ``shaders/lib/x.glsl:12:5: error: ...``.

The result is a :class:`ShaderSource`, a ``str`` that also knows its files.
"""

from __future__ import annotations

import re
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

#: Folder of the shader sources (the package itself).
SHADER_ROOT = Path(__file__).resolve().parent

#: ``#line`` numbers are ``file_id * LINE_STRIDE + line`` (files stay below this many lines).
LINE_STRIDE = 100000

_INCLUDE = re.compile(r'^\s*#\s*include\b(.*)$')
_INCLUDE_ARGUMENT = re.compile(r'^\s*"([^"]+)"\s*(//.*)?$')
_VERSION = re.compile(r'^\s*#\s*version\b')
_COMMENT_OR_BLANK = re.compile(r'^\s*($|//|/\*|\*)')
_IDENTIFIER = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*$')


class ShaderError(ValueError):
    """A shader failed to load, compile or link; the message names file:line."""


@dataclass(frozen=True)
class ShaderLocation:
    """Where one diagnostic points: the original file (display name) and line."""

    file: str
    line: int


class ShaderSource(str):
    """Preprocessed GLSL (a ``str``) plus the files its ``#line`` ids refer to.

    ``files[i]`` is the display name of file id ``i`` (``shaders/...`` for the
    package's files). ``lines[k]`` is the :class:`ShaderLocation` of line
    ``k + 1`` of this string (``None`` for lines the loader generated).
    """

    files: tuple[str, ...]
    lines: tuple[ShaderLocation | None, ...]
    name: str

    def __new__(cls, text: str, name: str, files: tuple[str, ...], lines: tuple[ShaderLocation | None, ...]):
        obj = super().__new__(cls, text)
        obj.name = name
        obj.files = files
        obj.lines = lines
        return obj

    def locate(self, source_number: int, line: int) -> ShaderLocation | None:
        """Decode a driver's ``(source-string number, line)`` into the original file and line."""
        file_id, file_line = divmod(line, LINE_STRIDE)
        if file_id == 0 and 0 < source_number < len(self.files):
            file_id = source_number
        if file_id >= len(self.files):
            return None
        return ShaderLocation(self.files[file_id], file_line)

    def source_line(self, location: ShaderLocation) -> str | None:
        """Text of ``location`` as it appears in this source (for quoting in errors)."""
        text_lines = self.splitlines()
        for index, where in enumerate(self.lines):
            if where == location and index < len(text_lines):
                return text_lines[index]
        return None


def _display_name(path: Path) -> str:
    try:
        return "shaders/" + path.relative_to(SHADER_ROOT).as_posix()
    except ValueError:
        return str(path)


def _format_define(name: str, value) -> str:
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise ShaderError(f"defines: {name!r} is not a valid GLSL macro name (letters, digits, underscore)")
    if value is None or value is True:
        return f"#define {name}"
    if value is False:
        raise ShaderError(f"defines[{name!r}]: False is ambiguous; leave the name out to keep it undefined")
    text = str(value)
    if "\n" in text:
        raise ShaderError(f"defines[{name!r}]: the value must be one line, got {text!r}")
    return f"#define {name} {text}"


#: Storage-buffer bindings are ``#define CURVEPATCH_BINDING_<NAME> <n>`` lines of this file.
BINDINGS_FILE = "lib/buffers.glsl"
_BINDING = re.compile(r"^\s*#\s*define\s+CURVEPATCH_BINDING_([A-Z0-9_]+)\s+(\d+)\s*$", re.M)


def bindings() -> dict[str, int]:
    """Every storage-buffer binding of :data:`BINDINGS_FILE`, ``{"OUTPUT": 2, ...}`` (the GLSL names without
    the ``CURVEPATCH_BINDING_`` prefix), for the host code that binds those buffers."""
    return {name: int(number) for name, number in _BINDING.findall((SHADER_ROOT / BINDINGS_FILE).read_text())}


def binding(name: str) -> int:
    """The binding point ``CURVEPATCH_BINDING_<name>`` of :data:`BINDINGS_FILE` (e.g. ``binding("OUTPUT")``)."""
    table = bindings()
    if name not in table:
        raise ShaderError(f"binding: {name!r} is not one of {sorted(table)} in shaders/{BINDINGS_FILE}")
    return table[name]


class _Preprocessor:
    def __init__(self):
        self.files: list[str] = []
        self.file_ids: dict[str, int] = {}
        self.included: set[Path] = set()
        self.out_text: list[str] = []
        self.out_where: list[ShaderLocation | None] = []

    def emit(self, text: str, where: ShaderLocation | None) -> None:
        self.out_text.append(text)
        self.out_where.append(where)

    def file_id(self, display: str) -> int:
        if display not in self.file_ids:
            self.file_ids[display] = len(self.files)
            self.files.append(display)
        return self.file_ids[display]

    def line_directive(self, file_id: int, line: int) -> None:
        self.emit(f"#line {file_id * LINE_STRIDE + line} {file_id}", None)

    def resolve(self, target: str, including: Path | None, display: str, line: int) -> Path:
        candidates = []
        if including is not None:
            candidates.append((including.parent / target).resolve())
        candidates.append((SHADER_ROOT / target).resolve())
        for candidate in candidates:
            if candidate.is_file():
                return candidate
        searched = ", ".join(_display_name(c) for c in candidates)
        raise ShaderError(f'{display}:{line}: #include "{target}": file not found (searched {searched})')

    def header(self, defines: Mapping[str, object] | None, prelude: tuple[str, str] | None, stack: list[str]) -> None:
        """The root file's ``#define`` lines, then the ``(text, name)`` prelude as a file of its own."""
        for name, value in (defines or {}).items():
            self.emit(_format_define(name, value), None)
        if prelude is not None:
            text, name = prelude
            self.process(text, name, None, stack, None)

    def process(
        self, text: str, display: str, path: Path | None, stack: list[str], defines: Mapping[str, object] | None,
        prelude: tuple[str, str] | None = None,
    ) -> None:
        file_id = self.file_id(display)
        is_root = not stack
        stack = stack + [display]
        lines = text.splitlines()
        version_at = next((k for k, line in enumerate(lines, start=1) if _VERSION.match(line)), None)
        if is_root and version_at is not None:
            for k in range(version_at - 1):
                if not _COMMENT_OR_BLANK.match(lines[k]):
                    raise ShaderError(f"{display}:{version_at}: #version must come before any other line of code")
        else:
            if is_root:
                # A library file loaded on its own (no #version): defines go first.
                self.header(defines, prelude, stack)
            self.line_directive(file_id, 1)
        for number, line in enumerate(lines, start=1):
            where = ShaderLocation(display, number)
            if _VERSION.match(line):
                if not is_root:
                    raise ShaderError(f"{display}:{number}: #version in an included file; only the root shader has one")
                if number != version_at:
                    raise ShaderError(f"{display}:{number}: a second #version line")
                self.emit(line, where)
                self.header(defines, prelude, stack)
                self.line_directive(file_id, number + 1)
                continue
            match = _INCLUDE.match(line)
            if match is None:
                self.emit(line, where)
                continue
            argument = _INCLUDE_ARGUMENT.match(match.group(1))
            if argument is None:
                raise ShaderError(f'{display}:{number}: malformed #include; write #include "relative/path.glsl"')
            target_path = self.resolve(argument.group(1), path, display, number)
            target_display = _display_name(target_path)
            if target_display in stack:
                chain = " -> ".join(stack[stack.index(target_display) :] + [target_display])
                raise ShaderError(f"{display}:{number}: #include cycle: {chain}")
            if target_path in self.included:
                # Not the directive's text: moderngl would try to resolve it again.
                self.emit(f"// (already included: {argument.group(1)})", where)
                continue
            self.included.add(target_path)
            self.process(target_path.read_text(), target_display, target_path, stack, None)
            self.line_directive(file_id, number + 1)


def preprocess(text: str, name: str = "<string>", defines: Mapping[str, object] | None = None, path: Path | None = None,
               prelude: str | None = None, prelude_name: str = "<generated GLSL>") -> ShaderSource:
    """Resolve includes and inject ``defines`` and ``prelude`` into GLSL ``text`` (see the module doc).

    ``name`` is how errors refer to this text, ``prelude_name`` how they refer
    to the prelude; ``path`` (optional) is where relative includes are looked
    up from (else only the shader root).
    """
    if defines is not None and not isinstance(defines, Mapping):
        raise ShaderError(f"defines: expected a mapping name -> value, got {type(defines).__name__}")
    if prelude is not None and not isinstance(prelude, str):
        raise ShaderError(f"prelude: expected GLSL text (str), got {type(prelude).__name__}")
    processor = _Preprocessor()
    if path is not None:
        processor.included.add(path.resolve())
    processor.process(text, name, path, [], defines, None if prelude is None else (prelude, prelude_name))
    return ShaderSource("\n".join(processor.out_text) + "\n", name, tuple(processor.files), tuple(processor.out_where))


def shader_path(name: str) -> Path:
    """Absolute path of the package shader ``name`` (e.g. ``"tess/patch.tese"``)."""
    path = (SHADER_ROOT / name).resolve()
    if not path.is_file():
        raise ShaderError(f"shader {name!r}: no such file under {SHADER_ROOT}")
    return path


def load(name: str, defines: Mapping[str, object] | None = None, prelude: str | None = None,
         prelude_name: str = "<generated GLSL>") -> ShaderSource:
    """Preprocessed source of the package shader ``name`` with ``defines`` and the generated ``prelude`` injected."""
    path = shader_path(name)
    return preprocess(path.read_text(), _display_name(path), defines, path, prelude, prelude_name)


# -- compiling, with driver logs mapped back to the original files --------------------------------

#: moderngl's stage names in its error text -> keyword of ``ctx.program``.
_STAGES = ("vertex_shader", "tess_control_shader", "tess_evaluation_shader", "geometry_shader", "fragment_shader")

_LOG_PATTERNS = (
    # Mesa / Intel: "0:12(5): error: ..."
    re.compile(r"^(?P<source>\d+):(?P<line>\d+)\((?P<column>\d+)\):\s*(?P<message>.*)$"),
    # NVIDIA: "0(12) : error C0000: ..."
    re.compile(r"^(?P<source>\d+)\((?P<line>\d+)\)\s*:\s*(?P<message>.*)$"),
    # AMD and others: "ERROR: 0:12: ..."
    re.compile(r"^(?P<severity>ERROR|WARNING):\s*(?P<source>\d+):(?P<line>\d+):\s*(?P<message>.*)$"),
)


def _rewrite_log_line(line: str, source: ShaderSource) -> str:
    for pattern in _LOG_PATTERNS:
        match = pattern.match(line.strip())
        if match is None:
            continue
        where = source.locate(int(match.group("source")), int(match.group("line")))
        if where is None:
            return line
        groups = match.groupdict()
        column = f":{groups['column']}" if groups.get("column") else ""
        severity = f"{groups['severity'].lower()}: " if groups.get("severity") else ""
        text = f"{where.file}:{where.line}{column}: {severity}{match.group('message')}"
        quoted = source.source_line(where)
        return text + (f"\n    | {quoted.strip()}" if quoted and quoted.strip() else "")
    return line


def _rewrite_error(message: str, sources: Mapping[str, ShaderSource]) -> str:
    """moderngl's "GLSL Compiler failed\\n\\n<stage>\\n====\\n<log>" with each log line mapped back."""
    out = []
    stage: str | None = None
    for line in message.splitlines():
        stripped = line.strip()
        if stripped in sources:
            stage = stripped
            out.append(f"{stage} ({sources[stage].name})")
            continue
        if stage is not None and stripped and set(stripped) != {"="}:
            out.append(_rewrite_log_line(stripped, sources[stage]))
        elif stripped and set(stripped) != {"="}:
            out.append(stripped)
    return "\n".join(out)


def _as_source(stage: str, value, defines: Mapping[str, object] | None) -> ShaderSource:
    if isinstance(value, ShaderSource):
        if defines:
            raise ShaderError(f"{stage}: defines apply only to shader names; preprocess the source with them instead")
        return value
    if isinstance(value, str):
        return load(value, defines)
    raise ShaderError(f"{stage}: expected a shader name (e.g. 'tess/patch.tese') or a ShaderSource, got {type(value).__name__}")


_PROGRAM_CACHE: "weakref.WeakKeyDictionary[object, dict]" = weakref.WeakKeyDictionary()


def _cached(ctx, key, build):
    cache = _PROGRAM_CACHE.setdefault(ctx, {})
    program = cache.get(key)
    if program is None:
        program = build()
        cache[key] = program
    return program


def compile_program(
    ctx,
    *,
    vertex,
    fragment=None,
    geometry=None,
    tess_control=None,
    tess_evaluation=None,
    defines: Mapping[str, object] | None = None,
    varyings: tuple[str, ...] = (),
    cache: bool = True,
):
    """Link a moderngl ``Program`` from shader names (or :class:`ShaderSource`\\ s).

    Each stage is a package shader name such as ``"tess/patch.vert"``
    (preprocessed with ``defines``) or an already preprocessed source.
    Compile and link failures raise :class:`ShaderError` with every driver
    message rewritten to ``file:line:column: message`` of the original file.
    With ``cache`` (default) a program is built once per context and source set.
    """
    import moderngl

    stages = {
        "vertex_shader": vertex,
        "tess_control_shader": tess_control,
        "tess_evaluation_shader": tess_evaluation,
        "geometry_shader": geometry,
        "fragment_shader": fragment,
    }
    sources = {stage: _as_source(stage, value, defines) for stage, value in stages.items() if value is not None}

    def build():
        try:
            return ctx.program(**{stage: str(text) for stage, text in sources.items()}, varyings=tuple(varyings))
        except moderngl.Error as exc:
            raise ShaderError(_rewrite_error(str(exc), sources)) from None

    if not cache:
        return build()
    key = ("program", tuple((stage, str(text)) for stage, text in sources.items()), tuple(varyings))
    return _cached(ctx, key, build)


def compile_compute(ctx, shader, defines: Mapping[str, object] | None = None, cache: bool = True):
    """A moderngl ``ComputeShader`` from a shader name or :class:`ShaderSource` (errors as in :func:`compile_program`)."""
    import moderngl

    source = _as_source("compute_shader", shader, defines)

    def build():
        try:
            return ctx.compute_shader(str(source))
        except moderngl.Error as exc:
            raise ShaderError(_rewrite_error(str(exc), {"compute_shader": source})) from None

    if not cache:
        return build()
    return _cached(ctx, ("compute", str(source)), build)
