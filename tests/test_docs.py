"""Every code block of README.md and docs/*.md runs as written, so a doc that rots fails CI.

Fenced blocks, by their language:

* ``python``: run by this environment's interpreter;
* ``sh``, ``bash``, ``shell``, ``console`` (``$ `` prompts; other lines are output): run by
  ``bash -e`` with this environment's ``bin/`` first on ``PATH``, so ``curvepatch`` resolves;
* ``text`` (program output, usage synopses), ``json`` (parsed), ``glsl``: not run;
* a fence without a language is an error: say which it is.

Each block runs in a fresh temporary folder that holds a link to the repository's other
entries (``examples/``, ``.venv/``, ``README.md`` ...; not the package sources, tests or
docs), so a block reads repo-relative paths as from the clone's root and the files it writes
land in the temporary folder; a block that leaves a new file in the clone fails.
``CURVEPATCH_DOCS_SMOKE=1`` is set, which the benchmark modules and ``curvepatch bench`` honour
with their shortest run (the same code, smallest sizes and fewest repetitions).

An HTML comment on the line before a fence (blank lines between are allowed) annotates it:

* ``<!-- docs-test: continues -->``: the block continues the previous runnable block of the
  same kind in the same file and runs together with it (one program);
* ``<!-- docs-test: install -->``: a shell block whose command lines install packages
  (``apt-get``, ``python3 -m venv``, ``pip install``, each a step of an ``&&`` chain).
  The install steps are checked, not run: ``apt-get update`` comes first, the packages are
  ones ``.ci/run`` installs, ``python3-venv`` is installed where a venv is made, pip extras
  exist in pyproject.toml; the tail of each line after its install steps runs, except the
  README's test command, which must be a line of ``.ci/run`` verbatim (CI runs it);
* ``<!-- docs-test: gpu -->``: a shell block that needs a real GPU and a network (it makes its
  own venv). Each line must name a script of the repository that ``bash -n`` accepts.

Commands quoted in prose are checked without running them: every ``python -m curvepatch...``
names a runnable module, and every `` `curvepatch ...` `` parses with the real command line
(a synopsis with ``[...]`` or placeholders: its subcommand and options exist). No doc points
at the ``shared/`` folder beside the clone (a fresh clone has none).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shlex
import subprocess
import sys
import textwrap
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
CI_RUN = ROOT / ".ci" / "run"

PYTHON = {"python"}
SHELL = {"sh", "bash", "shell", "console"}
NOT_RUN = {"text", "json", "glsl"}
ANNOTATIONS = {"continues", "install", "gpu"}

#: Seconds one block may run (the benchmark commands run their smoke size here).
BLOCK_TIMEOUT = 180

#: An opening fence, indented or not; its language is the first word of the info string.
_FENCE = re.compile(r"^\s*```\s*(\S*)")
_ANNOTATION = re.compile(r"^<!--\s*docs-test:\s*(\S+)\s*-->\s*$")
#: Top-level folders and files of the repository that are not linked into a block's folder:
#: the package sources (a block imports ``curvepatch``, never ``geometry`` from the cwd), the
#: tests and docs (no block reads them), and build and version-control state.
_NOT_LINKED = {".git", "geometry", "renderer", "shaders", "benchmarks", "tests", "docs", "__init__.py", "build", "dist"}
#: Folders whose contents are caches, not part of the clone, when checking for left-behind files.
_CACHE_DIRS = {".git", ".venv", "__pycache__", ".pytest_cache", ".hypothesis", "build", "dist"}


@dataclass
class Block:
    path: Path
    line: int  # 1-based line of the opening fence
    language: str
    body: list[str]
    annotation: str | None
    previous: "Block | None" = field(default=None, repr=False)

    @property
    def name(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"

    @property
    def kind(self) -> str:
        if self.language in PYTHON:
            return "python"
        if self.language in SHELL:
            return "shell"
        return self.language

    def chain(self) -> list["Block"]:
        """This block and the blocks it continues, first to last."""
        blocks = [self]
        while blocks[0].annotation == "continues" and blocks[0].previous is not None:
            blocks.insert(0, blocks[0].previous)
        return blocks


def parse(path: Path) -> list[Block]:
    """Every fenced block of a markdown file, with its annotation and predecessor."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    last_runnable: dict[str, Block] = {}
    index = 0
    while index < len(lines):
        match = _FENCE.match(lines[index])
        if not match:
            index += 1
            continue
        start = index
        index += 1
        while index < len(lines) and lines[index].strip() != "```":
            index += 1
        if index == len(lines):
            raise AssertionError(f"{path.relative_to(ROOT)}:{start + 1}: the fence is never closed")
        annotation = None
        before = start - 1
        while before >= 0 and not lines[before].strip():
            before -= 1
        if before >= 0 and (found := _ANNOTATION.match(lines[before].strip())):
            annotation = found.group(1)
        body = textwrap.dedent("\n".join(lines[start + 1 : index])).split("\n") if index > start + 1 else []
        block = Block(path, start + 1, match.group(1), body, annotation)
        if block.kind in ("python", "shell"):
            block.previous = last_runnable.get(block.kind)
            last_runnable[block.kind] = block
        blocks.append(block)
        index += 1
    return blocks


