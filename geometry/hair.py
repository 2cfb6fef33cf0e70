"""Hair strands: batches of 3D Catmull-Rom splines grown from a sphere (the hair-modeling application).

A strand is a Catmull-Rom spline through ``k`` control points (centripetal
knots by default, reflected phantom ends: :mod:`geometry.catmull_rom`).
:class:`HairStrands` is a :class:`~geometry.curve.CurveFamily`: it keeps a
whole batch as one ``(n, k, 3)`` array and converts every span of every
strand to cubic Bezier form in one vectorized pass (:meth:`HairStrands.to_bezier`),
the layout the GPU renderer draws; :meth:`HairStrands.strand` gives one
strand as a :class:`CatmullRomSpline` when a single curve is needed.

Growth model of :func:`hair_strands` (all per strand, vectorized over strands):

* root ``r`` uniform in area on the sphere of ``radius`` (``surface="sphere"``)
  or on the cap within ``cap_angle`` of the +z pole (``surface="scalp"``):
  ``z = R u`` with ``u`` uniform in ``[cos(cap_angle), 1]`` and a uniform
  azimuth; the normal is ``r / R``;
* a centreline of ``k - 1`` equal steps of ``length_j / (k - 1)``; the
  direction starts along the normal and each step adds ``gravity`` times the
  step fraction of ``-z`` (drooping) plus a little random wander, then is
  renormalized;
* a helical curl around the centreline: offset
  ``curl_j s (cos(phase + 2 pi turns s) e1 + sin(...) e2)`` at arc fraction
  ``s``, with ``e1, e2`` perpendicular to the normal (growing from 0 at the
  root, so the root stays on the surface);
* control points that end up inside the sphere are pushed radially out to
  ``1.001 R`` (the head is solid).
"""

from __future__ import annotations

import numbers

import numpy as np

from .validation import GeometryError, as_float_array, as_int, as_scalar, positive_scalar, require_finite
from .curve import BezierNets, CurveFamily
from .catmull_rom import CatmullRomSpline, extend_with_phantoms, knot_gaps, parameterization_alpha, span_bezier

#: Allowed ``surface`` values of :func:`hair_strands`.
SURFACES = ("scalp", "sphere")


