"""Cameras: perspective or orthographic, posed by eye/target/up or by position + orientation quaternion.

A camera is a rigid pose (``eye`` and the rotation ``orientation`` whose
columns are the camera's right, up and back axes in world coordinates; the
camera looks along ``-back``) plus a :class:`Lens` (the projection and its
parameters). ``focus_distance`` is the distance from the eye to the point it
orbits (the target). Classes that hold a lens (:class:`Camera`, the viewer's
orbit) take :func:`lens_keywords`: the lens parameters are given and read as
their own (``Camera.look_at(..., fov_deg=35.0)``, ``camera.near``).

Conventions are OpenGL's: the view matrix maps world to camera space (camera
at the origin looking down -z), the projection maps camera space to clip
space with NDC depth in [-1, 1].

:meth:`Camera.fit` frames a set of points (the scene's sampled geometry):
for perspective it moves the eye along the view axis until every point lies
inside the frustum shrunk by ``margin``; for orthographic it sets the visible
height. Both recentre the target on the points' projected extent.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from operator import attrgetter
from typing import Any

import numpy as np

from curvepatch.renderer.scene import fields
from curvepatch.renderer.scene.fields import SceneError

PROJECTIONS = ("perspective", "orthographic")


def _unit(v, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not math.isfinite(n) or n == 0.0:
        raise SceneError(f"{name}: must be a non-zero finite vector, got {v.tolist()}")
    return v / n


def look_at_orientation(eye, target, up) -> np.ndarray:
    """Rotation (columns right, up, back) of a camera at ``eye`` looking at ``target``."""
    back = _unit(np.asarray(eye, float) - np.asarray(target, float), "eye - target")
    up = _unit(up, "up")
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-9:
        raise SceneError("camera.up: is parallel to the viewing direction; choose another up vector")
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    return np.stack([right, true_up, back], axis=1)


def front_axis(up) -> np.ndarray:
    """The world direction a default camera looks *from*: +z for y-up scenes, -y for z-up scenes.

    With up = y the right axis is +x; with up = z (the teapot file's
    convention) it is also +x. Other up vectors use Gram-Schmidt on +z.
    """
    up = _unit(up, "up")
    reference = np.array([0.0, -1.0, 0.0]) if abs(up[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
    front = reference - up * float(reference @ up)
    return front / np.linalg.norm(front)


def view_direction(up, azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector from the target toward the eye for an orbit angle pair about ``up``.

    ``d = cos(el) (cos(az) front + sin(az) right) + sin(el) up``: azimuth turns
    the eye to the right around the up axis, elevation raises it.
    """
    up = _unit(up, "up")
    front = front_axis(up)
    right = np.cross(up, front)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return math.cos(el) * (math.cos(az) * front + math.sin(az) * right) + math.sin(el) * up


def log_lerp(a: float, b: float, s: float) -> float:
    """``a (b / a)^s``: from ``a`` (``s = 0``) to ``b`` (``s = 1``) by equal ratios (positive ``a``, ``b``);
    blends sizes so that a zoom feels uniform."""
    return a * (b / a) ** s


@dataclass(frozen=True)
class Lens:
    """How a camera projects camera space to the image.

    ``projection``: one of :data:`PROJECTIONS`. ``fov_deg``: the vertical
    field of view in degrees (perspective). ``height``: the visible world
    height (orthographic). ``near``/``far``: the clip distances along the
    view axis (world units).
    """

    projection: str = "perspective"
    fov_deg: float = 30.0
    height: float = 2.0
    near: float = 0.05
    far: float = 100.0

    def __post_init__(self):
        if self.projection not in PROJECTIONS:
            raise SceneError(f"projection: expected one of {', '.join(PROJECTIONS)}, got {self.projection!r}")

    def visible_height(self, depth: float) -> float:
        """World height of the image at ``depth`` along the view axis: ``2 depth tan(fov/2)`` (perspective,
        ``depth`` at least ``near``) or ``height`` (orthographic)."""
        if self.projection == "perspective":
            return 2.0 * max(depth, self.near) * math.tan(math.radians(self.fov_deg) / 2.0)
        return self.height

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """Camera -> clip (4x4 float64) for ``aspect = width / height``."""
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        if self.projection == "perspective":
            cot = 1.0 / math.tan(math.radians(self.fov_deg) / 2.0)
            m[0, 0] = cot / aspect
            m[1, 1] = cot
            m[2, 2] = (f + n) / (n - f)
            m[2, 3] = 2.0 * f * n / (n - f)
            m[3, 2] = -1.0
        else:
            half_h = self.height / 2.0
            m[0, 0] = 1.0 / (half_h * aspect)
            m[1, 1] = 1.0 / half_h
            m[2, 2] = -2.0 / (f - n)
            m[2, 3] = -(f + n) / (f - n)
            m[3, 3] = 1.0
        return m

    def toward(self, end: "Lens", s: float) -> "Lens":
        """The lens a fraction ``s`` in [0, 1] of the way to ``end``: the field of view linearly, the height
        and clip planes by :func:`log_lerp`; the projection switches to ``end``'s at ``s = 1``."""
        return Lens(projection=end.projection if s >= 1.0 else self.projection,
                    fov_deg=self.fov_deg + s * (end.fov_deg - self.fov_deg),
                    height=log_lerp(self.height, end.height, s), near=log_lerp(self.near, end.near, s),
                    far=log_lerp(self.far, end.far, s))


