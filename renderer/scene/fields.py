"""Reading validated values out of parsed scene JSON, with errors that name the JSON path.

Every reader takes the raw value and its path (``objects[3].control_points``)
and either returns a clean Python/numpy value or raises :class:`SceneError`
whose message starts with that path and says what was expected, e.g.
``objects[3].control_points[2]: expected 3 numbers, got 2``. Keys a mapping
does not know are errors with a did-you-mean suggestion (difflib), never
silently ignored. NaN and infinities are refused wherever a number is read.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from curvepatch.geometry.validation import as_int, describe


#: The largest magnitude a float64 holds; a JSON number beyond it is refused.
MAX_NUMBER = float(np.finfo(np.float64).max)


class SceneError(ValueError):
    """Invalid scene input; the message starts with the JSON path (or file) at fault."""


#: Deepest nesting of JSON lists and objects a scene may have (a scene needs 7: objects, an object, a
#: control net, its rows, a point); deeper input is refused before it is read, as it would exhaust the stack.
MAX_NESTING_DEPTH = 64
#: Most items one JSON list of a scene may hold (points, numbers, objects): reading is per item in Python.
MAX_LIST_LENGTH = 100_000
#: Largest magnitude of a world coordinate (an object's points after its transform, a camera's eye, target
#: and position): the GPU works in float32, whose squares and dot products of larger coordinates overflow.
MAX_COORDINATE = 1e18


def check_nesting(value: Any, path: str = "scene") -> None:
    """Raise :class:`SceneError` when lists/objects in ``value`` nest deeper than :data:`MAX_NESTING_DEPTH`
    (iterative, so a deep value cannot exhaust the stack while it is checked)."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, Mapping) else item if isinstance(item, (list, tuple)) else ()
        for child in children:
            if isinstance(child, (Mapping, list, tuple)):
                if depth + 1 > MAX_NESTING_DEPTH:
                    raise SceneError(f"{path}: lists and objects nest deeper than {MAX_NESTING_DEPTH} levels "
                                     "(the limit of the scene format)")
                stack.append((child, depth + 1))


def check_length(value: Any, path: str, what: str = "items") -> None:
    """Raise :class:`SceneError` when the list ``value`` holds more than :data:`MAX_LIST_LENGTH` items."""
    if len(value) > MAX_LIST_LENGTH:
        raise SceneError(f"{path}: {len(value)} {what} exceed the limit of {MAX_LIST_LENGTH} per list")


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, numbers.Real):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)}"
    return type(value).__name__


def plural(count: int, noun: str, plural_form: str | None = None) -> str:
    """``"1 patch"``, ``"3 patches"``: ``count`` and the noun, ``plural_form`` (default ``noun + "s"``)
    unless the count is 1. For the messages that describe scenes and frames."""
    return f"{count} {noun if count == 1 else plural_form or noun + 's'}"


def join(path: str, key: str | int) -> str:
    """``join("objects", 3) == "objects[3]"``, ``join("objects[3]", "style") == "objects[3].style"``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def mapping(value: Any, path: str, allowed: Iterable[str], required: Iterable[str] = ()) -> Mapping:
    """``value`` as a JSON object whose keys all lie in ``allowed`` and include ``required``."""
    if not isinstance(value, Mapping):
        raise SceneError(f"{path or 'scene'}: expected an object {{...}}, got {_kind(value)}")
    allowed = list(allowed)
    for key in value:
        if not isinstance(key, str) or key not in allowed:
            close = _close_match(str(key), allowed, 0.6)
            hint = f" (did you mean {close!r}?)" if close else f"; known keys: {', '.join(sorted(allowed))}"
            shown = str(key) if len(str(key)) <= 60 else str(key)[:57] + "..."
            raise SceneError(f"{join(path, shown)}: unknown key {describe(key)}{hint}")
    for key in required:
        if key not in value:
            raise SceneError(f"{path or 'scene'}: missing required key {key!r}")
    return value


#: Longest text a did-you-mean compares (difflib's time grows with the product of the lengths).
_MAX_MATCHED_LENGTH = 64


def _close_match(text: str, choices: list[str], cutoff: float) -> str | None:
    """The choice closest to ``text`` (difflib), or None; long texts are not compared."""
    if len(text) > _MAX_MATCHED_LENGTH:
        return None
    close = difflib.get_close_matches(text, choices, n=1, cutoff=cutoff)
    return close[0] if close else None


def number(value: Any, path: str, minimum: float | None = None, maximum: float | None = None,
           positive: bool = False) -> float:
    """A finite real number (booleans refused), optionally bounded; ``positive`` demands > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SceneError(f"{path}: expected a number, got {_kind(value)}")
    try:
        result = float(value)
    except OverflowError:  # a JSON integer of hundreds of digits
        digits = int(int(value).bit_length() * math.log10(2)) + 1
        raise SceneError(f"{path}: expected a finite number, got an integer of about {digits} digits "
                         f"(larger than {MAX_NUMBER:.3g})") from None
    if not math.isfinite(result):
        raise SceneError(f"{path}: expected a finite number, got {result!r} (NaN and infinities are refused)")
    if positive and result <= 0:
        raise SceneError(f"{path}: must be > 0, got {result!r}")
    if minimum is not None and result < minimum:
        raise SceneError(f"{path}: must be >= {minimum!r}, got {result!r}")
    if maximum is not None and result > maximum:
        raise SceneError(f"{path}: must be <= {maximum!r}, got {result!r}")
    return result


