"""The README's commands and API examples are real: run them."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from curvepatch.geometry import load_obj

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def test_readme_starts_with_the_demo_and_test_commands():
    first = _blocks("sh")[0]
    commands = [line for line in first.splitlines() if line and not line.startswith("#")]
    assert "curvepatch render -o demo.png" in commands[0]
    assert commands[-1].endswith("python -m pytest -q")


def test_ci_runs_the_readme_test_command_verbatim():
    test_command = [line for line in _blocks("sh")[0].splitlines() if line.endswith("python -m pytest -q")][0]
    ci_lines = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert test_command in ci_lines


def test_readme_python_example_runs_and_prints_what_it_claims(tmp_path, monkeypatch, gl_context):
    source = _blocks("python")[0]
    assert "../" not in source, "the README example reads nothing outside the repository"
    source = source.replace('"examples/', '"' + str(ROOT / "examples") + "/")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(source, "README.md", "exec"), namespace)
    # The values the README states in its comments.
    np.testing.assert_allclose(namespace["arc"].curvature(np.linspace(0, 1, 5)), 1.0, rtol=1e-12)
    assert namespace["arc"].length() == pytest.approx(np.pi / 2, rel=1e-12)
    np.testing.assert_allclose(namespace["q"].rotate(np.array([[1.0, 0.0, 0.0]])), [[0, 1, 0]], atol=1e-15)
    assert namespace["points"].shape == (1 + len(namespace["pieces"]), 64, 2)
    assert namespace["image"].shape == (600, 800, 4)
    exported = load_obj(tmp_path / "teapot.obj")  # the built-in teapot, outward, no unreferenced vertices
    assert exported.triangle_count == namespace["mesh"].triangle_count and exported.signed_volume() > 0
    assert np.unique(exported.triangles).size == exported.vertex_count
    assert (tmp_path / "gallery.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