#: The names of :class:`Lens`'s parameters (the keywords that :func:`lens_keywords` classes take).
LENS_FIELDS = tuple(f.name for f in dataclasses.fields(Lens))


def lens_keywords(cls):
    """Class decorator for a frozen dataclass with a ``lens: Lens`` field.

    Its constructor (and so :func:`dataclasses.replace`) also takes the lens
    parameters (:data:`LENS_FIELDS`) as keywords, folded into ``lens`` (into
    the given one, else the default :class:`Lens`); each reads as an
    attribute of the instance (``camera.fov_deg`` is ``camera.lens.fov_deg``).
    """
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        options = {name: kwargs.pop(name) for name in LENS_FIELDS if name in kwargs}
        if options:
            kwargs["lens"] = replace(kwargs.get("lens") or Lens(), **options)
        init(self, *args, **kwargs)
        if not isinstance(self.lens, Lens):
            raise TypeError(f"lens: expected a Lens, got {type(self.lens).__name__}; give the lens parameters "
                            f"({', '.join(LENS_FIELDS)}) as keywords or as lens=Lens(...)")

    cls.__init__ = __init__
    for name in LENS_FIELDS:
        setattr(cls, name, property(attrgetter(f"lens.{name}"), doc=f"``lens.{name}`` (see :class:`Lens`)."))
    return cls