def integer(value: Any, path: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (a float with an integral value is accepted) within bounds
    (:func:`geometry.validation.as_int`, raising :class:`SceneError`)."""
    return as_int(value, path, minimum, maximum, integral_floats=True, error=SceneError, describe_value=_kind)


def boolean(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise SceneError(f"{path}: expected true or false, got {_kind(value)}")
    return value


def string(value: Any, path: str, choices: Iterable[str] | None = None) -> str:
    """A string, optionally one of ``choices`` (with a did-you-mean)."""
    if not isinstance(value, str):
        raise SceneError(f"{path}: expected a string, got {_kind(value)}")
    if choices is not None:
        choices = list(choices)
        if value not in choices:
            close = _close_match(value, choices, 0.5)
            hint = f" (did you mean {close!r}?)" if close else ""
            raise SceneError(f"{path}: expected one of {', '.join(map(repr, choices))}, got {describe(value)}{hint}")
    return value


def numbers_list(value: Any, path: str, length: int | None = None, min_length: int = 0,
                 what: str = "numbers") -> np.ndarray:
    """A flat list of finite numbers as float64 ``(n,)``."""
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{path}: expected a list of {what}, got {_kind(value)}")
    if length is not None and len(value) != length:
        raise SceneError(f"{path}: expected {length} {what}, got {len(value)}")
    check_length(value, path, what)
    if len(value) < min_length:
        raise SceneError(f"{path}: expected at least {min_length} {what}, got {len(value)}")
    return np.array([number(item, join(path, i)) for i, item in enumerate(value)], dtype=np.float64)


def point(value: Any, path: str, dimensions: Iterable[int] = (2, 3)) -> np.ndarray:
    """One point ``[x, y]`` or ``[x, y, z]`` (``dimensions`` lists the accepted lengths)."""
    dimensions = tuple(dimensions)
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{path}: expected a point (a list of {_or(dimensions)} numbers), got {_kind(value)}")
    if len(value) not in dimensions:
        raise SceneError(f"{path}: expected {_or(dimensions)} numbers, got {len(value)}")
    return numbers_list(value, path)


def _or(options: tuple[int, ...]) -> str:
    return " or ".join(str(o) for o in options)


def points(value: Any, path: str, min_count: int = 1, dimensions: Iterable[int] = (2, 3)) -> np.ndarray:
    """A list of points of one dimension: float64 ``(n, d)``.

    The first point fixes ``d``; a later point of another length is
    ``path[i]: expected d numbers, got k``.
    """
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{path}: expected a list of points, got {_kind(value)}")
    if len(value) < min_count:
        raise SceneError(f"{path}: expected at least {min_count} point(s), got {len(value)}")
    check_length(value, path, "points")
    dimensions = tuple(dimensions)
    rows = []
    for i, item in enumerate(value):
        allowed = dimensions if i == 0 else (rows[0].size,)
        rows.append(point(item, join(path, i), allowed))
    if not rows:
        return np.zeros((0, dimensions[0]))
    return np.stack(rows)


def point_grid(value: Any, path: str, min_rows: int = 1, min_columns: int = 1,
               dimensions: Iterable[int] = (3,)) -> np.ndarray:
    """A rectangular grid of points (a control net): float64 ``(m, n, d)``."""
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{path}: expected a grid (a list of rows of points), got {_kind(value)}")
    if len(value) < min_rows:
        raise SceneError(f"{path}: expected at least {min_rows} rows, got {len(value)}")
    check_length(value, path, "rows")
    rows = []
    dimensions = tuple(dimensions)
    for i, row in enumerate(value):
        row_path = join(path, i)
        parsed = points(row, row_path, min_columns, dimensions if not rows else (rows[0].shape[1],))
        if rows and parsed.shape[0] != rows[0].shape[0]:
            raise SceneError(f"{row_path}: expected {rows[0].shape[0]} points (like row 0), got {parsed.shape[0]}")
        rows.append(parsed)
    return np.stack(rows)


def number_rows(value: Any, path: str) -> np.ndarray:
    """A rectangular grid of numbers ``(m, n)`` (e.g. the weights of a control net)."""
    if not isinstance(value, (list, tuple)) or not value:
        raise SceneError(f"{path}: expected a grid (a list of rows of numbers), got {_kind(value)}")
    rows = [numbers_list(row, join(path, i), min_length=1) for i, row in enumerate(value)]
    for i, row in enumerate(rows[1:], start=1):
        if row.size != rows[0].size:
            raise SceneError(f"{join(path, i)}: expected {rows[0].size} numbers (like row 0), got {row.size}")
    return np.stack(rows)


def to_json(value: Any) -> Any:
    """numpy arrays and scalars -> plain JSON lists and numbers (for saving)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Mapping):
        return {k: to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    return value
