"""Quaternions for 3D rotation, in the "scalar + vector" view.

A quaternion is ``q = a + v`` with scalar ``a = w`` and vector
``v = (x, y, z)``. The product is defined as

    (a1 + v1)(a2 + v2) = a1 a2 - v1 . v2  +  a1 v2 + a2 v1 + v1 x v2

(scalar part first, vector part after). A pure vector ``x`` is the quaternion
``0 + x``; the reflection of ``x`` across the plane orthogonal to ``f`` is
``R_f(x) = -f x f^-1``, and two reflections compose into the rotation

    R_{w, theta}(x) = q x q^-1,   q = cos(theta/2) + w sin(theta/2)

for a unit axis ``w``. Any non-zero multiple ``r q`` rotates the same way
(the ``r`` and ``r^-1`` cancel), and ``q`` and ``-q`` are the same rotation
(double cover). Interpolation, by contrast, needs unit quaternions:
:func:`slerp` normalizes its inputs.

Conventions: components are ordered ``(w, x, y, z)`` (scalar first; scipy's
``Rotation.as_quat()`` is scalar last). Angles are in radians. Rotations act
on column vectors: ``q.rotate(p) == q.to_matrix() @ p``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .validation import GeometryError, as_direction, as_float_array, as_parameter, as_scalar, describe, require_finite

#: ``from_matrix`` accepts matrices with ``|M^T M - I|`` and ``|det M - 1|`` below this.
ORTHONORMAL_TOLERANCE = 1e-6


def hamilton_product(p, q) -> np.ndarray:
    """Quaternion product of arrays ``(..., 4)`` in ``(w, x, y, z)`` order (broadcasting).

    The scalar + vector formula: scalar ``a1 a2 - v1 . v2``, vector ``a1 v2 + a2 v1 + v1 x v2``.
    Inputs must be finite; a product that overflows float64 is a GeometryError.
    """
    p = _as_quaternions(p, "p")
    q = _as_quaternions(q, "q")
    try:
        np.broadcast_shapes(p.shape, q.shape)
    except ValueError:
        raise GeometryError(f"p, q: shapes {p.shape} and {q.shape} do not broadcast") from None
    a1, v1 = p[..., :1], p[..., 1:]
    a2, v2 = q[..., :1], q[..., 1:]
    with np.errstate(over="ignore", invalid="ignore"):
        scalar = a1 * a2 - np.sum(v1 * v2, axis=-1, keepdims=True)
        vector = a1 * v2 + a2 * v1 + np.cross(v1, v2)
    return _finite(np.concatenate([scalar, vector], axis=-1), "p * q")


def _as_quaternions(value: Any, name: str) -> np.ndarray:
    """Quaternion components ``(..., 4)`` in ``(w, x, y, z)`` order, finite float64."""
    array = as_float_array(value, name)
    if array.ndim == 0 or array.shape[-1] != 4:
        raise GeometryError(f"{name}: expected quaternion(s) (w, x, y, z) of shape (4,) or (N, 4), got shape {array.shape}")
    return require_finite(array, name)


def _finite(array: np.ndarray, operation: str) -> np.ndarray:
    """``array`` if finite; an operation on finite quaternions that overflowed float64 is a GeometryError."""
    if not np.all(np.isfinite(array)):
        raise GeometryError(f"{operation}: the result overflows float64; scale the quaternions down")
    return array


def _as_vectors(value: Any, name: str) -> np.ndarray:
    """3D vectors of shape ``(..., 3)`` (a single ``(3,)`` or a list ``(N, 3)``), finite float64."""
    array = as_float_array(value, name)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise GeometryError(f"{name}: expected 3D vector(s) of shape (3,) or (N, 3), got shape {array.shape}")
    return require_finite(array, name)


def _perpendicular(unit: np.ndarray) -> np.ndarray:
    """A unit vector orthogonal to ``unit`` (crossed with the least aligned basis axis)."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(unit)))] = 1.0
    other = np.cross(unit, axis)
    return other / np.linalg.norm(other)


