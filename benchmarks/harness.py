"""Timing harness for ``curvepatch bench``: honest, same-run comparisons.

Every timed row measures our implementation and each peer in the same run,
on the same inputs, and first checks that both computed the same result:

* timing: one warm-up call, then repetitions until both ``min_repeats`` and
  a wall-clock budget are reached (capped at ``max_repeats``; three when the
  warm-up alone outlasted the budget); the row
  reports the median of the repetitions, measured with ``time.perf_counter``.
  Ours and the peers of a row run interleaved (one call of each per round),
  so that load from other processes on a shared machine falls on all alike;
* agreement: ``max |ours - peer| / max(1, max |ours|)`` must not exceed the
  row's stated tolerance, otherwise the peer's time is shown but no ratio is
  computed and the row counts as disagreeing;
* optional peers: a peer whose import fails is a "skipped" entry, never a
  failure (install them with ``pip install '.[bench]'``);
* the limit: the machine's memory bandwidth, measured in the same run by a
  large numpy copy (bytes read + written over the median copy time), turns
  into a points/s ceiling for any workload that writes ``bytes_per_point``
  bytes per result point.

Workloads register themselves with :func:`workload`; each returns a
:class:`Section` of :class:`Row` s (timed comparisons) or of
:class:`TableRow` s (counts, bytes, phase times), which :mod:`benchmarks.report`
prints as markdown and JSON.
"""

from __future__ import annotations

import os
import statistics
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

#: What a missing optional peer prints.
SKIPPED_PEER = "skipped (pip install '.[bench]')"

#: Bytes written per evaluated 3D point (three float64 coordinates).
BYTES_PER_POINT = 3 * 8


# -- timing -------------------------------------------------------------------------
@dataclass(frozen=True)
class TimingPolicy:
    """How long to measure each call: ``min_repeats`` <= repetitions <= ``max_repeats``."""

    warmup: int = 1
    min_repeats: int = 3
    max_repeats: int = 15
    budget_s: float = 0.5


QUICK_TIMING = TimingPolicy(warmup=1, min_repeats=3, max_repeats=5, budget_s=0.02)
FULL_TIMING = TimingPolicy(warmup=1, min_repeats=5, max_repeats=15, budget_s=1.0)
#: One call, no warm-up: what a smoke run times (it checks that the code runs, not its speed).
SMOKE_TIMING = TimingPolicy(warmup=0, min_repeats=1, max_repeats=1, budget_s=0.0)

#: Environment variable that asks every benchmark command for its shortest run: the same code
#: on the smallest sizes with the fewest repetitions (``curvepatch bench`` runs as ``--quick``).
#: The docs test sets it to run each documented benchmark command as written.
SMOKE_VARIABLE = "CURVEPATCH_DOCS_SMOKE"


def smoke_run() -> bool:
    """Whether ``CURVEPATCH_DOCS_SMOKE=1`` asks for the shortest run (see :data:`SMOKE_VARIABLE`)."""
    return os.environ.get(SMOKE_VARIABLE) == "1"


@dataclass(frozen=True)
class Timing:
    """Median seconds of ``repeats`` timed calls, and the last call's result."""

    seconds: float
    repeats: int
    result: Any


def measure(call: Callable[[], Any], policy: TimingPolicy) -> Timing:
    """Time ``call()``: warm-up, then the median of the repetitions (see :class:`TimingPolicy`)."""
    return measure_interleaved([call], policy)[0]


#: Repetitions of a call whose warm-up alone took longer than the whole budget (a slow call).
SLOW_REPEATS = 3


def measure_interleaved(calls: list[Callable[[], Any]], policy: TimingPolicy) -> list[Timing]:
    """Time several calls in rounds (each round calls every one once), so that load from
    other processes on a shared machine falls on all of them alike; per call the median.

    Stops once ``min_repeats`` rounds are done and ``budget_s`` per call has passed (or at
    ``max_repeats`` rounds). When the warm-up round alone took longer than the budget,
    ``SLOW_REPEATS`` rounds are run (a median of three, not minutes of repetitions).
    """
    results: list[Any] = [None] * len(calls)
    budget = policy.budget_s * len(calls)
    warm_started = time.perf_counter()
    for _ in range(policy.warmup):
        results = [call() for call in calls]
    slow = policy.warmup > 0 and time.perf_counter() - warm_started > budget * policy.warmup
    max_rounds = min(policy.max_repeats, SLOW_REPEATS) if slow else policy.max_repeats
    min_rounds = min(policy.min_repeats, max_rounds)
    times: list[list[float]] = [[] for _ in calls]
    started = time.perf_counter()
    for round_number in range(1, max_rounds + 1):
        for index, call in enumerate(calls):
            t0 = time.perf_counter()
            results[index] = call()
            times[index].append(time.perf_counter() - t0)
        if round_number >= min_rounds and time.perf_counter() - started >= budget:
            break
    return [Timing(statistics.median(ts), len(ts), result) for ts, result in zip(times, results)]