BLOCKS = [block for path in DOCS for block in parse(path)]
RUNNABLE = [block for block in BLOCKS if block.kind in ("python", "shell")]


def test_docs_have_runnable_blocks():
    assert {block.path.name for block in RUNNABLE} >= {"README.md", "surfaces.md", "gpu.md", "curves.md"}


@pytest.mark.parametrize("block", BLOCKS, ids=lambda block: block.name)
def test_every_fence_names_a_known_language_and_annotation(block):
    assert block.language, (
        f"{block.name}: name the fence's language (python or sh to run it, text for output or a synopsis)"
    )
    assert block.kind in ("python", "shell") or block.language in NOT_RUN, (
        f"{block.name}: unknown fence language {block.language!r}; "
        f"use one of {sorted(PYTHON | SHELL | NOT_RUN)}"
    )
    if block.annotation is not None:
        assert block.annotation in ANNOTATIONS, (
            f"{block.name}: unknown annotation 'docs-test: {block.annotation}'; use one of {sorted(ANNOTATIONS)}"
        )
        if block.annotation == "continues":
            assert block.previous is not None, f"{block.name}: 'continues' but no earlier {block.kind} block here"
        else:
            assert block.kind == "shell", f"{block.name}: 'docs-test: {block.annotation}' is for shell blocks"


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.language == "json"], ids=lambda block: block.name)
def test_json_blocks_parse(block):
    json.loads("\n".join(block.body))


