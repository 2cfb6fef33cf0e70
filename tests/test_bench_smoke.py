"""Smoke test of ``curvepatch bench --quick``: it runs, covers every workload, and every result agrees.

Never asserts a time: speed is what the benchmark reports, not what the tests check.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "quick.json"
    completed = subprocess.run(
        [sys.executable, "-m", "curvepatch.renderer.cli", "bench", "--quick", "--quiet", "--json", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return completed, out


def test_quick_bench_exits_cleanly_and_writes_json(quick_run):
    completed, out = quick_run
    assert completed.returncode == 0, completed.stdout[-3000:] + completed.stderr[-3000:]
    payload = json.loads(out.read_text())
    assert payload["mode"] == "quick"
    assert payload["failures"] == []
    assert payload["bandwidth_bytes_per_s"] > 0


def test_every_registered_workload_ran_with_rows(quick_run):
    from curvepatch.benchmarks import workloads  # noqa: F401
    from curvepatch.benchmarks.harness import WORKLOADS

    _, out = quick_run
    payload = json.loads(out.read_text())
    ran = {section["name"]: section for section in payload["sections"]}
    assert set(ran) == set(WORKLOADS)
    for name, section in ran.items():
        assert section["rows"], f"workload {name} produced no rows"
        assert f"(`{name}`)" in quick_run[0].stdout


def test_every_row_agreed(quick_run):
    _, out = quick_run
    payload = json.loads(out.read_text())
    assert payload["agreed"] is True
    for section in payload["sections"]:
        for row in section["rows"]:
            assert row["agreed"] is True, (section["name"], row)
            if row["kind"] == "timed":
                assert row["ours"]["seconds"] > 0
                for peer in row["peers"]:
                    # a peer either ran and agreed within its tolerance, or was skipped as not installed
                    assert peer["agreed"] is True or peer["skipped"], (section["name"], row["case"], peer)
            else:
                assert row["checks"], (section["name"], row)
                assert all(row["checks"].values()), (section["name"], row)


def test_unknown_workload_name_is_refused_with_the_valid_names():
    completed = subprocess.run(
        [sys.executable, "-m", "curvepatch.renderer.cli", "bench", "--only", "no_such_workload"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert completed.returncode == 2
    assert "no_such_workload" in completed.stderr and "bezier" in completed.stderr


def test_host_frame_cost_measures_a_frame_and_restores_moderngl(gl_context):
    """benchmarks/host_frame_cost.py: one small scene through measure(); the GPU-work stubs are gone after
    it (a later draw renders again)."""
    import moderngl

    from curvepatch.benchmarks.host_frame_cost import _gpu_work_stubbed, _hair_scene, measure

    originals = (moderngl.VertexArray.render, moderngl.ComputeShader.run, moderngl.Query.__dict__["primitives"])
    with _gpu_work_stubbed():
        assert moderngl.VertexArray.render is not originals[0]
    assert (moderngl.VertexArray.render, moderngl.ComputeShader.run,
            moderngl.Query.__dict__["primitives"]) == originals
    result = measure(_hair_scene(50), "tessellation", (64, 48), 2, per_net=False)
    assert result["host"] > 0 and result["stubbed"] > 0 and result["wall"] >= result["host"]
    assert result["drawn"].startswith(tuple("123456789"))  # "N segments, ...": the real frames drew
