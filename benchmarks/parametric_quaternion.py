"""Measurements behind docs/parametric-and-quaternions.md.

Run: ``.venv/bin/python -m curvepatch.benchmarks.parametric_quaternion``. Prints three
markdown tables:

1. float32 GLSL vs float64 numpy for every ParametricCurve preset: the
   emitted ``<name>_position/_derivative/_second_derivative`` run in a compute
   shader (EGL, Mesa llvmpipe here) at 4096 float32 parameters, compared with
   numpy at the same (float32-rounded) parameters; error relative to
   ``max(1, max |reference|)``.
2. ParametricCurve.flatten vertex counts (presets and a log spiral) against
   the fewest uniform-in-t vertices reaching the same measured error (``polyline_deviation`` with the
   vertices' parameters for uniform, whole-polyline distance for adaptive,
   8001 samples).
3. ``Quaternion.rotate`` (the explicit axis-angle formula) against
   ``rotate_sandwich`` (two quaternion products) and scipy's
   ``Rotation.apply``, median of 15 runs on 100,000 points.
"""

from __future__ import annotations

import time

import numpy as np

from curvepatch.geometry import ParametricCurve, Quaternion, parametric_presets, polyline_deviation

def glsl_errors(gpu, curve: ParametricCurve, samples: int = 4096) -> list[float]:
    """Relative max error of the GPU's position, derivative and second derivative (``renderer.GpuEvaluator``)."""
    lo, hi = curve.domain
    t32 = np.linspace(lo, hi, samples).astype(np.float32)
    t = np.clip(t32.astype(np.float64), lo, hi)
    errors = []
    for order in range(3):
        if order == 0:
            values = gpu.evaluate_curves([curve], t)[0]
        else:
            values = gpu.curve_derivatives([curve], t, order=order)[0]
        reference = curve.derivative(t, order)
        errors.append(float(np.abs(values - reference).max() / max(1.0, np.abs(reference).max())))
    return errors


def uniform_count_for(curve: ParametricCurve, error: float) -> int:
    lo, hi = curve.domain
    count = 2
    while True:
        t = np.linspace(lo, hi, count)
        if polyline_deviation(curve, curve.evaluate(t), parameters=t, samples=8001) <= error:
            return count
        count += 1


def median_seconds(function, repeats: int = 15) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    from curvepatch.renderer import GpuEvaluator, create_context

    ctx = create_context("egl")
    gpu = GpuEvaluator(ctx)
    print(f"GL renderer: {ctx.info['GL_RENDERER']}\n")
    print("| preset | position | derivative | second derivative |")
    print("|---|---|---|---|")
    for name, curve in parametric_presets().items():
        errors = glsl_errors(gpu, curve)
        print(f"| {name} | " + " | ".join(f"{e:.1e}" for e in errors) + " |")

    print("\n| preset | tolerance | adaptive vertices | measured error | uniform vertices for that error |")
    print("|---|---|---|---|---|")
    flatten_cases = dict(parametric_presets())
    # speed varies along a log spiral (|C'| ~ e^(t/4)), unlike the constant-speed presets
    flatten_cases["log spiral"] = ParametricCurve(
        "0.2*exp(0.25*t)*cos(t)", "0.2*exp(0.25*t)*sin(t)", domain=(0, "4*pi")
    )
    for name, curve in flatten_cases.items():
        for tolerance in (1e-2, 1e-3):
            polyline = curve.flatten(tolerance)
            error = polyline_deviation(curve, polyline, samples=8001)
            print(f"| {name} | {tolerance:g} | {polyline.shape[0]} | {error:.2e} | {uniform_count_for(curve, error)} |")

    from scipy.spatial.transform import Rotation

    points = np.random.default_rng(0).normal(size=(100_000, 3))
    q = Quaternion.from_axis_angle([1.0, 2.0, 3.0], 0.8)
    oracle = Rotation.from_quat([q.x, q.y, q.z, q.w])
    rows = [
        ("rotate (axis-angle formula)", lambda: q.rotate(points)),
        ("rotate_sandwich (q x q^-1)", lambda: q.rotate_sandwich(points)),
        ("scipy Rotation.apply", lambda: oracle.apply(points)),
    ]
    print("\n| 100,000 points | median time |")
    print("|---|---|")
    for label, function in rows:
        print(f"| {label} | {median_seconds(function) * 1e3:.2f} ms |")


if __name__ == "__main__":
    main()