@lens_keywords
@dataclass(frozen=True)
class Camera:
    """A posed camera. Build with :meth:`look_at`, :meth:`from_pose` or :meth:`from_json`.

    ``eye``: position ``(3,)``; ``orientation``: rotation ``(3, 3)`` with
    the columns right, up, back; ``focus_distance``: eye to target (world
    units); ``lens``: the projection, whose parameters (``projection``,
    ``fov_deg``, ``height``, ``near``, ``far``) may also be given as keywords.
    """

    eye: np.ndarray
    orientation: np.ndarray
    focus_distance: float
    lens: Lens = Lens()

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def look_at(cls, eye, target, up=(0.0, 1.0, 0.0), **kwargs) -> "Camera":
        eye = np.asarray(eye, dtype=np.float64)
        target = np.asarray(target, dtype=np.float64)
        distance = float(np.linalg.norm(eye - target))
        if distance == 0.0:
            raise SceneError("camera: eye and target coincide; move the eye away from the target")
        return cls(eye=eye, orientation=look_at_orientation(eye, target, up), focus_distance=distance, **kwargs)

    @classmethod
    def from_pose(cls, position, orientation, focus_distance: float = 10.0, **kwargs) -> "Camera":
        """``orientation``: a :class:`geometry.Quaternion` rotating camera axes into world axes."""
        matrix = np.asarray(orientation.normalized().to_matrix(), dtype=np.float64)
        return cls(eye=np.asarray(position, dtype=np.float64), orientation=matrix,
                   focus_distance=float(focus_distance), **kwargs)

    # -- pose --------------------------------------------------------------------------------
    @property
    def right(self) -> np.ndarray:
        return self.orientation[:, 0]

    @property
    def up(self) -> np.ndarray:
        return self.orientation[:, 1]

    @property
    def back(self) -> np.ndarray:
        return self.orientation[:, 2]

    @property
    def target(self) -> np.ndarray:
        return self.eye - self.back * self.focus_distance

    @property
    def quaternion(self):
        """The orientation as a unit :class:`geometry.Quaternion`."""
        from curvepatch.geometry import Quaternion

        return Quaternion.from_matrix(self.orientation)

    def with_pose(self, eye, orientation) -> "Camera":
        return replace(self, eye=np.asarray(eye, dtype=np.float64), orientation=np.asarray(orientation, float))

    def orbited(self, rotation) -> "Camera":
        """The camera rotated rigidly about its target by ``rotation`` (a 3x3 matrix)."""
        rotation = np.asarray(rotation, dtype=np.float64)
        target = self.target
        return self.with_pose(target + rotation @ (self.eye - target), rotation @ self.orientation)

    # -- matrices ------------------------------------------------------------------------------
    def view_matrix(self) -> np.ndarray:
        """World -> camera (4x4 float64): ``[R^T | -R^T eye]``."""
        m = np.eye(4)
        m[:3, :3] = self.orientation.T
        m[:3, 3] = -self.orientation.T @ self.eye
        return m

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """Camera -> clip (4x4 float64) for ``aspect = width / height`` (:meth:`Lens.projection_matrix`)."""
        return self.lens.projection_matrix(aspect)

    def pixels_per_unit(self, depth: float, image_height: int) -> float:
        """Screen pixels per world unit for a distance ``depth`` along the view axis."""
        return image_height / self.lens.visible_height(depth)

    def project(self, points, width: int, height: int) -> np.ndarray:
        """World points ``(N, 3)`` -> pixel coordinates ``(N, 2)`` (origin top-left, y down) and
        camera-space depth; returns ``(N, 3)``: ``x_px, y_px, depth``. A point in the eye's plane (perspective
        ``w = 0``) gets non-finite pixels, quietly: callers tell such points by their depth."""
        points = np.asarray(points, dtype=np.float64)
        homogeneous = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1)
        camera_space = homogeneous @ self.view_matrix().T
        clip = camera_space @ self.projection_matrix(width / height).T
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = clip[..., :3] / clip[..., 3:4]
        x = (ndc[..., 0] + 1.0) * 0.5 * width
        y = (1.0 - ndc[..., 1]) * 0.5 * height
        return np.stack([x, y, -camera_space[..., 2]], axis=-1)

    # -- framing --------------------------------------------------------------------------------
    def fit(self, points, aspect: float, margin: float = 0.08) -> "Camera":
        """A camera with this orientation and projection that frames ``points`` ``(N, 3)``
        (or a :class:`renderer.Scene`: its sampled visible geometry).

        Perspective: with ``x_p, y_p, z_p`` the point offsets along right, up
        and back from the points' centre, a point fits horizontally when
        ``|x_p| <= (d - z_p) tan(fov_x / 2)``, so the eye distance is
        ``d = max_p(|x_p| / tan_x + z_p, |y_p| / tan_y + z_p)``; the target
        then moves to the centre of the projected extent and ``d`` is
        recomputed around it (a few rounds converge). ``margin`` shrinks the
        usable frustum: the limiting axis keeps ``margin`` of the image free
        on both sides.
        """
        if hasattr(points, "sample_points"):
            points = points.sample_points()
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if points.shape[0] == 0:
            return self
        shrink = 1.0 - 2.0 * margin
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = 0.5 * (lo + hi)
        size = float(np.linalg.norm(hi - lo))
        # The smallest view that float32 coordinates of this magnitude resolve (a single point, a
        # curve whose points coincide): a few ulps across.
        smallest = 1e-6 * max(1.0, float(np.max(np.abs(points))))
        scale = max(size, smallest)
        axes = self.orientation
        if self.projection == "orthographic":
            local = (points - centre) @ axes
            x_lo, x_hi = local[:, 0].min(), local[:, 0].max()
            y_lo, y_hi = local[:, 1].min(), local[:, 1].max()
            centre = centre + axes[:, 0] * 0.5 * (x_lo + x_hi) + axes[:, 1] * 0.5 * (y_lo + y_hi)
            height = max(y_hi - y_lo, (x_hi - x_lo) / aspect, smallest) / shrink
            local = (points - centre) @ axes
            distance = float(local[:, 2].max()) + scale
            depths = distance - local[:, 2]
            return replace(self, eye=centre + axes[:, 2] * distance, focus_distance=distance, height=height,
                           near=max(float(depths.min()) - 0.5 * scale, 1e-4 * scale),
                           far=float(depths.max()) + 0.5 * scale)
        tan_y = math.tan(math.radians(self.fov_deg) / 2.0) * shrink
        tan_x = tan_y * aspect

        def eye_distance(centre: np.ndarray) -> float:
            local = (points - centre) @ axes
            d = np.max(np.maximum(np.abs(local[:, 0]) / tan_x, np.abs(local[:, 1]) / tan_y) + local[:, 2])
            return max(float(d), smallest)

        for _ in range(4):
            distance = eye_distance(centre)
            local = (points - centre) @ axes
            depth = distance - local[:, 2]
            # Projected extent (tangent units) -> move the target to its centre.
            sx, sy = local[:, 0] / depth, local[:, 1] / depth
            centre = centre + axes[:, 0] * 0.5 * (sx.min() + sx.max()) * distance \
                + axes[:, 1] * 0.5 * (sy.min() + sy.max()) * distance
        distance = eye_distance(centre)
        local = (points - centre) @ axes
        depths = distance - local[:, 2]
        near = max(float(depths.min()) * 0.5, 1e-4 * scale)
        far = float(depths.max()) * 1.5 + 1e-3 * scale
        return replace(self, eye=centre + axes[:, 2] * distance, focus_distance=distance, near=near, far=far)

    # -- JSON ---------------------------------------------------------------------------------
    KEYS = ("projection", "eye", "target", "up", "position", "orientation", "focus_distance", "fov_deg",
            "height", "near", "far", "fit", "margin", "azimuth_deg", "elevation_deg")


