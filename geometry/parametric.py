"""Curves given by expressions in ``t``: the cycloid ``(t - sin t, 1 - cos t)`` and friends.

``ParametricCurve(x="t - sin(t)", y="1 - cos(t)", z=None, domain=(0, 2*pi))``
parses each coordinate with :mod:`geometry.expression` (a hand-written
parser; never Python ``eval``). The one tree per coordinate gives the numpy
evaluation, exact derivatives of any order by symbolic differentiation (the
tangent vector ``(x'(t), y'(t))``), and GLSL for the GPU.

Such a curve is not polynomial, so it has no exact Bezier form: it is a
:class:`~geometry.curve.NativeCurve` (``to_bezier`` refuses,
:meth:`ParametricCurve.flatten` subdivides the curve itself,
:meth:`ParametricCurve.glsl` gives the GPU its evaluation and
:meth:`~geometry.curve.NativeCurve.segment_bound` its uniform count).
"""

from __future__ import annotations

import inspect
import math
import re
from typing import Callable

import numpy as np

from .validation import GeometryError, as_int, positive_scalar
from .curve import NativeCurve
from .expression import Node, _format_number, _glsl_float, parse_constant, parse_expression
from .flatten import _segment_distances

_COMPONENT_NAMES = ("x", "y", "z")
#: Uniform pieces ``flatten`` starts from, so no feature hides between two probes.
FLATTEN_INITIAL_PIECES = 16
#: Bisection depth cap of ``flatten`` (pieces down to 2^-40 of the initial ones).
FLATTEN_MAX_DEPTH = 40
#: ``flatten`` gives up (GeometryError) rather than produce more vertices than this.
FLATTEN_MAX_VERTICES = 1 << 20
#: Derivative trees deeper than this are refused (they would overflow the recursion).
_MAX_DERIVATIVE_DEPTH = 200
#: Derivative trees larger than this (nodes, repeats counted) are refused: text and GLSL grow with it.
MAX_DERIVATIVE_SIZE = 20000
#: Uniform probes of the continuity check at construction (a pole or a jump between two of them is
#: then followed by halving the interval whose chord stands out).
CONTINUITY_PROBES = 4096
#: Halvings the continuity check follows a suspect interval through: a continuous curve's chord
#: shrinks by about 2^-48 there, a pole's grows and a jump's stays.
_CONTINUITY_HALVINGS = 48
#: Intervals (the longest chords among those at least as long as both neighbours) the continuity check follows.
_CONTINUITY_SUSPECTS = 16
_GLSL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def _glsl_powi(name: str) -> str:
    return (
        f"float {name}(float x, int n) {{  // x^n for integer n, exact sign for x < 0\n"
        "    float base = n < 0 ? 1.0 / x : x;\n"
        "    int k = abs(n);\n"
        "    float result = 1.0;\n"
        "    while (k > 0) {  // repeated squaring\n"
        "        if ((k & 1) != 0) result *= base;\n"
        "        base *= base;\n"
        "        k >>= 1;\n"
        "    }\n"
        "    return result;\n"
        "}\n"
    )