class HairStrands(CurveFamily):
    """A batch of ``n`` Catmull-Rom strands with ``k`` control points each.

    ``control_points``: ``(n, k, 3)``, ``k >= 2``, finite, consecutive points
    of a strand distinct. ``parameterization`` as for
    :class:`CatmullRomSpline` (every strand uses reflected phantom ends, so
    it passes through all its points). ``roots`` and ``normals`` (``(n, 3)``,
    optional) record where the strands were grown from.
    """

    def __init__(self, control_points, parameterization="centripetal", roots=None, normals=None):
        points = require_finite(as_float_array(control_points, "control_points"), "control_points")
        if points.ndim != 3 or points.shape[2] != 3 or points.shape[1] < 2 or points.shape[0] < 1:
            raise GeometryError(
                f"control_points: expected shape (n, k, 3) with n >= 1 strands of k >= 2 points, got {points.shape}"
            )
        self._alpha = parameterization_alpha(parameterization)
        self._parameterization = parameterization
        gaps = knot_gaps(points, self._alpha)
        chords = np.linalg.norm(np.diff(points, axis=1), axis=2)
        if np.any((gaps <= 0) | (chords == 0)):
            strand, span = (int(i) for i in np.argwhere((gaps <= 0) | (chords == 0))[0])
            raise GeometryError(
                f"control_points: strand {strand} repeats a point at {span} -> {span + 1}; consecutive control "
                "points of a strand must differ"
            )
        self._points = np.array(points)
        self._knots = np.concatenate([np.zeros((points.shape[0], 1)), np.cumsum(gaps, axis=1)], axis=1)
        self._roots = self._optional_rows(roots, "roots")
        self._normals = self._optional_rows(normals, "normals")
        for array in (self._points, self._knots):
            array.setflags(write=False)

    def _optional_rows(self, value, name: str):
        if value is None:
            return None
        array = np.array(require_finite(as_float_array(value, name), name))
        if array.shape != (self._points.shape[0], 3):
            raise GeometryError(f"{name}: expected shape ({self._points.shape[0]}, 3), got {array.shape}")
        array.setflags(write=False)
        return array

    # -- properties ---------------------------------------------------------------
    @property
    def control_points(self) -> np.ndarray:
        """``(n, k, 3)`` control points (read-only float64)."""
        return self._points

    @property
    def knots(self) -> np.ndarray:
        """``(n, k)`` knots of every strand, ``t_0 = 0`` (the rule of :class:`CatmullRomSpline`)."""
        return self._knots

    @property
    def roots(self) -> np.ndarray | None:
        """``(n, 3)`` root positions on the surface, if known."""
        return self._roots

    @property
    def normals(self) -> np.ndarray | None:
        """``(n, 3)`` unit surface normals at the roots, if known."""
        return self._normals

    @property
    def parameterization(self):
        return self._parameterization

    @property
    def strand_count(self) -> int:
        return self._points.shape[0]

    @property
    def points_per_strand(self) -> int:
        return self._points.shape[1]

    @property
    def segments_per_strand(self) -> int:
        """Cubic spans per strand, ``k - 1``."""
        return self._points.shape[1] - 1

    @property
    def dimension(self) -> int:
        """3: strands are space curves."""
        return 3

    @property
    def piece_count(self) -> int:
        """Cubic spans of the batch, ``n * (k - 1)``."""
        return self.strand_count * self.segments_per_strand

    def __len__(self) -> int:
        return self.strand_count

    def curve(self, index: int) -> CatmullRomSpline:
        """Strand ``index`` (the :class:`~geometry.curve.CurveFamily` name of :meth:`strand`)."""
        return self.strand(index)

    def __repr__(self) -> str:
        return (
            f"HairStrands(strands={self.strand_count}, points_per_strand={self.points_per_strand}, "
            f"parameterization={self._parameterization!r})"
        )

    # -- conversions ----------------------------------------------------------------
    def strand(self, index: int) -> CatmullRomSpline:
        """Strand ``index`` (negative counts from the end) as a :class:`CatmullRomSpline`."""
        count = self.strand_count
        index = as_int(index, "index", minimum=-count, maximum=count - 1)
        return CatmullRomSpline(self._points[index], parameterization=self._parameterization)

    def to_bezier_control_points(self) -> np.ndarray:
        """Exact cubic Bezier control points of every span: ``(n * (k - 1), 4, 3)``.

        Rows ``i * (k - 1) .. (i + 1) * (k - 1) - 1`` are strand ``i``'s spans in
        order, equal to ``strand(i).bezier_control_points``; span ``j`` covers
        ``[knots[i, j], knots[i, j + 1]]`` mapped to ``u`` in [0, 1].
        """
        return span_bezier(*extend_with_phantoms(self._points, self._knots)).reshape(-1, 4, 3)

    def to_bezier(self) -> BezierNets:
        """Every span as a cubic piece (:meth:`to_bezier_control_points`), strand ``i`` owning rows
        ``i * (k - 1) .. (i + 1) * (k - 1) - 1``."""
        spans = self.segments_per_strand
        return BezierNets(self.to_bezier_control_points(),
                          np.repeat(np.arange(self.strand_count, dtype=np.int64), spans), self.strand_count)

    def frame_points(self) -> np.ndarray:
        """The control points ``(n * k, 3)``: Catmull-Rom strands pass through them."""
        return self._points.reshape(-1, 3)