@pytest.mark.parametrize("path", DOCS, ids=lambda path: str(path.relative_to(ROOT)))
def test_docs_read_nothing_outside_the_repository(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    outside = [number for number, line in enumerate(lines, 1) if re.search(r"(\.\./|^|[\s(`'\"])shared/", line)]
    assert not outside, f"{path.relative_to(ROOT)}: lines {outside} point outside the repository (shared/)"


def _inline_modules() -> list[tuple[str, str]]:
    found = []
    for path in DOCS:
        for line_number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for module in re.findall(r"python3? -m (curvepatch[\w.]*)", line):
                found.append((f"{path.relative_to(ROOT)}:{line_number}", module))
    return found


@pytest.mark.parametrize(("where", "module"), _inline_modules(), ids=lambda value: value)
def test_every_python_m_command_names_a_runnable_module(where, module):
    spec = importlib.util.find_spec(module)
    assert spec is not None, f"{where}: no module {module}"
    if spec.submodule_search_locations is not None:  # a package runs its __main__
        assert importlib.util.find_spec(f"{module}.__main__") is not None, f"{where}: {module} has no __main__"


def _inline_cli_commands() -> list[tuple[str, str]]:
    found = []
    for path in DOCS:
        for line_number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for command in re.findall(r"`(curvepatch [^`]*)`", line):
                found.append((f"{path.relative_to(ROOT)}:{line_number}", command))
    return found


@pytest.fixture(scope="module")
def cli_parsers():
    """The ``curvepatch`` parser and its subcommands' parsers by name."""
    import argparse

    from curvepatch.renderer.cli.main import build_parser

    parser = build_parser()
    commands = next(action for action in parser._actions if isinstance(action, argparse._SubParsersAction))
    return parser, commands.choices


@pytest.mark.parametrize(("where", "command"), _inline_cli_commands(), ids=lambda value: value)
def test_every_inline_curvepatch_command_parses(where, command, cli_parsers, capsys):
    """A command quoted in prose names a real subcommand and options: a concrete one parses as
    written; a synopsis (``[...]``, ``|``, ``...`` or UPPERCASE placeholders) names only real options."""
    parser, commands = cli_parsers
    words = command.split()[1:]
    assert words[0] in commands, f"{where}: no subcommand {words[0]!r} in {command!r}"
    synopsis = re.search(r"[\[\]|]|\.\.\.", command) or any(w.strip("[].,|").isupper() for w in words)
    if synopsis:
        known = set(commands[words[0]]._option_string_actions)
        options = set(re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", command))
        assert options <= known, f"{where}: {command!r}: no options {sorted(options - known)}"
        return
    try:
        parser.parse_args(words)
    except SystemExit:
        pytest.fail(f"{where}: {command!r} does not parse: {capsys.readouterr().err.strip()}")


# -- running blocks ---------------------------------------------------------------------
def _clone_files() -> set[str]:
    """The files a block could write to through its folder's links (to find what it left behind):
    the clone's root and every linked folder, caches excepted."""
    files = {entry.name for entry in ROOT.iterdir() if entry.is_file()}
    for top in ROOT.iterdir():
        if not top.is_dir() or top.name in _NOT_LINKED | _CACHE_DIRS or top.name.endswith(".egg-info"):
            continue
        files.update(_files_under(top))
    return files


def _files_under(top: Path) -> set[str]:
    files = set()
    for directory, subdirectories, names in os.walk(top):
        subdirectories[:] = [d for d in subdirectories if d not in _CACHE_DIRS and not d.endswith(".egg-info")]
        relative = Path(directory).relative_to(ROOT)
        files.update(str(relative / name) for name in names)
    return files


def _workspace(tmp_path: Path) -> Path:
    """A folder that looks like the clone's root for reading: links to its entries but _NOT_LINKED."""
    work = tmp_path / "clone"
    work.mkdir()
    for entry in ROOT.iterdir():
        if entry.name not in _NOT_LINKED | {".venv"} and not entry.name.endswith(".egg-info"):
            (work / entry.name).symlink_to(entry)
    # ``.venv/bin/...`` in a command is the environment running the tests, wherever it lives.
    (work / ".venv").symlink_to(sys.prefix)
    return work


def _environment() -> dict[str, str]:
    bin_dir = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", ""), "CURVEPATCH_DOCS_SMOKE": "1"}


def _run(command: list[str], block: Block, work: Path) -> None:
    before = _clone_files()
    completed = subprocess.run(
        command, cwd=work, env=_environment(), capture_output=True, text=True, timeout=BLOCK_TIMEOUT
    )
    assert completed.returncode == 0, (
        f"{block.name} failed (exit {completed.returncode}):\n{completed.stdout[-4000:]}\n{completed.stderr[-6000:]}"
    )
    left = sorted(_clone_files() - before)
    assert not left, f"{block.name} left files in the clone: {left}"


def _python_source(chain: list[Block]) -> str:
    """The chain's code, each block at its own line numbers, so a traceback names the doc's line."""
    lines: list[str] = []
    for block in chain:
        lines.extend([""] * (block.line - len(lines)))
        lines.extend(block.body)
    return "\n".join(lines) + "\n"


def _shell_lines(block: Block) -> list[str]:
    """The command lines of a shell block (``console``: the ``$ `` lines, prompts removed)."""
    if block.language == "console":
        return [line.lstrip()[2:] for line in block.body if line.lstrip().startswith("$ ")]
    return list(block.body)


# An install step of an ``&&`` chain: apt-get, making a venv, pip install.
_INSTALL_STEP = re.compile(r"^(sudo )?(apt-get |python3? -m venv |(\S*/)?pip3? install )")


def _ci_packages() -> set[str]:
    match = re.search(r"^packages=\(([^)]*)\)", CI_RUN.read_text(encoding="utf-8"), flags=re.M)
    assert match, ".ci/run: no packages=(...) list"
    return set(match.group(1).split())


def _check_install_step(step: str, block: Block, seen: dict) -> None:
    words = shlex.split(step)
    if words[0] == "sudo":
        words = words[1:]
    if words[0] == "apt-get":
        if words[1] == "update":
            seen["update"] = True
            return
        assert words[1] == "install", f"{block.name}: apt-get {words[1]}: only update and install are expected"
        assert seen.get("update"), f"{block.name}: 'apt-get update' must come before 'apt-get install' (fresh machine)"
        packages = {word for word in words[2:] if not word.startswith("-")}
        missing = packages - _ci_packages()
        assert not missing, f"{block.name}: .ci/run does not install {sorted(missing)}"
        seen.setdefault("packages", set()).update(packages)
        seen["last_install"] = packages
    elif "venv" in words:
        assert "python3-venv" in seen.get("packages", set()), (
            f"{block.name}: {step!r} needs python3-venv installed first on Debian/Ubuntu"
        )
    else:  # pip install: the extras it names exist
        extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])
        for target in words[2:]:
            if found := re.fullmatch(r"\.\[([\w,-]+)\]", target):
                unknown = set(found.group(1).split(",")) - extras
                assert not unknown, f"{block.name}: pyproject.toml has no extra {sorted(unknown)}"


