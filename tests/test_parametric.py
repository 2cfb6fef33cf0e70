"""ParametricCurve and its expression language: grammar, symbolic derivatives, flattening, presets.

Oracles: closed forms (cycloid, circle, helix, ellipse via scipy's complete
elliptic integral), complex-step differentiation for the symbolic
derivatives (f'(t) = Im f(t + ih) / h, exact to rounding for analytic f),
and, for operator precedence only, Python's own arithmetic on generated
strings of float literals (the library itself never calls eval).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import ellipe

from curvepatch.geometry import DomainError, ExpressionError, GeometryError, ParametricCurve, parametric_presets, polyline_deviation
from curvepatch.geometry import parametric
from curvepatch.geometry.expression import parse_expression


# -- grammar ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "source, value",
    [
        ("-2^2", -4.0),
        ("2^3^2", 512.0),
        ("2**3**2", 512.0),
        ("2^-1", 0.5),
        ("-2**-2", -0.25),
        ("2*3+4", 10.0),
        ("2*(3+4)", 14.0),
        ("8/4/2", 1.0),
        ("8-4-2", 2.0),
        ("--3", 3.0),
        ("+3", 3.0),
        ("1e-3*1000", 1.0),
        (".5 + 2.", 2.5),
        ("6.02E+23 / 6.02e23", 1.0),
        ("pow(2, 10)", 1024.0),
        ("pi - 4*(1 - 1/3 + 1/5 - 1/7)", math.pi - 4 * (1 - 1 / 3 + 1 / 5 - 1 / 7)),
        ("log(e^2)", 2.0),
        ("sqrt(16) + abs(-3) + sign(-2)", 6.0),
        ("tan(pi/4) + cos(0) + sin(0) + exp(0)", 3.0),
    ],
)
def test_precedence_and_literals(source, value):
    assert float(parse_expression(source, "x").evaluate(np.float64(0.0))) == pytest.approx(value, rel=1e-15)


_literals = st.sampled_from(["2.0", "0.5", ".5", "3.", "1e-1", "1.5E0", "t"])


def _python_expressions():
    """(ours, python) string pairs built from the same random tree; '^' and '**' alternate in ours."""
    return st.recursive(
        _literals.map(lambda s: (s, s)),
        lambda inner: st.one_of(
            st.tuples(inner, st.sampled_from(["+", "-", "*", "/"]), inner).map(
                lambda p: (f"{p[0][0]} {p[1]} {p[2][0]}", f"{p[0][1]} {p[1]} {p[2][1]}")
            ),
            st.tuples(inner, st.sampled_from(["^", "**"]), inner).map(
                lambda p: (f"{p[0][0]}{p[1]}{p[2][0]}", f"{p[0][1]}**{p[2][1]}")
            ),
            inner.map(lambda p: (f"-{p[0]}", f"-{p[1]}")),
            inner.map(lambda p: (f"({p[0]})", f"({p[1]})")),
        ),
        max_leaves=8,
    )


@settings(max_examples=50, deadline=None)
@given(_python_expressions())
def test_precedence_matches_python(pair):
    ours, python = pair
    t = 0.7
    try:
        expected = eval(python, {"__builtins__": {}}, {"t": t})  # test oracle only: float literals and t
    except (ZeroDivisionError, OverflowError):
        return
    if isinstance(expected, complex) or not math.isfinite(expected):
        return
    value = float(parse_expression(ours, "x").evaluate(np.float64(t)))
    assert value == pytest.approx(expected, rel=1e-12, abs=1e-300)


def _analytic_expressions():
    """Random expressions analytic for t in [0.5, 1.5] (so complex-step differentiation applies)."""
    leaves = st.sampled_from(["t", "2", "0.5", "pi", "e", "3*t"])
    return st.recursive(
        leaves,
        lambda a: st.one_of(
            st.tuples(a, st.sampled_from(["+", "-", "*"]), a).map(lambda p: f"({p[0]}) {p[1]} ({p[2]})"),
            st.tuples(a, a).map(lambda p: f"({p[0]}) / (2 + sin({p[1]}))"),
            a.map(lambda s: f"sin({s})"),
            a.map(lambda s: f"cos({s})"),
            a.map(lambda s: f"exp(sin({s}))"),
            a.map(lambda s: f"log(2 + cos({s}))"),
            a.map(lambda s: f"sqrt(1 + ({s})^2)"),
            a.map(lambda s: f"tan(sin({s}) / 2)"),
            a.map(lambda s: f"-{s}"),
            a.map(lambda s: f"({s})^3"),
            # (1 + s^2) keeps the negative power's base >= 1: s itself may be identically 0 (t - t),
            # and 0**-2 * 0 is NaN, not an analytic function.
            a.map(lambda s: f"(1 + ({s})^2)**-2 * 0 + pow(2 + sin({s}), 0.5)"),
            st.tuples(a, a).map(lambda p: f"(1.5 + cos({p[0]}))^sin({p[1]})"),
        ),
        max_leaves=6,
    )


def _complex_step(node, t: np.ndarray) -> np.ndarray:
    h = 1e-30
    return np.imag(node.evaluate(t + 1j * h)) / h


@settings(max_examples=50, deadline=None)
@given(_analytic_expressions())
def test_symbolic_derivatives_match_complex_step(source):
    node = parse_expression(source, "x")
    t = np.linspace(0.5, 1.5, 7)
    current = node
    for _order in range(3):
        derivative = current.derivative()
        expected = np.broadcast_to(_complex_step(current, t), t.shape)
        actual = np.broadcast_to(derivative.evaluate(t), t.shape)
        scale = max(1.0, float(np.abs(expected).max()))
        np.testing.assert_allclose(actual, expected, rtol=1e-9, atol=1e-9 * scale)
        current = derivative


@settings(max_examples=50, deadline=None)
@given(_analytic_expressions())
def test_printing_round_trips(source):
    node = parse_expression(source, "x")
    assert parse_expression(str(node), "x") == node  # the parsed tree prints back to itself
    derivative = node.derivative()
    t = np.linspace(0.5, 1.5, 5)
    np.testing.assert_allclose(
        np.broadcast_to(parse_expression(str(derivative), "x").evaluate(t), t.shape),
        np.broadcast_to(derivative.evaluate(t), t.shape),
        rtol=1e-12,
        atol=1e-12,
    )


def test_non_analytic_derivatives_in_closed_form():
    t = np.array([-2.0, -0.5, 0.5, 3.0])
    assert np.array_equal(parse_expression("abs(t)", "x").derivative().evaluate(t), np.sign(t))
    assert np.all(parse_expression("sign(t)", "x").derivative().evaluate(t) == 0)
    np.testing.assert_allclose(parse_expression("tan(t)", "x").derivative().evaluate(t), 1 / np.cos(t) ** 2)


def test_light_simplification():
    curve = ParametricCurve("3*t + 0*sin(t)", "t*1 + 0 - 0", "t^1 + 2^0 + pi")
    assert curve.derivative_expressions(1) == ("3", "1", "1")
    assert curve.derivative_expressions(2) == ("0", "0", "0")
    cycloid = ParametricCurve.preset("cycloid")
    assert cycloid.derivative_expressions(1) == ("1 - cos(t)", "sin(t)")  # the cycloid's tangent, as derived in the lecture
    assert cycloid.derivative_expressions(2) == ("sin(t)", "cos(t)")


def test_syntax_error_points_at_the_column():
    with pytest.raises(ExpressionError) as info:
        ParametricCurve("sin(t))", "t")
    message = str(info.value)
    first, source_line, caret_line = message.splitlines()
    assert first == "x: unexpected ')' at column 7"
    assert caret_line.index("^") - source_line.index("sin") == 6
    assert info.value.field == "x" and info.value.column == 7


@pytest.mark.parametrize(
    "source, pattern",
    [
        ("foo(t)", r"y: unknown function 'foo' at column 1; allowed: .*'t'.*e, pi.*abs, cos, exp, log, pow, sign, sin, sqrt, tan"),
        ("u + 1", r"y: unknown name 'u' at column 1; allowed"),
        ("3t", r"y: unexpected 't' at column 2; missing operator"),
        ("sin", r"y: function 'sin' needs an argument"),
        ("pow(t)", r"y: pow takes 2 argument"),
        ("1e+", r"y: malformed number '1e\+' at column 1"),
        ("", r"y: empty expression"),
        ("t +", r"y: unexpected end of expression at column 4"),
        ("pi(2)", r"y: 'pi' is not a function"),
        ("t @ 2", r"y: unexpected character '@' at column 3"),
        ("sin(t", r"y: expected '\)' to close the call of 'sin'"),
        ("t\n+1", r"y: unexpected character '\\n' at column 2"),
        ("__import__(t)", r"y: unknown function '__import__'"),
        ("__import__('os').system('true')", r"y: unexpected character"),
        ("(" * 300 + "t" + ")" * 300, r"y: expression nested too deeply"),
        ("+".join(["t"] * 200), r"y: expression too deep to evaluate"),
    ],
)
def test_expression_errors_name_the_field(source, pattern):
    with pytest.raises(ExpressionError, match=pattern):
        ParametricCurve("t", source)


def test_non_string_component_and_number_components():
    with pytest.raises(GeometryError, match="x: expected an expression string"):
        ParametricCurve(["t"], "t")
    curve = ParametricCurve(2, "t", domain=(0, 1))
    np.testing.assert_allclose(curve.evaluate([0.0, 1.0]), [[2.0, 0.0], [2.0, 1.0]])


# -- the curve ----------------------------------------------------------------------------------
def test_cycloid_matches_closed_form_and_shapes():
    curve = ParametricCurve(x="t - sin(t)", y="1 - cos(t)", domain=(0, "2*pi"))
    t = np.linspace(0, 2 * np.pi, 33)
    np.testing.assert_allclose(curve.evaluate(t), np.stack([t - np.sin(t), 1 - np.cos(t)], axis=1), atol=1e-15)
    np.testing.assert_allclose(curve.derivative(t), np.stack([1 - np.cos(t), np.sin(t)], axis=1), atol=1e-15)
    np.testing.assert_allclose(curve.derivative(t, 0), curve.evaluate(t))
    assert curve.evaluate(1.0).shape == (2,)
    assert curve.evaluate(np.zeros((3, 4))).shape == (3, 4, 2)
    assert curve.derivative(np.zeros((3, 4)), 3).shape == (3, 4, 2)
    assert curve.dimension == 2 and curve.domain == (0.0, 2 * math.pi)
    assert curve.length() == pytest.approx(8.0, rel=1e-12)  # one arch: 8 r
    interior = t[1:-1]
    np.testing.assert_allclose(curve.curvature(interior), -1 / (4 * np.sin(interior / 2)), rtol=1e-12)
    np.testing.assert_array_equal(curve.breakpoints(), [0.0, 2 * math.pi])


def test_preset_lengths_and_curvatures():
    presets = parametric_presets()
    assert set(presets) == {"cycloid", "circle", "ellipse", "lissajous", "helix", "epicycloid"}
    assert presets["circle"].length() == pytest.approx(2 * math.pi, rel=1e-12)
    np.testing.assert_allclose(presets["circle"].curvature(np.linspace(0, 6, 7)), 1.0, rtol=1e-12)
    a, b = 2.0, 1.0  # ellipse perimeter 4 a E(1 - b^2 / a^2)
    assert presets["ellipse"].length() == pytest.approx(4 * a * ellipe(1 - b**2 / a**2), rel=1e-12)
    helix = presets["helix"]  # r = 1, pitch 0.5, 3 turns
    c = 0.5 / (2 * math.pi)
    assert helix.dimension == 3
    assert helix.length() == pytest.approx(3 * math.hypot(2 * math.pi, 0.5), rel=1e-12)
    np.testing.assert_allclose(helix.curvature(np.linspace(0, 18, 5)), 1 / (1 + c * c), rtol=1e-12)
    assert presets["epicycloid"].length() == pytest.approx(8 * (3 + 1), rel=1e-12)  # 8 (R + r)
    for name in ("circle", "ellipse", "lissajous", "epicycloid"):
        curve = presets[name]
        np.testing.assert_allclose(curve.evaluate(curve.domain[1]), curve.evaluate(curve.domain[0]), atol=1e-12)
    big = ParametricCurve.preset("cycloid", radius=2, turns=2)
    assert big.length() == pytest.approx(2 * 2 * 8.0, rel=1e-12)
    tilted = ParametricCurve.preset("lissajous", a=1, b=1, delta="pi/2")  # (cos t, sin t)
    np.testing.assert_allclose(tilted.evaluate(1.0), [math.cos(1.0), math.sin(1.0)], atol=1e-15)
    assert ParametricCurve.preset("epicycloid", R=5, r=2, turns=2).length() > 0


def test_preset_errors():
    with pytest.raises(GeometryError, match="name: unknown preset 'spiral'; choose one of circle, cycloid"):
        ParametricCurve.preset("spiral")
    with pytest.raises(GeometryError, match="size: not a parameter of the 'circle' preset; it takes radius"):
        ParametricCurve.preset("circle", size=2)
    with pytest.raises(GeometryError, match="radius: "):
        ParametricCurve.preset("circle", radius="t")


def test_domain_validation():
    assert ParametricCurve("t", "t", domain=("-pi", "2*pi")).domain == (-math.pi, 2 * math.pi)
    with pytest.raises(GeometryError, match=r"domain\[1\]: must be a constant expression"):
        ParametricCurve("t", "t", domain=(0, "2*t"))
    with pytest.raises(GeometryError, match="domain: need lo < hi"):
        ParametricCurve("t", "t", domain=(1, 1))
    with pytest.raises(GeometryError, match=r"domain\[0\]: is not finite"):
        ParametricCurve("t", "t", domain=("log(0)", 1))
    with pytest.raises(GeometryError, match="domain: expected a pair"):
        ParametricCurve("t", "t", domain=(0, 1, 2))
    with pytest.raises(GeometryError, match=r"domain\[1\]: unexpected"):
        ParametricCurve("t", "t", domain=(0, "2*"))
    curve = ParametricCurve("t", "t", domain=(0, 1))
    with pytest.raises(DomainError, match="t: .* is outside the domain"):
        curve.evaluate(1.5)
    np.testing.assert_allclose(curve.evaluate(1 + 1e-14), [1.0, 1.0])  # round-off is clamped


def test_non_finite_values_inside_the_domain_name_component_and_parameter():
    curve = ParametricCurve("t", "log(t - 1)", domain=(0, 2))
    with pytest.raises(GeometryError, match=r"y: 'log\(t - 1\)' is not finite \(nan\) at t = 0\.5"):
        curve.evaluate([1.5, 0.5])
    root = ParametricCurve("t", "sqrt(t)", domain=(0, 1))
    with pytest.raises(GeometryError, match=r"y': .*derivative 1 of 'sqrt\(t\)'.* \(inf\) at t = 0\.0"):
        root.derivative(0.0)
    with pytest.raises(GeometryError, match=r"x: '1/t' is not finite \(inf\) at t = 0\.0"):
        ParametricCurve("1/t", "t", domain=(-1, 1)).evaluate(np.linspace(-1, 1, 5))


def test_to_bezier_is_refused_clearly():
    with pytest.raises(GeometryError, match="to_bezier: .*not polynomial.*evaluated natively.*glsl"):
        ParametricCurve.preset("circle").to_bezier()


# -- flattening -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["cycloid", "circle", "ellipse", "lissajous", "helix", "epicycloid"])
@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_flatten_meets_tolerance_on_presets(name, tolerance):
    curve = parametric_presets()[name]
    polyline = curve.flatten(tolerance)
    assert polyline_deviation(curve, polyline, samples=8001) <= tolerance
    np.testing.assert_allclose(polyline[0], curve.evaluate(curve.domain[0]), atol=1e-15)
    np.testing.assert_allclose(polyline[-1], curve.evaluate(curve.domain[1]), atol=1e-15)
    assert polyline.shape[1] == curve.dimension


def test_flatten_adapts_to_curvature():
    ellipse = ParametricCurve.preset("ellipse", a=4, b=0.5)
    polyline = ellipse.flatten(1e-3)
    near_tips = np.sum(np.abs(polyline[:, 0]) > 3.5)  # high curvature at x = +-4
    near_middle = np.sum(np.abs(polyline[:, 0]) < 0.5)
    assert near_tips > near_middle


def test_flatten_terminates_with_unbounded_second_derivative():
    curve = ParametricCurve("t", "sqrt(t)", domain=(0, 1))  # C'' -> infinity at t = 0
    polyline = curve.flatten(1e-3)
    assert polyline_deviation(curve, polyline, samples=8001) <= 1e-3
    assert polyline.shape[0] < 2000


def test_flatten_bad_tolerances(monkeypatch):
    circle = ParametricCurve.preset("circle")
    with pytest.raises(GeometryError, match="tolerance: must be > 0"):
        circle.flatten(0.0)
    monkeypatch.setattr(parametric, "FLATTEN_MAX_VERTICES", 4096)  # keeps the test fast; the cap is 2^20
    with pytest.raises(GeometryError, match="tolerance: 1e-09 would need more than 4096"):
        circle.flatten(1e-9)


def test_runaway_derivative_growth_is_refused_not_hung():
    # 60 nested sines: the first derivative is fine, the second has ~80k nodes.
    curve = ParametricCurve("sin(" * 60 + "t" + ")" * 60, "t", domain=(0, 1))
    assert np.isfinite(curve.derivative(0.3, 1)).all()
    with pytest.raises(GeometryError, match="order: derivative 2 of this curve is too large an expression"):
        curve.derivative(0.3, 2)
