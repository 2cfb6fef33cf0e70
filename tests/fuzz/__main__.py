"""The long fuzzing campaign: ``python -m tests.fuzz --minutes 30`` from the repository root.

Runs the strategies of :mod:`tests.fuzz` in rounds (in-process scenes through
all three pipelines, expressions, patch files, and every tenth round a sample
through the real command line) until the time is up, counting each outcome.
Every case that breaks the property, and every blank success, is written to
``--out`` (default: a new ``curvepatch-fuzz-*`` folder in the system's
temporary directory) with its input; a ``summary.json`` there holds the counts.
The exit status is 1 when any case broke the property, else 0.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import random
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import seed as seed_round
from hypothesis import strategies as st

from tests.fuzz import FAILURES, parametric_objects, patch_texts, pipelines, run_case, run_cli_case, scenes

#: Examples per in-process target per round (the time limit is checked between rounds and cases).
ROUND = 60
#: Examples of the command line per CLI round (each starts a process).
CLI_ROUND = 4


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="how long to run (default 30)")
    parser.add_argument("--out", type=Path, help="folder for findings and summary.json (default: a new temp folder)")
    parser.add_argument("--seed", type=int, help="first round's seed (default: random)")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="curvepatch-fuzz-"))
    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="case-", dir=out))
    counts: dict[str, Counter] = {}
    findings: list[dict] = []
    seed = args.seed if args.seed is not None else random.randrange(2**32)
    start = time.monotonic()
    deadline = start + args.minutes * 60.0

    def record(target: str, outcome, text: str) -> None:
        counts.setdefault(target, Counter())[outcome.kind] += 1
        if outcome.failed or outcome.kind in ("blank", "warning"):
            digest = hashlib.sha1(text.encode("utf-8", "surrogatepass")).hexdigest()[:12]
            name = f"{outcome.kind}-{target.replace('/', '-')}-{digest}.txt"  # targets such as scene/cpu
            (out / name).write_text(text, encoding="utf-8", errors="surrogatepass")
            findings.append({"target": target, "kind": outcome.kind, "detail": outcome.detail, "file": name})
            print(f"{outcome.kind}: {target}: {outcome.detail} -> {out / name}", flush=True)

    def rounds(examples: int):
        return settings(max_examples=examples, deadline=None, database=None, derandomize=False,
                        suppress_health_check=list(HealthCheck), print_blob=False)

    round_number = 0

    def write_summary() -> dict:
        """The counts so far, also written to summary.json (after every round, so a stopped run keeps them)."""
        totals = Counter()
        for target_counts in counts.values():
            totals.update(target_counts)
        summary = {"minutes": round((time.monotonic() - start) / 60.0, 2), "seed": seed, "rounds": round_number,
                   "cases": sum(totals.values()), "outcomes": dict(totals),
                   "by_target": {target: dict(c) for target, c in sorted(counts.items())}, "findings": findings}
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        return summary

    while time.monotonic() < deadline:
        round_seed = seed + round_number
        config = rounds(ROUND)

        @config
        @given(scenes(), pipelines)
        def scene_round(text, pipeline):
            if time.monotonic() < deadline:
                record(f"scene/{pipeline}", run_case("scene", text, work, pipeline), text)

        @config
        @given(st.lists(parametric_objects(), min_size=1, max_size=2), pipelines)
        def expression_round(objects, pipeline):
            if time.monotonic() < deadline:
                text = json.dumps({"objects": objects})
                record("expression", run_case("scene", text, work, pipeline), text)

        @config
        @given(patch_texts(), pipelines)
        def patch_round(text, pipeline):
            if time.monotonic() < deadline:
                record("patches", run_case("patches", text, work, pipeline), text)

        @rounds(CLI_ROUND)
        @given(scenes(), pipelines)
        def cli_round(text, pipeline):
            if time.monotonic() < deadline:
                record("cli", run_cli_case(text, work, pipeline), text)

        targets = [scene_round, expression_round, patch_round] + ([cli_round] if round_number % 10 == 0 else [])
        for target in targets:
            try:
                seed_round(round_seed)(target)()
            except Exception as exc:  # noqa: BLE001 - a fault of the harness itself: counted, and the run goes on
                counts.setdefault("harness", Counter())["harness error"] += 1
                print(f"harness error in {target.__name__}: {type(exc).__name__}: {exc}", flush=True)
        round_number += 1
        summary = write_summary()
        print(f"round {round_number}: {summary['cases']} cases, {time.monotonic() - start:.0f} s", flush=True)

    summary = write_summary()
    totals = Counter(summary["outcomes"])
    work.rmdir()
    print(json.dumps({k: summary[k] for k in ("minutes", "seed", "rounds", "cases", "outcomes")}))
    print(f"findings and summary.json: {out}")
    return 1 if any(totals[kind] for kind in FAILURES) else 0


if __name__ == "__main__":
    sys.exit(main())