# -- agreement ----------------------------------------------------------------------
def relative_error(ours, theirs) -> float:
    """``max |ours - theirs| / max(1, max |ours|)``; ``inf`` when the shapes differ."""
    a = np.asarray(ours, dtype=np.float64)
    b = np.asarray(theirs, dtype=np.float64)
    if a.shape != b.shape:
        return float("inf")
    if a.size == 0:
        return 0.0
    scale = max(1.0, float(np.max(np.abs(a))))
    return float(np.max(np.abs(a - b))) / scale


# -- rows ---------------------------------------------------------------------------
@dataclass
class Measured:
    """One implementation's entry in a row: ours, a peer, or a skipped peer."""

    name: str
    seconds: float | None = None
    points: int = 0
    repeats: int = 0
    error: float | None = None
    tolerance: float | None = None
    note: str = ""
    skipped: str | None = None

    @property
    def points_per_s(self) -> float | None:
        if self.seconds is None or self.seconds <= 0 or not self.points:
            return None
        return self.points / self.seconds

    @property
    def agreed(self) -> bool | None:
        """``None`` when nothing was compared (ours, or a skipped peer)."""
        if self.skipped is not None or self.tolerance is None:
            return None
        return self.error is not None and self.error <= self.tolerance

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "seconds": self.seconds,
            "points": self.points,
            "points_per_s": self.points_per_s,
            "repeats": self.repeats,
            "error": self.error,
            "tolerance": self.tolerance,
            "agreed": self.agreed,
            "note": self.note,
            "skipped": self.skipped,
        }


@dataclass
class Row:
    """A timed comparison: ours against each peer, optionally against a limit."""

    case: str
    size: str
    ours: Measured
    peers: list[Measured] = field(default_factory=list)
    limit_points_per_s: float | None = None

    def ratio(self, peer: Measured) -> float | None:
        """Our time per point over the peer's (< 1: ours is faster); ``None`` unless they agreed."""
        if not peer.agreed or self.ours.points_per_s is None or peer.points_per_s is None:
            return None
        return peer.points_per_s / self.ours.points_per_s

    @property
    def percent_of_limit(self) -> float | None:
        if self.limit_points_per_s is None or self.ours.points_per_s is None:
            return None
        return 100.0 * self.ours.points_per_s / self.limit_points_per_s

    @property
    def agreed(self) -> bool:
        return all(peer.agreed is not False for peer in self.peers)

    def to_json(self) -> dict:
        return {
            "kind": "timed",
            "case": self.case,
            "size": self.size,
            "ours": self.ours.to_json(),
            "peers": [
                dict(peer.to_json(), ratio_ours_over_peer=self.ratio(peer)) for peer in self.peers
            ],
            "limit_points_per_s": self.limit_points_per_s,
            "percent_of_limit": self.percent_of_limit,
            "agreed": self.agreed,
        }


@dataclass
class TableRow:
    """A row of named values (counts, bytes, seconds) and the checks that make it valid.

    ``checks`` maps a description of what was verified to whether it held;
    the row agrees when every check held.
    """

    values: dict[str, Any]
    checks: dict[str, bool] = field(default_factory=dict)

    @property
    def agreed(self) -> bool:
        return all(self.checks.values())

    def to_json(self) -> dict:
        return {"kind": "table", "values": self.values, "checks": self.checks, "agreed": self.agreed}


@dataclass
class Section:
    """What one workload produced: rows, and notes printed under its table."""

    name: str
    title: str
    rows: list[Row | TableRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def agreed(self) -> bool:
        return all(row.agreed for row in self.rows)

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "title": self.title,
            "rows": [row.to_json() for row in self.rows],
            "notes": self.notes,
            "agreed": self.agreed,
        }