def _unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def _as_generator(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (numbers.Integral, np.integer)) or seed < 0:
        raise GeometryError(f"seed: expected a non-negative integer or a numpy Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def hair_strands(
    n: int,
    points_per_strand: int = 8,
    *,
    surface: str = "scalp",
    radius: float = 1.0,
    cap_angle: float = 1.9,
    length: float = 0.8,
    length_variation: float = 0.2,
    gravity: float = 1.2,
    curl: float = 0.04,
    curl_turns: float = 2.0,
    wander: float = 0.05,
    parameterization="centripetal",
    seed=0,
) -> HairStrands:
    """Grow ``n`` strands of ``points_per_strand`` control points (see the module notes).

    ``surface``: ``"scalp"`` (cap within ``cap_angle`` radians of +z) or
    ``"sphere"`` (all of it; ``cap_angle`` unused); ``radius`` of the sphere (length units). ``length``: mean
    strand length, varied uniformly by ``+-length_variation`` (a fraction).
    ``gravity``: droop per unit length (0 = straight along the normal).
    ``curl``: helix radius (length units) reached at the tip, with
    ``curl_turns`` turns along the strand. ``wander``: random direction
    change per step. ``seed``: an integer or a ``numpy.random.Generator``;
    the same seed gives the same strands.
    """
    n = as_int(n, "n", minimum=1)
    k = as_int(points_per_strand, "points_per_strand", minimum=2)
    if surface not in SURFACES:
        raise GeometryError(f"surface: unknown value {surface!r}; use one of {', '.join(map(repr, SURFACES))}")
    radius = positive_scalar(radius, "radius")
    cap_angle = positive_scalar(cap_angle, "cap_angle")
    if cap_angle > np.pi:
        raise GeometryError(f"cap_angle: must be in (0, pi], got {cap_angle!r}")
    length = positive_scalar(length, "length")
    length_variation = as_scalar(length_variation, "length_variation")
    if not 0.0 <= length_variation < 1.0:
        raise GeometryError(f"length_variation: must be in [0, 1), got {length_variation!r}")
    gravity, curl, curl_turns, wander = (
        as_scalar(value, name)
        for value, name in ((gravity, "gravity"), (curl, "curl"), (curl_turns, "curl_turns"), (wander, "wander"))
    )
    for value, name in ((gravity, "gravity"), (curl, "curl"), (wander, "wander")):
        if value < 0:
            raise GeometryError(f"{name}: must be >= 0, got {value!r}")
    parameterization_alpha(parameterization)
    rng = _as_generator(seed)

    # Roots uniform in area: z uniform on [cos(cap), 1] (Archimedes), azimuth uniform.
    bottom = np.cos(cap_angle) if surface == "scalp" else -1.0
    z = rng.uniform(bottom, 1.0, n)
    azimuth = rng.uniform(0.0, 2.0 * np.pi, n)
    ring = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    normals = np.stack([ring * np.cos(azimuth), ring * np.sin(azimuth), z], axis=-1)
    roots = radius * normals

    # A frame (e1, e2) perpendicular to each normal for the curl.
    helper = np.where(np.abs(normals[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = _unit(np.cross(normals, helper))
    e2 = np.cross(normals, e1)

    lengths = length * (1.0 + length_variation * rng.uniform(-1.0, 1.0, n))
    step = (lengths / (k - 1))[:, None]
    phase = rng.uniform(0.0, 2.0 * np.pi, n)[:, None]
    curl_radius = curl * rng.uniform(0.5, 1.5, n)[:, None]
    down = np.array([0.0, 0.0, -1.0])

    centre = np.empty((n, k, 3))
    centre[:, 0] = roots
    direction = normals.copy()
    for j in range(1, k):
        centre[:, j] = centre[:, j - 1] + step * direction
        direction = _unit(direction + gravity * step * down + wander * rng.normal(size=(n, 3)))
    fraction = np.linspace(0.0, 1.0, k)[None, :]
    angle = phase + 2.0 * np.pi * curl_turns * fraction
    offset = (curl_radius * fraction)[..., None] * (
        np.cos(angle)[..., None] * e1[:, None, :] + np.sin(angle)[..., None] * e2[:, None, :]
    )
    points = centre + offset
    # The head is solid: push control points (not the roots) out of the sphere.
    grown = points[:, 1:]
    distance = np.linalg.norm(grown, axis=-1, keepdims=True)
    floor = 1.001 * radius
    outward = np.where(distance > 0, grown / np.where(distance > 0, distance, 1.0), normals[:, None, :])
    points[:, 1:] = np.where(distance < floor, floor * outward, grown)
    return HairStrands(points, parameterization=parameterization, roots=roots, normals=normals)
