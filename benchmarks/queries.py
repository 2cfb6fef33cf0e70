"""Query workload (10): point inversion and curve-curve intersection of cubic Bezier curves, against ``bezier``.

``bezier`` answers point inversion only for points on the curve
(``Curve.locate``, one point per call) and intersections pair by pair
(``Curve.intersect``); both rows time those same questions, ours vectorized
over the points (:meth:`Curve.project`) and pair by pair
(:meth:`Curve.intersections`).
"""

from __future__ import annotations

import numpy as np

from curvepatch.geometry import BezierCurve

from .harness import BenchContext, Peer, Section, compare, count_label, sized, workload

#: An S-shaped cubic without a loop, so each of its points has one parameter.
S_CURVE = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [3.0, 1.0]])


def _nodes(control_points: np.ndarray):
    import bezier

    return bezier.Curve(np.asfortranarray(control_points.T), degree=control_points.shape[0] - 1)


def _locate_peer(points: np.ndarray, subset: int, reference) -> Peer:
    """``bezier.Curve.locate`` point by point on the first ``subset`` points."""

    def prepare():
        curve = _nodes(S_CURVE)
        columns = [np.asfortranarray(p[:, None]) for p in points[:subset]]
        return lambda: np.array([curve.locate(column) for column in columns], dtype=np.float64)

    note = f"on the first {subset} points" if subset < points.shape[0] else ""
    return Peer("bezier", prepare, tolerance=1e-10, points=subset, reference=reference, note=note)


def _pairs(count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random cubic pairs in the unit square whose control boxes overlap (most of them cross)."""
    rng = np.random.default_rng(10)
    return [(rng.uniform(0.0, 1.0, (4, 2)), rng.uniform(0.0, 1.0, (4, 2))) for _ in range(count)]


def _sorted(parameters: np.ndarray) -> np.ndarray:
    return parameters[np.lexsort((parameters[:, 1], parameters[:, 0]))]


def _intersect_peer(pairs) -> Peer:
    def prepare():
        curves = [(_nodes(a), _nodes(b)) for a, b in pairs]
        return lambda: [first.intersect(second).T for first, second in curves]

    def convert(result):
        return np.concatenate([_sorted(np.asarray(p, dtype=np.float64).reshape(-1, 2)) for p in result])

    return Peer("bezier", prepare, tolerance=1e-9, points=len(pairs), convert=convert)


@workload("queries", 10, "Closest points and intersections of cubic Bezier curves")
def queries(ctx: BenchContext) -> Section:
    section = Section("queries", "Closest points and intersections of cubic Bezier curves")
    count = sized(ctx, 200, 5000)
    subset = min(count, sized(ctx, 200, 1000))
    curve = BezierCurve(S_CURVE)
    t = np.random.default_rng(11).uniform(0.0, 1.0, count)
    points = curve.evaluate(t)
    section.rows.append(
        compare(
            ctx,
            "point inversion (points on the curve)",
            f"{count_label(count)} points",
            lambda: curve.project(points)[0],
            count,
            [_locate_peer(points, subset, lambda: curve.project(points[:subset])[0])],
        )
    )
    pairs = _pairs(sized(ctx, 10, 100))
    bezier_pairs = [(BezierCurve(a), BezierCurve(b)) for a, b in pairs]
    section.rows.append(
        compare(
            ctx,
            "curve-curve intersection",
            f"{len(pairs)} cubic pairs",
            lambda: np.concatenate([_sorted(a.intersections(b).parameters) for a, b in bezier_pairs]),
            len(pairs),
            [_intersect_peer(pairs)],
        )
    )
    section.notes.append(
        "Point inversion: an S-shaped cubic, parameters uniform in [0, 1]; ours is the global closest point "
        "(Curve.project), the peer solves B(s) = p (Curve.locate), one call per point. Intersections: cubic "
        "pairs with control points uniform in the unit square, every intersection's parameters on both curves."
    )
    return section
