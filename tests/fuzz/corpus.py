"""The reproducers of the reliability report, kept as fuzzing corpus: each must end as a valid, non-blank
image or a documented error, in time, with no file left (``tests/test_fuzz.py`` runs them all; the
file-system and signal faults are in ``tests/test_faults.py``)."""

from __future__ import annotations

import json

from curvepatch.geometry import tea_set_path
from tests.test_reliability_limits import VISIBLE_REPRODUCERS


def _scene(*objects, **top) -> str:
    return json.dumps({"objects": list(objects), **top})


_TEAPOT = {"type": "patch_set", "model": "teapot"}
_CIRCLE = {"type": "circle", "center": [0, 0], "radius": 1}

#: name -> scene JSON text.
SCENES: dict[str, str] = {
    "nested brackets 100000 deep": "[" * 100_000 + "]" * 100_000,
    "nested objects 100000 deep": '{"objects": ' + '{"a": ' * 100_000 + "1" + "}" * 100_001,
    "radius 1 followed by 400 zeros": '{"objects": [{"type": "circle", "center": [0, 0], "radius": 1'
                                      + "0" * 400 + "}]}",
    "parametric domain [0, 1e308]": _scene({"type": "parametric", "x": "cos(t)", "y": "sin(t)", "domain": [0, 1e308]}),
    "preset parameter named name": _scene({"type": "parametric", "preset": "circle", "parameters": {"name": 1}}),
    "degree 499 Bezier": _scene({"type": "bezier", "control_points": [[i, (i * 7919) % 13] for i in range(500)]}),
    "translated to 1e200": _scene({**_CIRCLE, "transform": {"translate": [1e200, 0]}}),
    "coordinate 2e300": _scene({"type": "bezier", "control_points": [[0, 0], [2e300, 1], [1, 0]]}),
    "major radius 1e308": _scene({"type": "torus", "center": [0, 0, 0], "major_radius": 1e308, "minor_radius": 0.3}),
    "translate [1e308, 0]": _scene({**_CIRCLE, "transform": {"translate": [1e308, 0]}}),
    "scale 1e-300": _scene({**_CIRCLE, "transform": {"scale": 1e-300}}),
    "teapot times 1e300": _scene({**_TEAPOT, "transform": {"scale": 1e300}}),
    "weight ratio 2e8 (the 30-minute run's hang)": _scene({"type": "bezier", "control_points": [[0, 0], [2, 3.2], [4, 0]],
                                                          "weights": [1, 200000000.0, 1]}),
    "camera eye at 1e300 (a long run's overflow warnings)": _scene(
        {"type": "kappa", "closed": True, "points": [[0.2, 1.2], [1.4, 3.0], [2.2, 1.7], [3.8, 2.9], [3.4, 0.3]],
         "style": {"curvature_comb": {"count": 240}}}, camera={"eye": [0, 0, 1e300]}),
    "a labelled point in the eye's plane (a long run's divide warning)": _scene(
        {"type": "bezier", "label": "chordal", "control_points": [[13.05, 7.05], [13.5, 7.05]]},
        {"type": "catmull_rom", "label": "centripetal", "points": [[0, 0.2], [0.5, 1.8], [1.1, 1.9], [1.6, 0.3]],
         "transform": {"translate": [0.6, 3, 3.2], "rotate_deg": [90, 0, 0]}},
        camera={"eye": [0, 0, 5], "target": [0, 0, 0]}),
    "pole between samples": _scene({"type": "parametric", "x": "t", "y": "1/(t - 0.1234567)", "domain": [0, 1]}),
    "closed B-spline with explicit knots": _scene({"type": "bspline", "closed": True, "degree": 3,
                                                   "control_points": [[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]],
                                                   "knots": [0, 0, 0, 0, 0.5, 1, 1, 1, 1]}),
    # The limits' visible-scene reproducers (tests/test_reliability_limits.py): valid, extreme, drawn.
    **{f"visible: {name}": _scene(obj) for name, obj in VISIBLE_REPRODUCERS.items()},
}

_TEXT = tea_set_path("teacup").read_text(encoding="ascii")
_LINES = _TEXT.splitlines()
_VERTEX_COUNT_LINE = next(i for i, line in enumerate(_LINES[1:], 1) if "," not in line)


def _with_line(index: int, text: str) -> str:
    lines = list(_LINES)
    lines[index] = text
    return "\n".join(lines) + "\n"


#: name -> patch-file text.
PATCH_FILES: dict[str, str] = {
    "vertex count 1000000000": _with_line(_VERTEX_COUNT_LINE, "1000000000"),
    "vertex count 10^20": _with_line(_VERTEX_COUNT_LINE, str(10**20)),
    "patch count 10^20": _with_line(0, str(10**20)),
    "patch index 10^30": _with_line(1, ",".join([str(10**30)] + _LINES[1].split(",")[1:])),
    "a vertex at 1e308 (the 30-minute run's warnings)": _with_line(_VERTEX_COUNT_LINE + 1, "1e308,0,0"),
    "a 5000-digit vertex count": _with_line(_VERTEX_COUNT_LINE, "9" * 5000),
    "a 4000-digit vertex count": _with_line(_VERTEX_COUNT_LINE, "1" * 4000),
    "a negative 4000-digit patch count": _with_line(0, "-" + "9" * 4000),
    "a 3000-character vertex field": _with_line(_VERTEX_COUNT_LINE + 1, "x" * 3000 + ",0,0"),
}

__all__ = ["SCENES", "PATCH_FILES"]