class ParametricCurve(NativeCurve):
    """A 2D or 3D curve ``(x(t), y(t)[, z(t)])`` with ``t`` in ``domain``.

    ``x``, ``y``, ``z``: expression strings in ``t`` (grammar in
    :mod:`geometry.expression`); ``z=None`` makes a 2D curve. ``domain``:
    ``(lo, hi)`` with ``lo < hi``, each a number or a constant expression such
    as ``"2*pi"``. Points have shape ``S + (d,)``, ``d = 2`` or ``3``.

    Every expression must be finite on the whole domain: a NaN/inf value met
    while evaluating (log of a negative number, division by zero, a vertical
    tangent in a derivative) is a GeometryError naming the coordinate and
    the parameter. A curve that is finite at every sample but jumps between
    two (a pole such as ``1/(t - 0.1234567)`` strictly inside the domain, or
    a step) is refused when it is made, as no polyline can follow it.
    """

    def __init__(self, x, y, z=None, domain=(0.0, 2.0 * math.pi)):
        sources = [x, y] + ([] if z is None else [z])
        self._sources = tuple(
            source if isinstance(source, str) else self._number_source(source, name)
            for source, name in zip(sources, _COMPONENT_NAMES)
        )
        self._components = tuple(
            parse_expression(source, name) for source, name in zip(self._sources, _COMPONENT_NAMES)
        )
        self._domain = self._parse_domain(domain)
        self._derivatives: list[tuple[Node, ...]] = [self._components]
        self._require_continuous()

    def _require_continuous(self) -> None:
        """GeometryError when the curve jumps between samples: a pole or a step inside the domain.

        The curve is probed at :data:`CONTINUITY_PROBES` uniform parameters;
        the intervals with the longest chords among those at least as long as
        both neighbours' (an interval around a pole is one) are halved
        repeatedly, keeping the half with the longer chord. A
        continuous curve's chord then shrinks towards 0; one that stays at
        least half as long as it started spans a discontinuity. Probes where
        the curve is not finite are left to :meth:`evaluate`'s error.
        """
        lo, hi = self._domain
        t = np.linspace(lo, hi, CONTINUITY_PROBES + 1)
        points = self._raw(self._components, t)
        finite = np.all(np.isfinite(points), axis=-1)
        with np.errstate(over="ignore", invalid="ignore"):
            chords = np.linalg.norm(np.diff(points, axis=0), axis=-1)
        chords = np.where(finite[:-1] & finite[1:] & np.isfinite(chords), chords, 0.0)
        neighbours = np.maximum(np.concatenate([[0.0], chords[:-1]]), np.concatenate([chords[1:], [0.0]]))
        peaks = np.flatnonzero((chords >= neighbours) & (chords > 0.0))
        suspects = peaks[np.argsort(chords[peaks])[-_CONTINUITY_SUSPECTS:]]
        a, b, pa, pb = t[suspects], t[suspects + 1], points[suspects], points[suspects + 1]
        active = np.ones(suspects.size, dtype=bool)
        with np.errstate(all="ignore"):  # a suspect whose midpoint is not finite stops (active is False)
            self._follow(a, b, pa, pb, active)
        with np.errstate(over="ignore", invalid="ignore"):
            jumps = np.flatnonzero(np.linalg.norm(pb - pa, axis=-1) >= 0.5 * chords[suspects])
        if jumps.size:
            k = jumps[0]
            raise GeometryError(
                f"domain: the curve jumps (a pole or a step) between t = {float(a[k])!r} and t = {float(b[k])!r}, "
                f"inside [{lo!r}, {hi!r}]; no polyline follows it: split the domain there into two curves"
            )

    def _follow(self, a: np.ndarray, b: np.ndarray, pa: np.ndarray, pb: np.ndarray, active: np.ndarray) -> None:
        """Halve the intervals ``[a, b]`` (points ``pa``, ``pb``) in place, keeping the half whose chord
        is longer, while ``active``."""
        for _ in range(_CONTINUITY_HALVINGS):
            m = 0.5 * (a + b)
            pm = self._raw(self._components, m)
            active &= (a < m) & (m < b) & np.all(np.isfinite(pm), axis=-1)
            left = active & (np.linalg.norm(pm - pa, axis=-1) >= np.linalg.norm(pb - pm, axis=-1))
            right = active & ~left
            b[left], pb[left] = m[left], pm[left]
            a[right], pa[right] = m[right], pm[right]

    @staticmethod
    def _number_source(value, name: str) -> str:
        if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
            return repr(parse_constant(value, name))
        raise GeometryError(f"{name}: expected an expression string such as 't - sin(t)', got {value!r}")

    @staticmethod
    def _parse_domain(domain) -> tuple[float, float]:
        if isinstance(domain, str) or not hasattr(domain, "__len__") or len(domain) != 2:
            raise GeometryError(f"domain: expected a pair (lo, hi), e.g. (0, '2*pi'), got {domain!r}")
        lo = parse_constant(domain[0], "domain[0]")
        hi = parse_constant(domain[1], "domain[1]")
        if not lo < hi:
            raise GeometryError(f"domain: need lo < hi, got ({lo!r}, {hi!r})")
        if not math.isfinite(hi - lo):
            raise GeometryError(f"domain: hi - lo overflows for ({lo!r}, {hi!r}); give a narrower domain")
        return (lo, hi)

    # -- presets -------------------------------------------------------------------------
    @classmethod
    def preset(cls, name: str, /, **parameters) -> "ParametricCurve":
        """A named curve: ``cycloid``, ``circle``, ``ellipse``, ``lissajous``, ``helix``, ``epicycloid``.

        Keyword ``parameters`` override the preset's defaults (see
        :func:`parametric_presets` for the formulas); each is a number or a
        constant expression string like ``"pi/2"``.
        """
        if name not in _PRESETS:
            raise GeometryError(f"name: unknown preset {name!r}; choose one of {', '.join(sorted(_PRESETS))}")
        builder = _PRESETS[name]
        accepted = list(inspect.signature(builder).parameters)
        for key in parameters:
            if key not in accepted:
                raise GeometryError(
                    f"{key}: not a parameter of the {name!r} preset; it takes {', '.join(accepted)}"
                )
        return builder(**parameters)

    # -- the Curve contract -----------------------------------------------------------------
    @property
    def domain(self) -> tuple[float, float]:
        return self._domain

    @property
    def dimension(self) -> int:
        return len(self._components)

    @property
    def sources(self) -> tuple[str, ...]:
        """The coordinate expressions as given."""
        return self._sources

    @property
    def expressions(self) -> tuple[str, ...]:
        """The coordinate expressions as parsed, printed with minimal parentheses."""
        return tuple(str(node) for node in self._components)

    def derivative_expressions(self, order: int = 1) -> tuple[str, ...]:
        """The ``order``-th derivative of each coordinate as expression text."""
        return tuple(str(node) for node in self._derivative_nodes(as_int(order, "order", minimum=0)))

    def __repr__(self) -> str:
        parts = ", ".join(f"{name}={text!r}" for name, text in zip(_COMPONENT_NAMES, self.expressions))
        return f"ParametricCurve({parts}, domain=({self._domain[0]!r}, {self._domain[1]!r}))"

    def _derivative_nodes(self, order: int) -> tuple[Node, ...]:
        while len(self._derivatives) <= order:
            nodes = tuple(node.derivative() for node in self._derivatives[-1])
            deepest = max(node.depth() for node in nodes)
            largest = max(node.size for node in nodes)
            if deepest > _MAX_DERIVATIVE_DEPTH or largest > MAX_DERIVATIVE_SIZE:
                raise GeometryError(
                    f"order: derivative {len(self._derivatives)} of this curve is too large an expression "
                    f"({largest} nodes, {deepest} levels; limits {MAX_DERIVATIVE_SIZE} and {_MAX_DERIVATIVE_DEPTH}); "
                    "simplify the expressions or ask for a lower order"
                )
            self._derivatives.append(nodes)
        return self._derivatives[order]

    def _raw(self, nodes: tuple[Node, ...], t: np.ndarray) -> np.ndarray:
        """Evaluate ``nodes`` at validated ``t`` without checking the result: ``S + (d,)``."""
        with np.errstate(all="ignore"):
            columns = [np.broadcast_to(np.asarray(node.evaluate(t), dtype=np.float64), t.shape) for node in nodes]
        return np.stack(columns, axis=-1)

    def _checked(self, nodes: tuple[Node, ...], t: np.ndarray, order: int) -> np.ndarray:
        values = self._raw(nodes, t)
        bad = ~np.isfinite(values)
        if bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            component = index[-1]
            parameter = float(t[index[:-1]])
            name = _COMPONENT_NAMES[component] + "'" * order if order <= 3 else f"d^{order}{_COMPONENT_NAMES[component]}"
            what = "" if order == 0 else f" (derivative {order} of {self.expressions[component]!r})"
            raise GeometryError(
                f"{name}: {str(nodes[component])!r}{what} is not finite ({float(values[index])!r}) at t = {parameter!r}, "
                f"inside the domain [{self._domain[0]!r}, {self._domain[1]!r}]; "
                "the expression must be defined there (log/sqrt of negatives, division by zero)"
            )
        return values

    def evaluate(self, t):
        """Points at ``t`` (any shape ``S``, inside the domain) -> ``S + (d,)``."""
        t = self._check_t(t)
        return self._checked(self._components, t, 0)

    def derivative(self, t, order: int = 1):
        """Exact ``order``-th derivative (symbolic, then evaluated) -> ``S + (d,)``."""
        order = as_int(order, "order", minimum=0)
        t = self._check_t(t)
        return self._checked(self._derivative_nodes(order), t, order)

    def flatten(self, tolerance: float) -> np.ndarray:
        """Polyline ``(m, d)`` within ``tolerance`` of the curve, ends included.

        Adaptive bisection on the curve itself, starting from
        :data:`FLATTEN_INITIAL_PIECES` uniform pieces. A piece ``[a, b]`` with
        ``h = b - a`` is kept when both

        * the chord midpoint test: ``dist(C((a+b)/2), segment C(a)C(b)) <= tolerance``;
        * the second-derivative bound ``|C(t) - L(t)| <= h^2/8 max|C''|``
          (``L`` the chord's linear interpolant) is ``<= tolerance``, with
          ``max|C''|`` estimated from five samples over the piece;

        otherwise it is split at its midpoint. Depth is capped at
        :data:`FLATTEN_MAX_DEPTH` (pieces at the cap are kept, so a cusp with
        unbounded ``C''`` still terminates), and a tolerance that would need
        more than :data:`FLATTEN_MAX_VERTICES` vertices is a GeometryError.
        """
        tolerance = positive_scalar(tolerance, "tolerance")
        lo, hi = self._domain
        edges = np.linspace(lo, hi, FLATTEN_INITIAL_PIECES + 1)
        a, b = edges[:-1], edges[1:]
        accepted = [np.array([hi])]
        second = self._derivative_nodes(2)
        probes = np.linspace(0.0, 1.0, 5)
        for depth in range(FLATTEN_MAX_DEPTH + 1):
            h = b - a
            mid = 0.5 * (a + b)
            pa, pm, pb = (self._checked(self._components, s, 0) for s in (a, mid, b))
            deviation = _segment_distances(pm, pa, pb)
            curvature_samples = self._raw(second, a[:, None] + h[:, None] * probes)
            bound_magnitude = np.linalg.norm(curvature_samples, axis=-1)
            bound_magnitude = np.where(np.isfinite(bound_magnitude), bound_magnitude, np.inf).max(axis=1)
            bound = h * h / 8.0 * bound_magnitude
            keep = ((deviation <= tolerance) & (bound <= tolerance)) | (depth == FLATTEN_MAX_DEPTH)
            accepted.append(a[keep])
            split = ~keep
            if not split.any():
                break
            if 2 * int(split.sum()) + sum(part.size for part in accepted) > FLATTEN_MAX_VERTICES:
                raise GeometryError(
                    f"tolerance: {tolerance!r} would need more than {FLATTEN_MAX_VERTICES} polyline vertices "
                    "on this curve; use a larger tolerance"
                )
            a = np.concatenate([a[split], mid[split]])
            b = np.concatenate([mid[split], b[split]])
        return self.evaluate(np.sort(np.concatenate(accepted)))

    # -- GLSL -------------------------------------------------------------------------------
    def glsl_expressions(self, order: int = 0, name: str = "parametric") -> tuple[str, ...]:
        """GLSL expressions in a ``float t`` for the ``order``-th derivative of each coordinate.

        Integer powers call the helper ``<name>_powi`` that :meth:`glsl` defines.
        """
        name = self._check_glsl_name(name)
        nodes = self._derivative_nodes(as_int(order, "order", minimum=0))
        return tuple(node.glsl(f"{name}_powi") for node in nodes)

    @staticmethod
    def _check_glsl_name(name) -> str:
        if not isinstance(name, str) or not _GLSL_NAME.match(name) or name.startswith("gl_") or "__" in name:
            raise GeometryError(
                f"name: {name!r} is not a usable GLSL identifier prefix; use letters, digits and single "
                "underscores, starting with a letter and not with 'gl_'"
            )
        return name

    def glsl(self, name: str = "parametric") -> str:
        """GLSL 4.30 source for this curve (only core built-ins), to be included in a shader.

        Defines, for the prefix ``name``::

            const vec2 <name>_domain;                      // (lo, hi)
            vec3 <name>_position(float t);                 // C(t)
            vec3 <name>_derivative(float t);               // C'(t)
            vec3 <name>_second_derivative(float t);        // C''(t)

        2D curves return ``z = 0``. Constants ``pi`` and ``e`` become float
        literals with all float64 digits. ``u^n`` with a constant integer
        ``n`` becomes ``<name>_powi(u, n)``, exact repeated squaring that is
        correct for negative ``u`` (GLSL's ``pow(x, y)`` is undefined for
        ``x < 0``); other exponents use ``pow`` and need a positive base.
        """
        name = self._check_glsl_name(name)
        powi = f"{name}_powi"
        orders = {"position": 0, "derivative": 1, "second_derivative": 2}
        trees = {label: self._derivative_nodes(order) for label, order in orders.items()}
        lines = [f"// curvepatch ParametricCurve '{name}': " + ", ".join(
            f"{c} = {e}" for c, e in zip(_COMPONENT_NAMES, self.expressions)
        )]
        lo, hi = self._domain
        lines.append(f"const vec2 {name}_domain = vec2({_glsl_float(lo)}, {_glsl_float(hi)});")
        if any(node.uses_integer_power() for nodes in trees.values() for node in nodes):
            lines.append(_glsl_powi(powi).rstrip("\n"))
        for label, nodes in trees.items():
            parts = [node.glsl(powi) for node in nodes] + ["0.0"] * (3 - len(nodes))
            lines.append(f"vec3 {name}_{label}(float t) {{")
            lines.append(f"    return vec3({', '.join(parts)});")
            lines.append("}")
        return "\n".join(lines) + "\n"


