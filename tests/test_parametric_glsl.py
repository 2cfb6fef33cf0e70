"""The GLSL that ParametricCurve.glsl() emits compiles and matches the numpy reference.

A tiny compute shader, with the curve's GLSL as the shader loader's prelude
(the one way generated GLSL enters a shader), evaluates ``<name>_position``,
``_derivative`` and ``_second_derivative`` at float32 parameters on the
session's EGL context; numpy evaluates the same float32-rounded parameters in
float64. Bound: ``max |gpu - cpu| <= 1e-5 * max(1, max |cpu|)`` per
function, i.e. 1e-5 relative to the curve's size (the errors measured by
benchmarks/parametric_quaternion.py are in docs/parametric-and-quaternions.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from curvepatch.geometry import GeometryError, ParametricCurve, parametric_presets
from curvepatch.shaders import preprocess

RELATIVE_BOUND = 1e-5
SAMPLES = 1024

_MAIN = """#version 430
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Parameters { float parameters[]; };
layout(std430, binding = 1) writeonly buffer Results { vec4 results[]; };
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(parameters.length())) return;
    float t = parameters[i];
    results[3u * i] = vec4(probe_position(t), 0.0);
    results[3u * i + 1u] = vec4(probe_derivative(t), 0.0);
    results[3u * i + 2u] = vec4(probe_second_derivative(t), 0.0);
}
"""


def _gpu_values(ctx, curve: ParametricCurve, t32: np.ndarray) -> np.ndarray:
    """``(n, 3, 3)``: position, derivative, second derivative per parameter, from the GPU."""
    shader = ctx.compute_shader(preprocess(_MAIN, name="<probe kernel>", prelude=curve.glsl("probe")))
    parameters = ctx.buffer(t32.astype(np.float32).tobytes())
    results = ctx.buffer(reserve=t32.size * 3 * 16)
    parameters.bind_to_storage_buffer(0)
    results.bind_to_storage_buffer(1)
    shader.run((t32.size + 63) // 64)
    ctx.memory_barrier()
    values = np.frombuffer(results.read(), dtype=np.float32).reshape(t32.size, 3, 4)[..., :3].astype(np.float64)
    for resource in (shader, parameters, results):
        resource.release()
    return values


def _check(ctx, curve: ParametricCurve) -> None:
    lo, hi = curve.domain
    t32 = np.linspace(lo, hi, SAMPLES).astype(np.float32)
    t = np.clip(t32.astype(np.float64), lo, hi)  # the GPU's own parameters, in float64
    gpu = _gpu_values(ctx, curve, t32)
    for order in range(3):
        reference = curve.derivative(t, order)
        if curve.dimension == 2:  # 2D curves return z = 0
            assert np.all(gpu[:, order, 2] == 0.0)
        error = np.abs(gpu[:, order, : curve.dimension] - reference).max()
        assert error <= RELATIVE_BOUND * max(1.0, np.abs(reference).max()), (curve, order, error)


@pytest.mark.parametrize("name", ["cycloid", "circle", "ellipse", "lissajous", "helix", "epicycloid"])
def test_presets_on_the_gpu(gl_context, name):
    _check(gl_context, parametric_presets()[name])


@pytest.mark.parametrize(
    "x, y, domain",
    [
        # odd and negative integer powers of negative bases (GLSL pow is undefined there)
        ("(t - 3)^3 + (t - 3)^-1", "(2 - t)**5 - pow(t - 3, 2)", (0.0, 2.5)),
        # every function and both constants; a general power with a positive base
        ("tan(t/4) + exp(-t)*log(1 + t) + abs(t - 2)", "sqrt(t) + pow(t + 1, 1.5) + e^t/pi + sign(t - 3)", (0.5, 6.0)),
        # exponent-form literals ("2.5e-05", "1e+20" in GLSL) and a general power
        ("(1.5 + cos(t))^sin(t) + 2.5e-5*t", "2^t - 1e-3*t^2 + 1e20/1e20", (0.0, 4.0)),
    ],
)
def test_all_operations_on_the_gpu(gl_context, x, y, domain):
    _check(gl_context, ParametricCurve(x, y, domain=domain))


def test_integer_powers_avoid_glsl_pow_and_constants_keep_their_digits():
    curve = ParametricCurve("(t - 3)^3", "pi*t + e", domain=(0, 1))
    source = curve.glsl("c")
    assert "c_powi((t - 3.0), 3)" in source and "pow(" not in source
    assert "3.141592653589793" in source and "2.718281828459045" in source
    assert "const vec2 c_domain = vec2(0.0, 1.0);" in source
    assert curve.glsl_expressions(1, "c") == ("(3.0 * c_powi((t - 3.0), 2))", "3.141592653589793")


@pytest.mark.parametrize("name", ["gl_curve", "1curve", "a__b", "x-y", "", None])
def test_bad_glsl_names(name):
    with pytest.raises(GeometryError, match="name: .* is not a usable GLSL identifier"):
        ParametricCurve.preset("circle").glsl(name)