# -- comparing ours with peers ------------------------------------------------------
@dataclass
class Peer:
    """A peer implementation of one row.

    ``prepare()`` imports the peer and builds its objects (untimed) and
    returns the call to time; an ``ImportError`` from it skips the peer.
    ``convert`` turns the peer's result into our layout (untimed).
    ``points`` is how many points one call computes (a slow peer may run on
    a prefix of the inputs; then ``reference`` computes ours on that prefix,
    untimed, for the agreement check, and ``note`` says so).
    """

    name: str
    prepare: Callable[[], Callable[[], Any]]
    tolerance: float
    points: int
    convert: Callable[[Any], Any] = lambda result: result
    reference: Callable[[], Any] | None = None
    note: str = ""


@dataclass
class BenchContext:
    """Run-wide settings shared by all workloads."""

    quick: bool
    timing: TimingPolicy
    bandwidth_bytes_per_s: float | None = None
    log: Callable[[str], None] = lambda message: None
    #: Called by long workloads with their section after each row, so a run cut short keeps those rows.
    progress: Callable[["Section"], None] = lambda section: None

    @property
    def grid_limit_points_per_s(self) -> float | None:
        """Points/s ceiling of a grid evaluation that writes :data:`BYTES_PER_POINT` per point."""
        if self.bandwidth_bytes_per_s is None:
            return None
        return self.bandwidth_bytes_per_s / BYTES_PER_POINT


def compare(
    ctx: BenchContext,
    case: str,
    size: str,
    ours: Callable[[], Any],
    points: int,
    peers: list[Peer] = (),
    limit_points_per_s: float | None = None,
    ours_note: str = "",
) -> Row:
    """Time ``ours`` and each available peer on the same inputs (interleaved), then check agreement."""
    ctx.log(f"  {case} {size}")
    available: list[tuple[Peer, Callable[[], Any]]] = []
    skipped: dict[str, Measured] = {}
    for peer in peers:
        try:
            available.append((peer, peer.prepare()))
        except ImportError:
            skipped[peer.name] = Measured(peer.name, skipped=SKIPPED_PEER)
    timings = measure_interleaved([ours] + [call for _, call in available], ctx.timing)
    ours_timing, peer_timings = timings[0], dict(zip((peer.name for peer, _ in available), timings[1:]))
    row = Row(
        case=case,
        size=size,
        ours=Measured("ours", ours_timing.seconds, points, ours_timing.repeats, note=ours_note),
        limit_points_per_s=limit_points_per_s,
    )
    for peer in peers:
        if peer.name in skipped:
            row.peers.append(skipped[peer.name])
            continue
        timing = peer_timings[peer.name]
        expected = ours_timing.result if peer.reference is None else peer.reference()
        row.peers.append(
            Measured(
                peer.name,
                timing.seconds,
                peer.points,
                timing.repeats,
                error=relative_error(expected, peer.convert(timing.result)),
                tolerance=peer.tolerance,
                note=peer.note,
            )
        )
    return row


# -- the machine's limit ------------------------------------------------------------
def memory_bandwidth(nbytes: int, policy: TimingPolicy) -> float:
    """Bytes/s of a large numpy copy: ``2 * nbytes`` (read + written) over the median copy time."""
    count = nbytes // 8
    source = np.random.default_rng(0).random(count)
    target = np.empty_like(source)
    timing = measure(lambda: np.copyto(target, source), policy)
    if not np.array_equal(target[:: max(1, count // 1024)], source[:: max(1, count // 1024)]):
        raise RuntimeError("memory bandwidth probe: the copy did not reproduce its source")
    return 2.0 * count * 8 / timing.seconds


# -- the registry -------------------------------------------------------------------
@dataclass(frozen=True)
class Workload:
    """A registered workload: ``number`` as in docs/benchmarks.md's list of workloads, ``run(ctx) -> Section``."""

    name: str
    number: int
    title: str
    run: Callable[[BenchContext], Section]


WORKLOADS: dict[str, Workload] = {}


def workload(name: str, number: int, title: str):
    """Decorator: register ``run(ctx) -> Section`` under ``name``."""

    def register(run: Callable[[BenchContext], Section]):
        if name in WORKLOADS:
            raise ValueError(f"workload {name!r} registered twice")
        WORKLOADS[name] = Workload(name, number, title, run)
        return run

    return register


def sized(ctx: BenchContext, quick, full):
    """``quick`` in quick mode, else ``full`` (sizes of a workload)."""
    return quick if ctx.quick else full


def count_label(n: int) -> str:
    """``100000 -> "1e5"`` for powers of ten, else the number itself (``4096 -> "4096"``)."""
    mantissa, exponent = f"{n:.0e}".split("e")
    if int(mantissa) == 1 and 10 ** int(exponent) == n and n >= 1000:
        return f"1e{int(exponent)}"
    return str(n)