# -- presets ---------------------------------------------------------------------------------------
def _literal(value, name: str) -> str:
    """A preset parameter as expression text: a parenthesized constant expression or a number."""
    number = parse_constant(value, name)
    if isinstance(value, str):
        return f"({value})"
    text = _format_number(number)
    return f"({text})" if number < 0 else text


def _scaled(value, name: str, expression: str) -> str:
    """``value*expression``, or just ``expression`` when ``value`` is the number 1."""
    return expression if value == 1 else f"{_literal(value, name)}*{expression}"


def _cycloid(radius=1.0, turns=1) -> ParametricCurve:
    """The cycloid, a point on a rolling circle: ``r (t - sin t, 1 - cos t)``, ``t in [0, 2 pi turns]``."""
    if radius == 1:  # the expressions as the lecture writes them
        x, y = "t - sin(t)", "1 - cos(t)"
    else:
        x, y = _scaled(radius, "radius", "(t - sin(t))"), _scaled(radius, "radius", "(1 - cos(t))")
    return ParametricCurve(x, y, domain=(0.0, _scaled(turns, "turns", "2*pi")))


def _circle(radius=1.0) -> ParametricCurve:
    """``r (cos t, sin t)``, ``t in [0, 2 pi]``."""
    return ParametricCurve(_scaled(radius, "radius", "cos(t)"), _scaled(radius, "radius", "sin(t)"), domain=(0.0, "2*pi"))