class Quaternion:
    """Immutable quaternion ``w + x i + y j + z k`` (float64 components).

    Operators: ``q * r`` (:func:`hamilton_product`), ``q * s`` / ``s * q`` for a real
    scalar ``s``, ``q + r``, ``q - r``, ``-q``; ``==`` compares components
    exactly. A quaternion used as a rotation need not be unit length; methods
    that need the unit quaternion (``rotate``, ``to_matrix``,
    ``to_axis_angle``) normalize internally and reject the zero quaternion.
    """

    __slots__ = ("_w", "_x", "_y", "_z")
    #: Make numpy scalars defer to our ``__rmul__`` instead of broadcasting.
    __array_ufunc__ = None

    def __init__(self, w: float, x: float = 0.0, y: float = 0.0, z: float = 0.0):
        self._w = as_scalar(w, "w")
        self._x = as_scalar(x, "x")
        self._y = as_scalar(y, "y")
        self._z = as_scalar(z, "z")

    # -- construction ----------------------------------------------------------------
    @classmethod
    def from_array(cls, components) -> "Quaternion":
        """From ``(w, x, y, z)``, an array-like of shape ``(4,)``."""
        array = require_finite(as_float_array(components, "components"), "components")
        if array.shape != (4,):
            raise GeometryError(f"components: expected shape (4,) as (w, x, y, z), got shape {array.shape}")
        return cls(*(float(c) for c in array))

    @classmethod
    def from_scalar_vector(cls, scalar: float, vector) -> "Quaternion":
        """``a + v`` from the scalar ``a`` and the 3D vector ``v``."""
        v = _as_vectors(vector, "vector")
        if v.shape != (3,):
            raise GeometryError(f"vector: expected shape (3,), got shape {v.shape}")
        return cls(scalar, *(float(c) for c in v))

    @classmethod
    def identity(cls) -> "Quaternion":
        """``1 + 0``: the rotation by angle 0."""
        return cls(1.0, 0.0, 0.0, 0.0)

    @classmethod
    def from_axis_angle(cls, axis, angle: float) -> "Quaternion":
        """Unit quaternion ``cos(angle/2) + w sin(angle/2)`` for ``w = axis / |axis|``.

        ``axis``: 3D vector, any non-zero length. ``angle``: radians, counter-
        clockwise looking down the axis (right-hand rule).
        """
        unit = as_direction(axis, "axis")
        half = 0.5 * as_scalar(angle, "angle")
        return cls.from_scalar_vector(math.cos(half), unit * math.sin(half))

    @classmethod
    def from_matrix(cls, m) -> "Quaternion":
        """Unit quaternion of the 3x3 rotation matrix ``m`` (the one with ``w >= 0``).

        Shepperd's method: of ``4w^2 = 1 + tr``, ``4x^2 = 1 + m00 - m11 - m22``,
        ``4y^2 = 1 - m00 + m11 - m22``, ``4z^2 = 1 - m00 - m11 + m22`` take the
        largest (so its square root is at least 1/2 and the divisions below are
        well conditioned) and get the other three from the off-diagonal sums
        and differences, e.g. ``4wx = m21 - m12``, ``4xy = m01 + m10``.
        ``m`` must be orthonormal with determinant +1 (within
        :data:`ORTHONORMAL_TOLERANCE`); a reflection (det -1) is rejected.
        """
        m = require_finite(as_float_array(m, "m"), "m")
        if m.shape != (3, 3):
            raise GeometryError(f"m: expected a 3x3 rotation matrix, got shape {m.shape}")
        deviation = float(np.abs(m.T @ m - np.eye(3)).max())
        determinant = float(np.linalg.det(m))
        if deviation > ORTHONORMAL_TOLERANCE or abs(determinant - 1.0) > ORTHONORMAL_TOLERANCE:
            raise GeometryError(
                f"m: not a rotation matrix (max |M^T M - I| = {deviation:.3g}, det = {determinant:.6g}); "
                "pass an orthonormal matrix with determinant +1"
            )
        trace = m[0, 0] + m[1, 1] + m[2, 2]
        candidates = (trace, m[0, 0], m[1, 1], m[2, 2])
        branch = int(np.argmax(candidates))
        if branch == 0:
            w = 0.5 * math.sqrt(max(1.0 + trace, 0.0))
            k = 0.25 / w
            q = (w, (m[2, 1] - m[1, 2]) * k, (m[0, 2] - m[2, 0]) * k, (m[1, 0] - m[0, 1]) * k)
        elif branch == 1:
            x = 0.5 * math.sqrt(max(1.0 + m[0, 0] - m[1, 1] - m[2, 2], 0.0))
            k = 0.25 / x
            q = ((m[2, 1] - m[1, 2]) * k, x, (m[0, 1] + m[1, 0]) * k, (m[0, 2] + m[2, 0]) * k)
        elif branch == 2:
            y = 0.5 * math.sqrt(max(1.0 - m[0, 0] + m[1, 1] - m[2, 2], 0.0))
            k = 0.25 / y
            q = ((m[0, 2] - m[2, 0]) * k, (m[0, 1] + m[1, 0]) * k, y, (m[1, 2] + m[2, 1]) * k)
        else:
            z = 0.5 * math.sqrt(max(1.0 - m[0, 0] - m[1, 1] + m[2, 2], 0.0))
            k = 0.25 / z
            q = ((m[1, 0] - m[0, 1]) * k, (m[0, 2] + m[2, 0]) * k, (m[1, 2] + m[2, 1]) * k, z)
        array = np.array(q, dtype=np.float64)
        array /= np.linalg.norm(array)
        if array[0] < 0:
            array = -array
        return cls.from_array(array)

    @classmethod
    def from_two_vectors(cls, a, b) -> "Quaternion":
        """The shortest rotation taking the direction of ``a`` to the direction of ``b``.

        For unit ``a``, ``b`` at angle ``theta``: ``(1 + a.b) + a x b`` equals
        ``2 cos(theta/2) (cos(theta/2) + n sin(theta/2))`` with ``n`` the unit
        normal of the pair, so normalizing it gives the rotation about ``n`` by
        ``theta`` without any trigonometry. When ``a`` and ``b`` are opposite
        (that quaternion is ~0) any axis orthogonal to ``a`` works; a fixed
        choice is made. An arcball maps two sphere points to a rotation this way.
        """
        ua = as_direction(a, "a")
        ub = as_direction(b, "b")
        raw = np.concatenate([[1.0 + float(ua @ ub)], np.cross(ua, ub)])
        size = float(np.linalg.norm(raw))
        if size < 1e-7:  # antiparallel to ~1e-7 rad: rotate by pi about a perpendicular axis
            return cls.from_scalar_vector(0.0, _perpendicular(ua))
        return cls.from_array(raw / size)

    @classmethod
    def look_at(cls, forward, up=(0.0, 1.0, 0.0)) -> "Quaternion":
        """Orientation of a camera looking along ``forward`` with ``up`` roughly up.

        OpenGL camera convention: the result rotates local ``-Z`` onto
        ``forward / |forward|`` and local ``+Y`` onto ``up`` made orthogonal
        to ``forward`` (Gram-Schmidt); local ``+X`` goes to ``forward x up``
        (the camera's right). ``up`` must not be parallel to ``forward``.
        """
        f = as_direction(forward, "forward")
        u = as_direction(up, "up")
        right = np.cross(f, u)
        size = float(np.linalg.norm(right))
        if size < 1e-9:
            raise GeometryError("up: is parallel to forward, so the camera roll is undefined; pass a different up")
        right /= size
        true_up = np.cross(right, f)
        return cls.from_matrix(np.column_stack([right, true_up, -f]))

    # -- components ----------------------------------------------------------------------
    @property
    def w(self) -> float:
        return self._w

    @property
    def x(self) -> float:
        return self._x

    @property
    def y(self) -> float:
        return self._y

    @property
    def z(self) -> float:
        return self._z

    @property
    def scalar(self) -> float:
        """The scalar part ``a = w``."""
        return self._w

    @property
    def vector(self) -> np.ndarray:
        """The vector part ``v = (x, y, z)``, shape ``(3,)``."""
        return np.array([self._x, self._y, self._z])

    def as_array(self) -> np.ndarray:
        """``(w, x, y, z)`` as a float64 array of shape ``(4,)``."""
        return np.array([self._w, self._x, self._y, self._z])

    def __iter__(self):
        return iter((self._w, self._x, self._y, self._z))

    def __repr__(self) -> str:
        return f"Quaternion({self._w!r}, {self._x!r}, {self._y!r}, {self._z!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Quaternion):
            return NotImplemented
        return tuple(self) == tuple(other)

    def __hash__(self) -> int:
        return hash(tuple(self))

    # -- algebra ------------------------------------------------------------------------
    def __mul__(self, other):
        if isinstance(other, Quaternion):
            return Quaternion.from_array(hamilton_product(self.as_array(), other.as_array()))
        if isinstance(other, (int, float, np.integer, np.floating)) and not isinstance(other, bool):
            s = as_scalar(other, "scalar")
            with np.errstate(over="ignore", invalid="ignore"):
                scaled = self.as_array() * s
            return Quaternion.from_array(_finite(scaled, "q * scalar"))
        return NotImplemented

    def __rmul__(self, other):
        # Only scalars reach here (Quaternion * Quaternion is handled by __mul__).
        return self.__mul__(other)

    def __add__(self, other):
        if not isinstance(other, Quaternion):
            return NotImplemented
        with np.errstate(over="ignore", invalid="ignore"):
            total = self.as_array() + other.as_array()
        return Quaternion.from_array(_finite(total, "q + r"))

    def __sub__(self, other):
        if not isinstance(other, Quaternion):
            return NotImplemented
        with np.errstate(over="ignore", invalid="ignore"):
            difference = self.as_array() - other.as_array()
        return Quaternion.from_array(_finite(difference, "q - r"))

    def __neg__(self) -> "Quaternion":
        return Quaternion(-self._w, -self._x, -self._y, -self._z)

    def conjugate(self) -> "Quaternion":
        """``a - v``."""
        return Quaternion(self._w, -self._x, -self._y, -self._z)

    def norm(self) -> float:
        """``|q| = sqrt(w^2 + x^2 + y^2 + z^2)`` (overflow-safe)."""
        return math.hypot(self._w, self._x, self._y, self._z)

    def dot(self, other: "Quaternion") -> float:
        """4D dot product ``w1 w2 + x1 x2 + y1 y2 + z1 z2`` (cosine of the 4D angle for unit inputs)."""
        if not isinstance(other, Quaternion):
            raise GeometryError(f"other: expected a Quaternion, got {describe(other)}")
        return float(self.as_array() @ other.as_array())

    def _require_nonzero(self, operation: str) -> float:
        size = self.norm()
        if size == 0.0:
            raise GeometryError(
                f"quaternion: is zero (0, 0, 0, 0); {operation} needs a non-zero quaternion"
            )
        return size

    def inverse(self) -> "Quaternion":
        """``q^-1 = conj(q) / |q|^2`` (so ``q q^-1 = 1``); the zero quaternion has none."""
        size = self._require_nonzero("inverse()")
        with np.errstate(over="ignore", invalid="ignore"):
            inverse = self.conjugate().as_array() / size / size
        return Quaternion.from_array(_finite(inverse, "inverse()"))

    def normalized(self) -> "Quaternion":
        """``q / |q|``; the zero quaternion cannot be normalized."""
        size = self._require_nonzero("normalized()")
        return Quaternion.from_array(self.as_array() / size)

    # -- rotation ---------------------------------------------------------------------------
    def to_axis_angle(self) -> tuple[np.ndarray, float]:
        """``(axis, angle)`` with a unit ``axis`` and ``angle = 2 atan2(|v|, w)`` in ``[0, 2 pi]``.

        Taken from the normalized quaternion. The identity has no axis; it
        returns ``((1, 0, 0), 0.0)``. ``-q`` gives ``(-axis, 2 pi - angle)``,
        the same rotation.
        """
        unit = self.normalized()
        vector = unit.vector
        length = float(np.linalg.norm(vector))
        angle = 2.0 * math.atan2(length, unit.w)
        if length == 0.0:
            return np.array([1.0, 0.0, 0.0]), 0.0
        return vector / length, angle

    def rotate(self, v):
        """Rotate points/vectors ``v`` of shape ``(3,)`` or ``(N, 3)`` (any ``(..., 3)``).

        The explicit axis-angle formula (cheaper than two quaternion
        products), with ``w`` the unit axis and ``theta`` the angle of
        :meth:`to_axis_angle`:

            R(x) = (x - (w.x) w) cos(theta) + (w x x) sin(theta) + (w.x) w

        It is linear in ``x``, so it is assembled once as the 3x3 matrix
        ``cos(theta) I + sin(theta) [w]_x + (1 - cos(theta)) w w^T``
        (``[w]_x x = w x x``) and applied to all points in one matrix
        product. :meth:`rotate_sandwich` is the reference ``q x q^-1`` it
        agrees with.
        """
        points = _as_vectors(v, "v")
        axis, angle = self.to_axis_angle()
        c, s = math.cos(angle), math.sin(angle)
        cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
        matrix = c * np.eye(3) + s * cross + (1.0 - c) * np.outer(axis, axis)
        return points @ matrix.T

    def rotate_sandwich(self, v):
        """Reference rotation ``q x q^-1`` by two quaternion products (shape as :meth:`rotate`).

        Works for any non-zero ``q``: the scale ``r`` of ``q = r u`` cancels
        against ``r^-1`` in ``q^-1``.
        """
        points = _as_vectors(v, "v")
        pure = np.concatenate([np.zeros(points.shape[:-1] + (1,)), points], axis=-1)
        rotated = hamilton_product(hamilton_product(self.as_array(), pure), self.inverse().as_array())
        return rotated[..., 1:]

    def to_matrix(self) -> np.ndarray:
        """3x3 rotation matrix of ``q / |q|``: ``q.rotate(p) == q.to_matrix() @ p``."""
        w, x, y, z = self.normalized()
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )


