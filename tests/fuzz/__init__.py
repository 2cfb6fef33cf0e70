"""Fuzzing the inputs a user controls: scene JSON, patch files and curve expressions.

Hypothesis strategies generate inputs two ways: structure-aware (valid
objects taken from the shipped examples and the scene-format document, then
mutated at a JSON path: an extreme number, a wrong type, a deleted key, a
repeated element, another object kind) and byte-level (bytes flipped,
inserted, deleted, duplicated or cut off the serialized text).
A "scale" mutation multiplies every number of a subtree, keeping it well-typed
but extreme (1e150, 1e-150, 0, -1).

Every case goes through :func:`run_case`, which loads it (``Scene.loads`` /
``PatchSet.loads``), renders a tiny image into a temporary directory and
classifies the outcome. The property is: a valid image or a documented error
(:data:`DOCUMENTED`), within :data:`CASE_SECONDS`, leaving no file behind.
The outcomes that break it are ``traceback`` (any other exception), ``hang``
(over the time limit) and ``leftover`` (a stray file, e.g. a temporary PNG);
``blank`` (a scene with objects and a fitted camera drawn as background only)
and ``warning`` (a Python warning printed on the way) are counted too.

``tests/test_fuzz.py`` runs a sample in CI; ``python -m tests.fuzz --minutes 30``
runs the long campaign (see docs/reliability.md).
"""

from __future__ import annotations

import contextlib
import json
import re
import signal
import subprocess
import sys
import time
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

from hypothesis import strategies as st

from curvepatch.geometry import GeometryError, PatchSet, tea_set_path
from curvepatch.renderer.gpu.context import ContextError
from curvepatch.renderer.scene.scene import PIPELINES, Scene, SceneError

ROOT = Path(__file__).resolve().parents[2]

#: The error types the public API documents (DomainError and ExpressionError are GeometryErrors).
DOCUMENTED = (GeometryError, SceneError, ContextError)

#: Seconds one in-process case (load + tiny render) may take before it counts as a hang.
CASE_SECONDS = 20.0
#: Seconds one command-line case may take (it starts a Python process and a GL context).
CLI_SECONDS = 60.0
#: The tiny render: width, height, samples.
TINY = (24, 16, 1)

#: Outcomes that break the property (the rest: "image", "error", "blank", "warning").
FAILURES = ("traceback", "hang", "leftover")


@dataclass(frozen=True)
class Outcome:
    """What one case did: ``kind`` (image, error, blank, warning, traceback, hang, leftover) and a
    one-line ``detail`` (the error message, the traceback's last line, the stray file names)."""

    kind: str
    detail: str = ""

    @property
    def failed(self) -> bool:
        return self.kind in FAILURES


class Hang(BaseException):
    """Raised by the case timer: the case ran past its time limit."""


