"""The fuzzing suite's CI sample and its corpus of reproducers (strategies and the property: tests/fuzz).

Each generated or kept input must end as a valid image or a documented error (GeometryError,
DomainError, SceneError, ContextError; exit 2 with one line from the command line), within the
time limit, leaving no file behind. The long run is ``python -m tests.fuzz --minutes 30``.
"""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.fuzz import (Outcome, parametric_objects, patch_texts, pipelines, run_case, run_cli_case, scenes)
from tests.fuzz.corpus import PATCH_FILES, SCENES

#: Generated cases per in-process target in CI (docs/reliability.md gives the time they take).
CI_EXAMPLES = 40

_SETTINGS = dict(deadline=None, database=None, derandomize=True,
                 suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                        HealthCheck.data_too_large])


def _assert_kept(outcome: Outcome, text: str, blank_allowed: bool = True) -> None:
    assert not outcome.failed, f"{outcome.kind}: {outcome.detail}\ninput: {text[:500]}"
    if not blank_allowed:
        assert outcome.kind != "blank", f"{outcome.detail}\ninput: {text[:500]}"


@pytest.fixture()
def case_dir(tmp_path):
    directory = tmp_path / "case"
    directory.mkdir()
    return directory


@settings(max_examples=CI_EXAMPLES, **_SETTINGS)
@given(text=scenes(), pipeline=pipelines)
def test_generated_scenes_render_or_fail_cleanly(gl_context, case_dir, text, pipeline):
    _assert_kept(run_case("scene", text, case_dir, pipeline, ctx=gl_context), text)


@settings(max_examples=CI_EXAMPLES, **_SETTINGS)
@given(objects=st.lists(parametric_objects(), min_size=1, max_size=2), pipeline=pipelines)
def test_generated_expressions_render_or_fail_cleanly(gl_context, case_dir, objects, pipeline):
    text = json.dumps({"objects": objects})
    _assert_kept(run_case("scene", text, case_dir, pipeline, ctx=gl_context), text)


@settings(max_examples=CI_EXAMPLES // 2, **_SETTINGS)
@given(text=patch_texts(), pipeline=pipelines)
def test_generated_patch_files_load_or_fail_cleanly(gl_context, case_dir, text, pipeline):
    _assert_kept(run_case("patches", text, case_dir, pipeline, ctx=gl_context), text)


@settings(max_examples=3, **_SETTINGS)
@given(text=scenes(), pipeline=pipelines)
def test_generated_scenes_through_the_command_line(case_dir, text, pipeline):
    _assert_kept(run_cli_case(text, case_dir, pipeline), text)


@pytest.mark.parametrize("pipeline", ["tessellation", "compute", "cpu"])
@pytest.mark.parametrize("name", sorted(SCENES))
def test_scene_reproducers(gl_context, case_dir, name, pipeline):
    _assert_kept(run_case("scene", SCENES[name], case_dir, pipeline, ctx=gl_context), SCENES[name],
                 blank_allowed=False)


@pytest.mark.parametrize("name", sorted(PATCH_FILES))
def test_patch_file_reproducers(gl_context, case_dir, name):
    outcome = run_case("patches", PATCH_FILES[name], case_dir, "cpu", ctx=gl_context)
    assert outcome.kind == "error", outcome  # every one of them is a malformed file
    assert len(outcome.detail) < 250, outcome.detail  # one short line: long input is quoted cut


def test_a_reproducer_through_the_command_line(case_dir):
    outcome = run_cli_case(SCENES["nested brackets 100000 deep"], case_dir)
    assert outcome.kind == "error", outcome