@dataclass(frozen=True)
class CameraSpec:
    """The camera as a scene file states it; :meth:`resolve` turns it into a :class:`Camera`.

    Either ``eye`` (+ ``target``, ``up``), or ``position`` + ``orientation``
    (quaternion ``[w, x, y, z]``), or neither: then the camera looks at the
    scene from ``azimuth_deg``/``elevation_deg`` about ``up`` and is fitted.
    ``fit`` defaults to true unless a pose is given.
    """

    data: Mapping[str, Any]

    @classmethod
    def from_json(cls, value: Any, path: str = "camera") -> "CameraSpec":
        data = fields.mapping(value, path, Camera.KEYS)
        if "eye" in data and "position" in data:
            raise SceneError(f"{path}: give either 'eye' (with 'target') or 'position' (with 'orientation'), "
                             "not both")
        if "orientation" in data and "position" not in data:
            raise SceneError(f"{path}.orientation: needs 'position' as well")
        if "target" in data and "orientation" in data:
            raise SceneError(f"{path}: 'target' goes with 'eye'; with 'orientation' use 'focus_distance'")
        clean: dict[str, Any] = {}
        for key in ("eye", "target", "up", "position"):
            if key in data:
                point = fields.point(data[key], fields.join(path, key), (3,))
                if np.abs(point).max() > fields.MAX_COORDINATE:
                    raise SceneError(f"{fields.join(path, key)}: coordinates beyond {fields.MAX_COORDINATE:g} overflow "
                                     "the GPU's float32; bring the camera closer to the scene")
                clean[key] = point.tolist()
        if "orientation" in data:
            q = fields.numbers_list(data["orientation"], fields.join(path, "orientation"), length=4,
                               what="quaternion components [w, x, y, z]")
            if not np.linalg.norm(q) > 0:
                raise SceneError(f"{path}.orientation: the zero quaternion is not a rotation")
            clean["orientation"] = q.tolist()
        if "projection" in data:
            clean["projection"] = fields.string(data["projection"], fields.join(path, "projection"), PROJECTIONS)
        if "fov_deg" in data:
            clean["fov_deg"] = fields.number(data["fov_deg"], fields.join(path, "fov_deg"), minimum=1.0, maximum=170.0)
        for key in ("height", "near", "far", "focus_distance"):
            if key in data:
                clean[key] = fields.number(data[key], fields.join(path, key), positive=True)
        if "near" in clean and "far" in clean and clean["far"] <= clean["near"]:
            raise SceneError(f"{path}.far: must be greater than near ({clean['near']}), got {clean['far']}")
        if "fit" in data:
            clean["fit"] = fields.boolean(data["fit"], fields.join(path, "fit"))
        if "margin" in data:
            clean["margin"] = fields.number(data["margin"], fields.join(path, "margin"), minimum=0.0, maximum=0.45)
        for key in ("azimuth_deg", "elevation_deg"):
            if key in data:
                if "eye" in data or "position" in data:
                    raise SceneError(f"{fields.join(path, key)}: only for a camera without 'eye'/'position'")
                clean[key] = fields.number(data[key], fields.join(path, key), minimum=-360.0, maximum=360.0)
        if "elevation_deg" in clean and abs(clean["elevation_deg"]) >= 89.9:
            raise SceneError(f"{path}.elevation_deg: must lie strictly between -89.9 and 89.9 (the up vector "
                             "would be parallel to the view)")
        if "eye" in clean:
            target = np.asarray(clean.get("target", [0.0, 0.0, 0.0]))
            if np.allclose(clean["eye"], target):
                raise SceneError(f"{path}.eye: coincides with the target; move the eye away")
        return cls(clean)

    def to_json(self) -> dict[str, Any]:
        return dict(self.data)

    def resolve(self, points, aspect: float, two_d: bool) -> Camera:
        """The concrete camera for a scene whose sampled geometry is ``points`` ``(N, 3)``.

        2D scenes default to an orthographic camera looking down -z in the
        curves' own units; 3D scenes to a 30 degree perspective camera from
        azimuth 30, elevation 20 degrees.
        """
        d = self.data
        up = np.asarray(d.get("up", (0.0, 1.0, 0.0)), dtype=np.float64)
        options = {key: d[key] for key in LENS_FIELDS if key in d}
        options.setdefault("projection", "orthographic" if two_d else "perspective")
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0)) if points.size else np.zeros(3)
        if "eye" in d:
            camera = Camera.look_at(d["eye"], d.get("target", centre), up, **options)
            fit = d.get("fit", False)
        elif "position" in d:
            from curvepatch.geometry import Quaternion

            camera = Camera.from_pose(d["position"], Quaternion(*d["orientation"]),
                                      d.get("focus_distance", 10.0), **options)
            fit = d.get("fit", False)
        else:
            if two_d and "azimuth_deg" not in d and "elevation_deg" not in d:
                direction = np.array([0.0, 0.0, 1.0])
                up = np.array([0.0, 1.0, 0.0]) if "up" not in d else up
            else:
                direction = view_direction(up, d.get("azimuth_deg", 30.0), d.get("elevation_deg", 20.0))
            camera = Camera.look_at(centre + direction, centre, up, **options)
            fit = d.get("fit", True)
        if fit:
            # Fitting sets the height and clip planes; the ones the file gives stay.
            camera = replace(camera.fit(points, aspect, d.get("margin", 0.06 if two_d else 0.08)), **options)
        elif "near" not in d or "far" not in d:
            camera = _auto_clip(camera, points, d)
        return require_finite_camera(camera)