@contextlib.contextmanager
def time_limit(seconds: float):
    """Raise :class:`Hang` in the main thread after ``seconds`` (SIGALRM; a no-op elsewhere)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        raise Hang()

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


# -- seeds: valid objects and files ------------------------------------------------------------------


def _doc_objects() -> list[dict]:
    """Every object of every ``json`` block of docs/scene-format.md that parses."""
    text = (ROOT / "docs" / "scene-format.md").read_text(encoding="utf-8")
    objects = []
    for block in re.findall(r"```json\n(.*?)```", text, flags=re.S):
        try:
            data = json.loads(block)
        except json.JSONDecodeError:
            continue
        if isinstance(data, dict) and isinstance(data.get("objects"), list):
            objects += [o for o in data["objects"] if isinstance(o, dict) and "path" not in o]
    return objects


def _example_objects() -> list[dict]:
    objects = []
    for path in sorted((ROOT / "renderer" / "scene" / "examples").glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        objects += [o for o in data["objects"] if "path" not in o]
    return objects


def _small(obj: dict) -> bool:
    """Objects cheap enough to render many times (hair with thousands of strands is not)."""
    return obj.get("type") != "hair" or int(obj.get("count", 1000)) <= 200


SEED_OBJECTS: list[dict] = [o for o in _doc_objects() + _example_objects() if _small(o)]

#: The built-in teacup patch file (26 patches), the seed of patch-file mutations.
PATCH_TEXT = tea_set_path("teacup").read_text(encoding="ascii")

#: Curve expressions: the grammar's pieces and hostile tokens (code, attribute access, huge powers).
EXPRESSION_ATOMS = ("t", "1", "0", "2.5", "pi", "e", "1e308", "1e-320", "-t", "(t - 0.1234567)", "t^2", "9^9^9")
HOSTILE_ATOMS = ("__import__('os')", "t.real", "[1]", "lambda: 1", "x", "sin", "'a'", "1e", "")
EXPRESSION_FUNCTIONS = ("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "pow")
HOSTILE_FUNCTIONS = ("eval", "open", "")
EXPRESSION_OPERATORS = ("+", "-", "*", "/", "^")
HOSTILE_OPERATORS = ("**", "%", ",", "")

#: Values a structural mutation puts at a JSON path.
NASTY = [0, -1, 1, 2, 3, 1000, 10**6, 10**9, 10**30, 10**400, 1e308, -1e308, 1e-300, 5e-324, -0.0, 0.5,
         float("inf"), float("-inf"), float("nan"), True, False, None, "", "x", "nan", "1e308", "2*pi",
         "a" * 300, [], {}, [0], [0, 0], [0, 0, 0], [[0, 0], [0, 0]], [1e308, 0], [1e308, 1e308, 1e308],
         [[1e200, 0], [1, 1], [2, 0]], {"type": "bezier"}, "sphere", "uniform"]


#: Top-level entries a generated scene may carry (valid, and a few at the edge of their ranges).
CAMERAS = ({"azimuth_deg": 30, "elevation_deg": 20}, {"projection": "orthographic"},
           {"eye": [0, 0, 5], "target": [0, 0, 0]}, {"fov_deg": 1e-300}, {"margin": 0.49}, {"fit": False},
           {"near": 1e-300, "far": 1e300}, {"eye": [0, 0, 1e300]})
SETTINGS = ({"tolerance_px": 0.01}, {"tessellation": "uniform", "uniform_level": 256}, {"samples": 8},
            {"tolerance_px": 16}, {"pipeline": "cpu"}, {"tessellation": "uniform", "uniform_level": 1},
            {"tolerance_px": 1e-300})
BACKGROUNDS = ({"type": "transparent"}, {"type": "gradient", "top": "#000", "bottom": "#FFF", "vignette": 1},
               "black")

# -- strategies ----------------------------------------------------------------------------------


#: Factors a "scale" mutation multiplies every number of a subtree by (keeps it well-typed, makes it extreme).
SCALES = (0.0, -1.0, 1e-8, 1e8, 1e150, 1e-150, 3.0)


def _scaled(value, factor: float):
    """``value`` (a JSON tree) with every number (not bool) multiplied by ``factor``."""
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        try:
            return value * factor
        except OverflowError:  # an integer beyond float64 (10**400) stays as it is
            return value
    if isinstance(value, list):
        return [_scaled(v, factor) for v in value]
    if isinstance(value, dict):
        return {k: _scaled(v, factor) for k, v in value.items()}
    return value


@st.composite
def json_paths_mutated(draw, value, depth: int = 0):
    """``value`` (a JSON tree) with one structural mutation at a path drawn into it (never the whole tree:
    the top level is always descended into; each level below stops there with probability 1/3)."""
    descend = depth == 0 or draw(st.integers(0, 2)) > 0
    if isinstance(value, dict) and value and depth < 6 and descend:
        key = draw(st.sampled_from(sorted(value)))
        action = draw(st.sampled_from(("descend", "descend", "delete", "replace", "rename", "scale")))
        out = dict(value)
        if action == "scale":
            out[key] = _scaled(value[key], draw(st.sampled_from(SCALES)))
        elif action == "descend":
            out[key] = draw(json_paths_mutated(value[key], depth + 1))
        elif action == "delete":
            del out[key]
        elif action == "replace":
            out[key] = draw(st.sampled_from(NASTY))
        else:
            out[key + draw(st.sampled_from(("_", "s", "X")))] = out.pop(key)
        return out
    if isinstance(value, list) and value and depth < 6 and descend:
        index = draw(st.integers(0, len(value) - 1))
        action = draw(st.sampled_from(("descend", "descend", "delete", "replace", "repeat", "append", "scale")))
        out = list(value)
        if action == "scale":
            out[index] = _scaled(value[index], draw(st.sampled_from(SCALES)))
        elif action == "descend":
            out[index] = draw(json_paths_mutated(value[index], depth + 1))
        elif action == "delete":
            del out[index]
        elif action == "replace":
            out[index] = draw(st.sampled_from(NASTY))
        elif action == "repeat":
            out[index:index + 1] = [value[index]] * draw(st.sampled_from((2, 3, 50)))
        else:
            out.append(draw(st.sampled_from(NASTY)))
        return out
    return draw(st.sampled_from(NASTY))


def expressions(max_depth: int = 3):
    """Expression strings from the grammar's pieces and hostile tokens, nested up to ``max_depth``."""
    atom = (st.sampled_from(EXPRESSION_ATOMS) | st.sampled_from(EXPRESSION_ATOMS)
            | st.floats(allow_nan=False, allow_infinity=False).map(repr) | st.sampled_from(HOSTILE_ATOMS))
    operator = st.sampled_from(EXPRESSION_OPERATORS) | st.sampled_from(EXPRESSION_OPERATORS) | st.sampled_from(
        HOSTILE_OPERATORS)
    function = st.sampled_from(EXPRESSION_FUNCTIONS) | st.sampled_from(EXPRESSION_FUNCTIONS) | st.sampled_from(
        HOSTILE_FUNCTIONS)
    return st.recursive(
        atom,
        lambda inner: st.one_of(
            st.tuples(inner, operator, inner).map(lambda p: f"{p[0]} {p[1]} {p[2]}"),
            st.tuples(function, inner).map(lambda p: f"{p[0]}({p[1]})"),
            st.tuples(inner, inner).map(lambda p: f"pow({p[0]}, {p[1]})"),
            inner.map(lambda s: f"({s})"),
            st.tuples(inner, st.sampled_from(("(", ")", "-", "^"))).map(lambda p: p[1] + p[0]),
        ),
        max_leaves=2 ** max_depth,
    )


