"""The consistency suite (``curvepatch check``) on llvmpipe: every row passes, and a failure exits 1."""

from __future__ import annotations

import pytest

from curvepatch.geometry import tea_set_path
from curvepatch.renderer.cli import main as cli
from curvepatch.renderer.gpu import consistency
from curvepatch.renderer.gpu.consistency import CheckRow, format_table, run_checks

#: The packaged Utah teapot file, which run_checks reads.
TEAPOT = tea_set_path("teapot")


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_every_model_passes(gl_context, precision):
    rows = run_checks(gl_context, precision, TEAPOT, samples=32, tess_level=6)
    failing = [row for row in rows if not row.passed]
    assert failing == [], format_table(failing)
    models = {row.model for row in rows}
    for expected in ("bezier deg 1-15", "rational bezier deg 1-15", "circular arcs (rational)", "catmull-rom",
                     "b-spline / nurbs", "nurbs circle", "bicubic patches", "general patches (m, n) <= 7",
                     "rational patches", "nurbs sphere", "utah teapot"):
        assert expected in models
    methods = {row.method.split()[0] for row in rows}
    assert methods == {"compute", "tessellation"}
    assert any(row.model.startswith("parametric") for row in rows) == (precision == "float32")


def test_check_command_prints_the_table(capsys):
    status = cli.main(["check", "--backend", "egl", "--models", "bezier", "--samples", "16"])
    out = capsys.readouterr().out
    assert status == 0
    assert "llvmpipe" in out
    header = out.splitlines()[3]
    for column in consistency.HEADER:
        assert column in header
    assert "all rows pass" in out


def test_check_command_exits_1_on_a_failing_row(capsys, monkeypatch):
    # A bound no float32 evaluation can meet turns every non-exact row into a failure.
    monkeypatch.setattr(consistency, "FLOAT32_FACTOR", 1e-6)
    status = cli.main(["check", "--backend", "egl", "--models", "bezier", "--samples", "16"])
    out = capsys.readouterr().out
    assert status == 1
    assert "FAIL" in out and "failing row(s)" in out


def test_check_command_rejects_bad_arguments(capsys, tmp_path):
    assert cli.main(["check", "--teapot", str(tmp_path / "missing.txt")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert cli.main(["check", "--backend", "egl", "--models", "no-such-model"]) == 2


def test_row_formatting_marks_failures():
    rows = [CheckRow("m", "compute", "position", 10, 1e-6, 9.0, 8.0, False),
            CheckRow("m", "compute", "normal angle", 10, 1e-5, float("nan"), 1e-4, True, "2 near-degenerate excluded")]
    text = format_table(rows)
    assert "FAIL" in text and "pass (2 near-degenerate excluded)" in text and "0.0001 rad" in text
