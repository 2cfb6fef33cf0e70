"""Input validation shared by every geometry model (and by the renderer's own arguments).

Every public constructor and evaluator funnels its arguments through these
helpers, so that bad input fails early with a :class:`GeometryError` that
names the argument and says how to fix it, instead of a traceback from deep
inside numpy. The renderer validates its numeric arguments with the same
helpers; :func:`as_int` also serves readers with their own error type (the
scene reader's ``SceneError`` naming a JSON path).

Parameter-domain policy (one rule for every model): a parameter outside the
model's domain ``[lo, hi]`` is an error, except for round-off: values within
``1e-12 * max(1, hi - lo)`` of an end are clamped onto it. No model
extrapolates silently.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

#: Relative slack allowed outside a parameter domain before it is an error.
DOMAIN_SLACK = 1e-12
#: Most points one call may build (curve samples, mesh vertices): 10^7 3D points are 240 MB of float64;
#: a larger request is a GeometryError before anything is allocated.
MAX_POINTS = 10_000_000


class GeometryError(ValueError):
    """Invalid input to a geometry model; the message names the argument."""


class DomainError(GeometryError):
    """A parameter lies outside the model's domain."""


def describe(value: Any) -> str:
    """``repr(value)``, cut to 60 characters: how an error message shows the value it refuses."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def as_float_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float64 array (no copy if it is one); ragged, text or complex input is a GeometryError."""
    try:
        raw = np.asarray(value)
        if raw.dtype.kind in "USc":  # numpy would parse "1.5" and silently drop imaginary parts
            kind = "complex numbers" if raw.dtype.kind == "c" else "text"
            raise TypeError(f"{kind} are not coordinates")
        array = np.asarray(raw, dtype=np.float64)
    except (ValueError, TypeError) as exc:
        raise GeometryError(
            f"{name}: expected a rectangular array of real numbers, got {describe(value)} ({exc})"
        ) from None
    return array


def require_finite(array: np.ndarray, name: str) -> np.ndarray:
    """Raise if ``array`` holds NaN or inf, naming the first bad index."""
    if not np.all(np.isfinite(array)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise GeometryError(
            f"{name}: non-finite value {float(array[bad])!r} at index {bad}; all coordinates must be finite"
        )
    return array


def as_points(value: Any, name: str, min_count: int = 1, dimension: int | None = None) -> np.ndarray:
    """Validate a point list of shape ``(n, d)`` with ``n >= min_count``; returns float64."""
    array = as_float_array(value, name)
    if array.ndim != 2:
        raise GeometryError(
            f"{name}: expected shape (n, d) (a list of points), got an array of shape {array.shape}"
        )
    if array.shape[0] < min_count:
        raise GeometryError(f"{name}: need at least {min_count} point(s), got {array.shape[0]}")
    if array.shape[1] < 1:
        raise GeometryError(f"{name}: points must have at least one coordinate, got shape {array.shape}")
    if dimension is not None and array.shape[1] != dimension:
        raise GeometryError(f"{name}: expected {dimension}D points, got {array.shape[1]}D")
    return require_finite(array, name)


def as_point(value: Any, name: str, dimension: int | None = None) -> np.ndarray:
    """Validate a single point of shape ``(d,)``."""
    array = as_float_array(value, name)
    if array.ndim != 1 or array.shape[0] < 1:
        raise GeometryError(f"{name}: expected one point (a list of coordinates), got shape {array.shape}")
    if dimension is not None and array.shape[0] != dimension:
        raise GeometryError(f"{name}: expected {dimension} coordinates, got {array.shape[0]}")
    return require_finite(array, name)


def as_weights(value: Any, name: str, shape: tuple[int, ...], positive: bool = False) -> np.ndarray:
    """Validate a weight array of exactly ``shape``; ``positive`` demands w > 0."""
    array = as_float_array(value, name)
    if array.shape != tuple(shape):
        raise GeometryError(
            f"{name}: expected {shape} weights (one per control point), got shape {array.shape}"
        )
    require_finite(array, name)
    if positive and np.any(array <= 0):
        bad = tuple(int(i) for i in np.argwhere(array <= 0)[0])
        raise GeometryError(f"{name}: weights must be > 0, got {float(array[bad])!r} at index {bad}")
    return array


def as_scalar(value: Any, name: str) -> float:
    """A finite real scalar."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise GeometryError(f"{name}: expected a real number, got {describe(value)}")
    result = float(value)
    if not math.isfinite(result):
        raise GeometryError(f"{name}: expected a finite number, got {result!r}")
    return result


def positive_scalar(value: Any, name: str) -> float:
    """A finite scalar > 0 (tolerances, radii, lengths)."""
    result = as_scalar(value, name)
    if result <= 0:
        raise GeometryError(f"{name}: must be > 0, got {result!r}")
    return result


def as_int(value: Any, name: str, minimum: int | None = None, maximum: int | None = None, *,
           integral_floats: bool = False, error: type[ValueError] = GeometryError,
           describe_value=describe) -> int:
    """An integer within ``[minimum, maximum]``; booleans are refused.

    ``integral_floats``: also accept a real number with an integral value
    (``3.0``; JSON readers need it), refusing ``1.5``, NaN and infinities.
    ``error``: the exception type raised (a ``ValueError`` subclass) and
    ``describe_value`` how the message shows a value that is no number at
    all; a message starts with ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.integer)):
        raise error(f"{name}: expected an integer, got {describe_value(value)}")
    if not isinstance(value, (numbers.Integral, np.integer)):
        if not integral_floats:
            raise error(f"{name}: expected an integer, got {describe_value(value)}")
        if not (math.isfinite(value) and float(value).is_integer()):
            raise error(f"{name}: expected an integer, got {value!r}")
    result = int(value)
    if minimum is not None and result < minimum:
        raise error(f"{name}: must be >= {minimum}, got {result}")
    if maximum is not None and result > maximum:
        raise error(f"{name}: must be <= {maximum}, got {result}")
    return result