@st.composite
def parametric_objects(draw):
    """A ``parametric`` object with generated ``x``/``y`` (and sometimes ``z``) expressions and domain."""
    obj = {"type": "parametric", "x": draw(expressions()), "y": draw(expressions())}
    if draw(st.booleans()):
        obj["z"] = draw(expressions())
    if draw(st.booleans()):
        obj["domain"] = draw(st.sampled_from(([0, 1], [0, "2*pi"], [1, 0], [0, 0], [0, 1e308], [-1e308, 1e308],
                                              [0, "1/0"], ["pi", "pi"], [0, "sqrt(-1)"])))
    return obj


@st.composite
def scenes(draw):
    """Scene JSON text: 1 to 3 seed objects (or generated parametric curves), mutated 0 to 3 times at a
    JSON path, sometimes with a camera, settings or background; some texts also mutated at the byte level."""
    count = draw(st.integers(1, 3))
    seed = st.sampled_from(SEED_OBJECTS)
    objects = [draw(st.one_of(seed, seed, seed, parametric_objects())) for _ in range(count)]
    data: dict = {"version": 1, "objects": objects}
    if draw(st.integers(0, 3)) == 0:
        data["camera"] = draw(st.sampled_from(CAMERAS))
    if draw(st.integers(0, 3)) == 0:
        data["settings"] = draw(st.sampled_from(SETTINGS))
    if draw(st.integers(0, 5)) == 0:
        data["background"] = draw(st.sampled_from(BACKGROUNDS))
    for _ in range(draw(st.integers(0, 3))):
        if draw(st.integers(0, 4)) == 0:  # the top level (camera, settings, keys) one time in five
            data = draw(json_paths_mutated(data))
        elif isinstance(data.get("objects"), list) and data["objects"]:
            index = draw(st.integers(0, len(data["objects"]) - 1))
            data["objects"][index] = draw(json_paths_mutated(data["objects"][index]))
    text = json.dumps(data)
    if draw(st.integers(0, 5)) == 0:
        text = draw(byte_mutated(text.encode())).decode("utf-8", errors="replace")
    return text