def _ellipse(a=2.0, b=1.0) -> ParametricCurve:
    """``(a cos t, b sin t)``, ``t in [0, 2 pi]``."""
    return ParametricCurve(_scaled(a, "a", "cos(t)"), _scaled(b, "b", "sin(t)"), domain=(0.0, "2*pi"))


def _lissajous(a=3.0, b=2.0, delta="pi/2") -> ParametricCurve:
    """``(sin(a t + delta), sin(b t))``, ``t in [0, 2 pi]`` (closed for integer ``a``, ``b``)."""
    return ParametricCurve(
        f"sin({_scaled(a, 'a', 't')} + {_literal(delta, 'delta')})", f"sin({_scaled(b, 'b', 't')})", domain=(0.0, "2*pi")
    )


def _helix(radius=1.0, pitch=0.5, turns=3) -> ParametricCurve:
    """3D ``(r cos t, r sin t, pitch t / (2 pi))``, ``t in [0, 2 pi turns]``: rises ``pitch`` per turn."""
    return ParametricCurve(
        _scaled(radius, "radius", "cos(t)"),
        _scaled(radius, "radius", "sin(t)"),
        f"{_scaled(pitch, 'pitch', 't')}/(2*pi)",
        domain=(0.0, _scaled(turns, "turns", "2*pi")),
    )