def as_parameter(t: Any, domain: tuple[float, float], name: str = "t") -> np.ndarray:
    """Validate curve/surface parameters against ``domain`` (see module policy).

    Returns a float64 array of the input's shape (0-d for a scalar) with
    round-off excursions clamped onto the domain.
    """
    array = as_float_array(t, name)
    require_finite(array, name)
    lo, hi = domain
    slack = DOMAIN_SLACK * max(1.0, hi - lo)
    if array.size and (array.min() < lo - slack or array.max() > hi + slack):
        bad = array[(array < lo - slack) | (array > hi + slack)].flat[0]
        raise DomainError(
            f"{name}: {float(bad)!r} is outside the domain [{lo!r}, {hi!r}]; "
            "parameters must lie in the domain (no extrapolation)"
        )
    return np.clip(array, lo, hi)


def as_direction(value: Any, name: str) -> np.ndarray:
    """A non-zero finite 3D vector (an axis, a plane normal), normalized to length 1."""
    vector = as_point(value, name, dimension=3)
    length = math.hypot(*vector)  # overflow-safe
    if not length > 0.0:
        raise GeometryError(f"{name}: has zero length; give a non-zero 3D direction, e.g. (0, 0, 1)")
    return vector / length


def as_instances(value: Any, name: str, kind: type) -> list:
    """A non-empty list of ``kind`` instances from any iterable (a string is not one)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise GeometryError(f"{name}: expected a sequence of {kind.__name__}, got {describe(value)}")
    items = list(value)
    for k, item in enumerate(items):
        if not isinstance(item, kind):
            raise GeometryError(f"{name}[{k}]: expected a {kind.__name__}, got {type(item).__name__}")
    if not items:
        raise GeometryError(f"{name}: need at least one {kind.__name__}, got an empty sequence")
    return items


def as_int_array(value: Any, name: str) -> np.ndarray:
    """An int64 array (indices, counts) from integers or integral floats; ragged, text, NaN or 1.5 is an error."""
    try:
        array = np.asarray(value)
    except ValueError:
        array = as_float_array(value, name)  # ragged: raises, naming the argument
    if array.dtype.kind not in "iu":
        floats = require_finite(as_float_array(value, name), name)
        if np.any(floats != np.round(floats)):
            bad = tuple(int(i) for i in np.argwhere(floats != np.round(floats))[0])
            raise GeometryError(f"{name}: expected integers, got {float(floats[bad])!r} at index {bad}")
        array = floats
    return array.astype(np.int64)