@st.composite
def byte_mutated(draw, data: bytes):
    """``data`` with 1 to 4 byte-level edits: flip, insert, delete, duplicate a slice, or cut the end."""
    out = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        if not out:
            break
        at = draw(st.integers(0, 2**20)) % len(out)  # wide range then folded: less bias to the first byte
        action = draw(st.sampled_from(("flip", "insert", "delete", "duplicate", "truncate")))
        if action == "flip":
            out[at] ^= 1 << draw(st.integers(0, 7))
        elif action == "insert":
            out[at:at] = draw(st.binary(min_size=1, max_size=8) | st.sampled_from((b"[", b"{", b"\x00", b"1e999",
                                                                                     b"-", b'"', b"\n")))
        elif action == "delete":
            del out[at:at + draw(st.integers(1, 16))]
        elif action == "duplicate":
            out[at:at] = out[at:at + draw(st.integers(1, 64))]
        else:
            del out[at:]
    return bytes(out)


def _patch_lines_mutated(draw, text: str) -> str:
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(("count", "field", "delete", "duplicate")))
        if action == "count":
            at = draw(st.sampled_from((0, next(i for i, line in enumerate(lines[1:], 1) if "," not in line))))
            lines[at] = str(draw(st.sampled_from((0, -1, 1, 2, 10**9, 10**20, 10**400))))
        elif action == "field":
            fields = re.split(r"\s*,\s*|\s+", lines[at].strip())
            k = draw(st.integers(0, len(fields) - 1))
            fields[k] = draw(st.sampled_from(("0", "-1", "1e308", "nan", "inf", "99999", "10e400", "x", "",
                                              "1" * 5000)))
            lines[at] = ",".join(fields)
        elif action == "delete":
            del lines[at]
        else:
            lines.insert(at, lines[at])
    return "\n".join(lines) + "\n"


@st.composite
def patch_texts(draw):
    """Patch-file text: the teacup's, mutated by lines (counts, fields, deleted or repeated lines) or bytes."""
    if draw(st.booleans()):
        return _patch_lines_mutated(draw, PATCH_TEXT)
    return draw(byte_mutated(PATCH_TEXT.encode())).decode("utf-8", errors="replace")


# -- running a case ------------------------------------------------------------------------------


def _last_line(exc: BaseException) -> str:
    lines = traceback.format_exception_only(type(exc), exc)
    return (lines[-1].strip() if lines else type(exc).__name__)[:300]


def _leftovers(directory: Path, expected: set[str]) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name not in expected)


def _blank(image) -> bool:
    flat = image.reshape(-1, image.shape[-1])
    return bool((flat == flat[0]).all())