def _epicycloid(R=3.0, r=1.0, turns=1) -> ParametricCurve:
    """A circle of radius ``r`` rolling outside one of radius ``R``, ``t in [0, 2 pi turns]``:
    ``((R + r) cos t - r cos(k t), (R + r) sin t - r sin(k t))`` with ``k = (R + r) / r``.
    For ``R / r = p / q`` in lowest terms the curve closes after ``turns = q`` with ``p`` cusps."""
    big = positive_scalar(parse_constant(R, "R"), "R")
    small = positive_scalar(parse_constant(r, "r"), "r")
    k = (big + small) / small
    outer, inner = _scaled(big + small, "R", "{f}(t)"), _scaled(small, "r", "{f}(" + _scaled(k, "R", "t") + ")")
    return ParametricCurve(
        f"{outer} - {inner}".replace("{f}", "cos"),
        f"{outer} - {inner}".replace("{f}", "sin"),
        domain=(0.0, _scaled(turns, "turns", "2*pi")),
    )


_PRESETS: dict[str, Callable[..., ParametricCurve]] = {
    "cycloid": _cycloid,
    "circle": _circle,
    "ellipse": _ellipse,
    "lissajous": _lissajous,
    "helix": _helix,
    "epicycloid": _epicycloid,
}


def parametric_presets() -> dict[str, ParametricCurve]:
    """Every preset with its default parameters, by name (see :meth:`ParametricCurve.preset`)."""
    return {name: builder() for name, builder in _PRESETS.items()}