def _install_tails(block: Block) -> list[str]:
    """Check an install block's install steps; the commands left to run."""
    seen: dict = {}
    tails = []
    installs = 0
    ci_lines = CI_RUN.read_text(encoding="utf-8").splitlines()
    for line in _shell_lines(block):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        steps = [step.strip() for step in line.split("&&")]
        count = 0
        while count < len(steps) and _INSTALL_STEP.match(steps[count]):
            _check_install_step(steps[count], block, seen)
            count += 1
        installs += count
        assert not any(_INSTALL_STEP.match(step) for step in steps[count:]), (
            f"{block.name}: install steps come first in {line!r}"
        )
        tail = " && ".join(steps[count:])
        if "pytest" in tail:  # the README's test command: CI runs it, not this test
            assert line in ci_lines, f"{block.name}: .ci/run must run the test command verbatim: {line!r}"
            assert seen.get("last_install") == _ci_packages(), (
                f"{block.name}: the apt-get install before the test command must install .ci/run's packages"
            )
        elif tail:
            tails.append(tail)
    assert installs, f"{block.name}: 'docs-test: install' but no install step (apt-get, venv, pip install)"
    return tails


def _check_gpu_block(block: Block) -> None:
    lines = [line for line in _shell_lines(block) if line.strip() and not line.lstrip().startswith("#")]
    assert lines, f"{block.name}: empty"
    for line in lines:
        words = shlex.split(line, comments=True)
        assert words[0] == "bash" and (ROOT / words[1]).is_file(), f"{block.name}: not a repository script: {line!r}"
        checked = subprocess.run(["bash", "-n", str(ROOT / words[1])], capture_output=True, text=True)
        assert checked.returncode == 0, f"{block.name}: {words[1]}: {checked.stderr}"


@pytest.mark.parametrize("block", RUNNABLE, ids=lambda block: block.name)
def test_block_runs(block, tmp_path):
    work = _workspace(tmp_path)
    if block.kind == "python":
        program = tmp_path / "source" / block.path.relative_to(ROOT)  # tracebacks name the doc
        program.parent.mkdir(parents=True)
        program.write_text(_python_source(block.chain()), encoding="utf-8")
        runner = f"import runpy, sys; sys.argv = [{block.name!r}]; runpy.run_path({str(program)!r}, run_name='__main__')"
        _run([sys.executable, "-c", runner], block, work)
        return
    if block.annotation == "gpu":
        _check_gpu_block(block)
        return
    if block.annotation == "install":
        script = "\n".join(_install_tails(block))
    else:
        script = "\n".join("\n".join(_shell_lines(b)) for b in block.chain())
    _run(["bash", "-e", "-o", "pipefail", "-c", script], block, work)