def _as_quaternion_array(value: Any, name: str) -> np.ndarray:
    """A Quaternion or ``(w, x, y, z)`` array-like -> unit float64 ``(4,)``."""
    array = value.as_array() if isinstance(value, Quaternion) else require_finite(as_float_array(value, name), name)
    if array.shape != (4,):
        raise GeometryError(f"{name}: expected a Quaternion or (w, x, y, z) of shape (4,), got shape {array.shape}")
    size = float(np.linalg.norm(array))
    if size == 0.0:
        raise GeometryError(f"{name}: is the zero quaternion, which is no rotation; pass a non-zero quaternion")
    return array / size


def slerp(q0, q1, t):
    """Spherical linear interpolation between the rotations ``q0`` and ``q1``.

    ``q0``, ``q1``: Quaternions or ``(w, x, y, z)`` array-likes, any non-zero
    length: **both are normalized first**, since an un-normalized pair
    interpolates along the wrong arc. Shortest arc: if the 4D dot product is
    negative, ``-q1`` (the same rotation) is used. ``t`` in [0, 1] (a
    DomainError outside), scalar or any shape ``S``.

    Returns a :class:`Quaternion` for a scalar ``t`` and a float64 array of
    shape ``S + (4,)`` (rows ``(w, x, y, z)``, unit length) for an array
    ``t`` (:meth:`Quaternion.from_array` turns a row back into a Quaternion).

    With ``Omega`` the 4D angle between the unit inputs, found as
    ``2 atan2(|q0 - q1|, |q0 + q1|)`` (accurate also for tiny angles),

        slerp = (sin((1-t) Omega) q0 + sin(t Omega) q1) / sin(Omega)
              = ((1-t) sinc((1-t) Omega) q0 + t sinc(t Omega) q1) / sinc(Omega)

    The second form has no 0/0 when ``q0 ~ q1``: as ``Omega -> 0`` it
    becomes the linear interpolation ``(1-t) q0 + t q1`` continuously (the
    lerp fallback without a threshold). The rotation angle advances at the
    constant rate ``2 Omega`` per unit ``t``.
    """
    a = _as_quaternion_array(q0, "q0")
    b = _as_quaternion_array(q1, "q1")
    if float(a @ b) < 0.0:
        b = -b
    t = as_parameter(t, (0.0, 1.0), "t")
    omega = 2.0 * math.atan2(float(np.linalg.norm(a - b)), float(np.linalg.norm(a + b)))
    scale = np.sinc(omega / math.pi)  # numpy's sinc(x) = sin(pi x) / (pi x)
    c0 = (1.0 - t) * np.sinc((1.0 - t) * omega / math.pi) / scale
    c1 = t * np.sinc(t * omega / math.pi) / scale
    result = c0[..., None] * a + c1[..., None] * b
    result /= np.linalg.norm(result, axis=-1, keepdims=True)
    if result.ndim == 1:
        return Quaternion.from_array(result)
    return result


def reflect(f, x):
    """Reflect points ``x`` ``(3,)`` or ``(N, 3)`` across the plane through 0 orthogonal to ``f``.

    Reflections as quaternions: ``R_f(x) = -f x f^-1`` with pure-vector quaternions (``f^-1 =
    -f / |f|^2``, and ``f`` is normalized first: the plane depends only on its
    direction), evaluated by quaternion products; it equals the familiar
    ``x - 2 (x.f) f / |f|^2``. ``f``: a non-zero 3D vector, or a Quaternion
    with ``w = 0``.
    """
    if isinstance(f, Quaternion):
        if f.w != 0.0:
            raise GeometryError(f"f: must be a pure vector (w = 0) to describe a plane, got w = {f.w!r}")
        f = f.vector
    normal = as_direction(f, "f")  # unit, so f^-1 = -f
    points = _as_vectors(x, "x")
    pure_f = np.concatenate([[0.0], normal])
    inverse_f = np.concatenate([[0.0], -normal])
    pure_x = np.concatenate([np.zeros(points.shape[:-1] + (1,)), points], axis=-1)
    reflected = -hamilton_product(hamilton_product(pure_f, pure_x), inverse_f)
    return reflected[..., 1:]