def require_camera(camera: Any, name: str = "camera") -> Camera:
    """``camera`` when it is a :class:`Camera`, else a TypeError naming ``name``."""
    if not isinstance(camera, Camera):
        raise TypeError(f"{name}: expected a Camera (Camera.look_at, Camera.from_pose, or None for the scene's), "
                        f"got {type(camera).__name__}")
    return camera


def require_finite_camera(camera: Camera) -> Camera:
    """``camera`` when its pose and lens are finite with ``0 < near < far``, else a SceneError: a fit to
    coordinates whose squares overflow, or clip planes beyond float64, ends here rather than as NaN pixels."""
    lens = camera.lens
    values = [*camera.eye, *camera.orientation.ravel(), camera.focus_distance, lens.near, lens.far, lens.height]
    if not (all(math.isfinite(float(v)) for v in values) and 0.0 < lens.near < lens.far):
        raise SceneError("camera: the fitted camera is not finite (eye, near and far planes); the scene's "
                         "coordinates are too large or too far apart to frame")
    return camera


def _auto_clip(camera: Camera, points: np.ndarray, data: Mapping[str, Any]) -> Camera:
    """Clip distances that enclose ``points`` for a camera whose pose was given explicitly."""
    if points.size == 0:
        return camera
    depths = (camera.eye - points) @ camera.back
    size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) or 1.0
    # Half the nearest depth in front of the eye: a floor relative to the scene's size would clip a
    # near object when another lies far away.
    ahead = depths[depths > 0]
    near = data.get("near", float(ahead.min()) * 0.5 if ahead.size else 1e-4 * size)
    far = data.get("far", max(float(depths.max()) * 1.5, near * 2.0) + 1e-3 * size)
    return replace(camera, near=near, far=far)
