"""One integer check for geometry arguments and scene JSON (:func:`geometry.validation.as_int`).

Geometry arguments take integers only and fail with :class:`GeometryError`;
the scene reader (:func:`renderer.scene.fields.integer`) also takes JSON
floats with an integral value and fails with :class:`SceneError` naming the
JSON path. Both messages start with the name and say what was expected.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from curvepatch.geometry import GeometryError
from curvepatch.geometry.validation import as_int
from curvepatch.renderer.scene.fields import SceneError, integer


def test_geometry_integers_are_integers_only():
    assert as_int(np.int64(7), "n", minimum=1) == 7 and type(as_int(np.int64(7), "n")) is int
    for value, shown in ((3.0, "3.0"), (True, "True"), ("3", "'3'"), (None, "None")):
        with pytest.raises(GeometryError, match=f"^n: expected an integer, got {shown}$"):
            as_int(value, "n")
    with pytest.raises(GeometryError, match="^n: must be >= 1, got 0$"):
        as_int(0, "n", minimum=1)
    with pytest.raises(GeometryError, match="^n: must be <= 4, got 5$"):
        as_int(5, "n", maximum=4)


def test_scene_integers_accept_integral_floats_and_name_the_path():
    assert integer(3.0, "settings.level") == 3 and type(integer(3.0, "settings.level")) is int
    assert integer(-2, "a[1]", minimum=-2) == -2
    for value, shown in ((2.5, "2.5"), (math.nan, "nan"), (math.inf, "inf"), (True, "a boolean"),
                         ("3", "a string"), (None, "null"), ([3], "a list of 1")):
        with pytest.raises(SceneError, match=rf"^objects\[0\]\.level: expected an integer, got {shown}$"):
            integer(value, "objects[0].level")
    with pytest.raises(SceneError, match="^settings.level: must be >= 1, got 0$"):
        integer(0.0, "settings.level", minimum=1)
    with pytest.raises(SceneError, match="^settings.level: must be <= 64, got 65$"):
        integer(65, "settings.level", maximum=64)


def test_the_scene_reader_raises_its_own_error_type_only():
    """SceneError and GeometryError are both ValueErrors, but neither is the other."""
    with pytest.raises(SceneError) as caught:
        integer(1.5, "x")
    assert not isinstance(caught.value, GeometryError)
    with pytest.raises(GeometryError) as caught:
        as_int(1.5, "x")
    assert not isinstance(caught.value, SceneError)