def run_case(kind: str, text: str, directory: Path, pipeline: str = "tessellation", ctx=None) -> Outcome:
    """Load ``text`` as a ``kind`` ("scene" or "patches") and render it tiny into ``directory/out.png``.

    ``directory`` must be empty; it is emptied again afterwards. ``ctx``: the GL context to draw with
    (default: the process's cached one).
    """
    from curvepatch.renderer.output.offscreen import get_context, render_png
    from curvepatch.renderer.scene.builtin import patch_file_scene

    source = directory / ("case.json" if kind == "scene" else "case.txt")
    source.write_text(text, encoding="utf-8", errors="surrogatepass")
    output = directory / "out.png"
    width, height, samples = TINY
    outcome = None
    try:
        with warnings.catch_warnings(record=True) as caught, time_limit(CASE_SECONDS):
            warnings.simplefilter("always")
            try:
                if kind == "scene":
                    scene = Scene.load(source)
                else:
                    PatchSet.load(source)
                    scene = patch_file_scene(source)
                render_png(scene, output, width, height, samples, pipeline, ctx=ctx or get_context())
            except DOCUMENTED as exc:
                outcome = Outcome("error", _last_line(exc))
        if outcome is None:
            from PIL import Image
            import numpy as np

            with Image.open(output) as png:
                png.load()
                image = np.asarray(png)
            if image.shape[:2] != (height, width):
                outcome = Outcome("traceback", f"image of shape {image.shape}, expected {height}x{width}")
            elif _blank(image) and scene.objects and "camera" not in _top_keys(text):
                outcome = Outcome("blank", f"{len(scene.objects)} object(s) drawn as background only")
            else:
                outcome = Outcome("image")
        if caught and outcome.kind in ("image", "error"):
            outcome = Outcome("warning", f"{caught[0].category.__name__}: {str(caught[0].message)[:200]}")
    except Hang:
        outcome = Outcome("hang", f"over {CASE_SECONDS:g} s")
    except MemoryError as exc:
        outcome = Outcome("traceback", _last_line(exc))
    except Exception as exc:  # noqa: BLE001 - anything undocumented is the finding
        outcome = Outcome("traceback", _last_line(exc))
    stray = _leftovers(directory, {source.name, output.name})
    for path in directory.iterdir():
        path.unlink()
    if stray and not outcome.failed:
        outcome = Outcome("leftover", ", ".join(stray))
    return outcome


def _top_keys(text: str) -> set[str]:
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        return set()
    return set(data) if isinstance(data, dict) else set()


def run_cli_case(text: str, directory: Path, pipeline: str = "tessellation") -> Outcome:
    """``curvepatch render case.json -o out.png`` at the tiny size in a fresh process: exit 0 with a PNG,
    or exit 2 with one ``error:`` line (plus, for an expression, the excerpt and its caret) and no
    traceback or warning ("warning" otherwise); no file but the input and output left."""
    source = directory / "case.json"
    source.write_text(text, encoding="utf-8", errors="surrogatepass")
    width, height, samples = TINY
    command = [sys.executable, "-m", "curvepatch.renderer.cli", "render", str(source), "-o", "out.png",
               "--width", str(width), "--height", str(height), "--samples", str(samples), "--pipeline", pipeline]
    try:
        result = subprocess.run(command, cwd=directory, capture_output=True, text=True, timeout=CLI_SECONDS)
    except subprocess.TimeoutExpired:
        outcome = Outcome("hang", f"over {CLI_SECONDS:g} s")
    else:
        err = result.stderr.strip()
        if "Traceback" in err or result.returncode not in (0, 2):
            outcome = Outcome("traceback", f"exit {result.returncode}: {err.splitlines()[-1] if err else ''}"[:300])
        elif result.returncode == 2:
            # One error line; an expression error adds the expression and a caret under the column (3 lines).
            lines = err.splitlines()
            clean = (lines[0].startswith("curvepatch render: error: ") and len(lines) <= 3
                     and not any("Warning" in line for line in lines))
            outcome = Outcome("error" if clean else "warning", err[:300])
        elif not (directory / "out.png").is_file():
            outcome = Outcome("traceback", "exit 0 without an output file")
        else:
            outcome = Outcome("image")
    stray = _leftovers(directory, {"case.json", "out.png"})
    for path in directory.iterdir():
        path.unlink()
    if stray and not outcome.failed:
        outcome = Outcome("leftover", ", ".join(stray))
    return outcome


pipelines = st.sampled_from(PIPELINES)

__all__ = ["CASE_SECONDS", "CLI_SECONDS", "DOCUMENTED", "FAILURES", "Outcome", "SEED_OBJECTS", "PATCH_TEXT",
           "TINY", "byte_mutated", "expressions", "parametric_objects", "patch_texts", "pipelines", "run_case",
           "run_cli_case", "scenes", "time_limit"]
