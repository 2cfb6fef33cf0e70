"""Control-point editing of a scene: picking, view-plane drags, adding and removing points, undo. No GL.

An object is editable when its kind keeps a list of points in its
parameters (``control_points``: Bezier, B-spline; ``points``: Catmull-Rom,
kappa, interpolating and Hermite splines; ``control_net``: Bezier patches,
B-spline surfaces) and its style shows them (control points, polygon or
net; ``C`` in the viewer turns them on). What an edit may do with a kind is
its row of the kinds table (:class:`renderer.scene.kinds.ObjectKind`):
``resizable`` kinds take added and removed points, and ``incremental``
ones re-solve warm. Edits change the object's parameters and bump its
revision, so the renderer refreshes that object's buffers in place on the
next frame:

* incremental kinds (kappa-curves) re-solve warm-started from the current
  solution (``moved`` / ``inserted`` / ``removed``, e.g.
  :meth:`geometry.KappaCurve.moved`), which keeps a drag interactive;
* every other kind rebuilds its geometry from the new points through
  :meth:`renderer.scene.scene.SceneObject.update` (validated like a loaded file).

A drag moves the point in a plane: the object's own plane for 2D points,
else the plane through the point facing the camera (a view-plane drag).
Each edit (a whole drag, an insertion, a removal) pushes an undo snapshot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from curvepatch.renderer.scene.kinds import resizable_kinds
from curvepatch.renderer.viewer.arcball import cursor_ray, ray_plane

#: Parameter keys holding an object's editable points, in lookup order.
POINT_KEYS = ("control_points", "points", "control_net")


class EditError(ValueError):
    """An edit that cannot be made; the message says why (the scene is left unchanged)."""


@dataclass(frozen=True)
class PointRef:
    """One editable point: ``scene.objects[object_index]``, point ``index`` (row-major in a control net)."""

    object_index: int
    index: int


@dataclass
class _Drag:
    ref: PointRef
    plane_point: np.ndarray
    plane_normal: np.ndarray
    offset: np.ndarray  # grabbed point - cursor hit, so the point does not jump to the cursor
    snapshot: "_Snapshot"
    moved: bool = False


@dataclass(frozen=True)
class _Snapshot:
    object_index: int
    params: dict
    geometry: object


def point_key(obj) -> str | None:
    """The parameter key of ``obj``'s editable points, or None."""
    return next((key for key in POINT_KEYS if key in obj.params), None)


def shows_points(obj) -> bool:
    """True when ``obj`` is visible and its style draws its control points, polygon or net."""
    style = obj.style
    if not obj.visible:
        return False
    if obj.is_curve:
        return style.control_points is not None or style.control_polygon is not None
    return style.control_net is not None or style.control_points is not None


def object_points(obj) -> np.ndarray:
    """``obj``'s editable points in object coordinates, flattened to ``(N, d)`` (d = 2 or 3)."""
    points = np.asarray(obj.params[point_key(obj)], dtype=np.float64)
    return points.reshape(-1, points.shape[-1])


def world_points(obj) -> np.ndarray:
    """``obj``'s editable points in world coordinates ``(N, 3)``."""
    return obj.transform.apply(object_points(obj))


def to_object(obj, world_point, dimension: int) -> np.ndarray:
    """World point -> ``obj``'s coordinates (solving the model matrix), the first ``dimension`` of them."""
    matrix = obj.transform.matrix()
    local = np.linalg.solve(matrix[:3, :3], np.asarray(world_point, dtype=np.float64) - matrix[:3, 3])
    return local[:dimension]


def object_plane(obj) -> tuple[np.ndarray, np.ndarray]:
    """Point and normal (world) of the plane z = 0 of ``obj``'s coordinates, where its 2D points lie."""
    matrix = obj.transform.matrix()
    return matrix[:3, 3].copy(), np.cross(matrix[:3, 0], matrix[:3, 1])


# -- applying changes --------------------------------------------------------------------------

def _install_warm(obj, curve) -> None:
    """Put a warm-started re-solve of an incremental kind in place of ``obj``'s geometry (what ``update``
    does, minus the cold solve): new points parameter, new geometry, next revision."""
    obj.params = {**obj.params, "points": curve.points}
    obj.geometry = curve
    obj.revision += 1


def _check_resizable(obj) -> None:
    if not obj.object_kind.resizable:
        raise EditError(f"{obj.path}: a {obj.kind} keeps its number of points; points can be added to and "
                        f"removed from {', '.join(resizable_kinds())} objects")


def move_point(obj, index: int, new_point) -> None:
    """Set editable point ``index`` of ``obj`` to ``new_point`` (object coordinates)."""
    if obj.object_kind.incremental:
        _install_warm(obj, obj.geometry.moved(index, new_point))
        return
    key = point_key(obj)
    points = np.array(obj.params[key], dtype=np.float64)
    flat = points.reshape(-1, points.shape[-1])
    flat[index] = new_point
    obj.update(**{key: points})


def insert_point(obj, index: int, point) -> None:
    """Insert ``point`` (object coordinates) before point ``index`` (``index = N`` appends); a weight of 1
    goes with it when the curve is rational."""
    _check_resizable(obj)
    if obj.object_kind.incremental:
        _install_warm(obj, obj.geometry.inserted(index, point))
        return
    key = point_key(obj)
    changes = {key: np.insert(np.asarray(obj.params[key], dtype=np.float64), index, point, axis=0)}
    if "weights" in obj.params:
        changes["weights"] = np.insert(np.asarray(obj.params["weights"], dtype=np.float64), index, 1.0)
    obj.update(**changes)


def remove_point(obj, index: int) -> None:
    """Remove point ``index`` (and its weight)."""
    _check_resizable(obj)
    if obj.object_kind.incremental:
        _install_warm(obj, obj.geometry.removed(index))
        return
    key = point_key(obj)
    changes = {key: np.delete(np.asarray(obj.params[key], dtype=np.float64), index, axis=0)}
    if "weights" in obj.params:
        changes["weights"] = np.delete(np.asarray(obj.params["weights"], dtype=np.float64), index)
    obj.update(**changes)


def _segment_parameter(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Unclamped parameter of the point of line ``a b`` nearest to ``p``: ``(p - a).(b - a) / |b - a|^2``."""
    chord = b - a
    length2 = float(chord @ chord)
    return float((p - a) @ chord) / length2 if length2 > 0 else 0.0


# -- the editor ---------------------------------------------------------------------------------

@dataclass
class Editor:
    """Editing state over ``scene``: the selected point, a drag in progress, the undo stack.

    Cursor positions are window pixels (origin top-left) of an image of
    ``size = (width, height)`` drawn with ``camera``.
    """

    scene: object
    selected: PointRef | None = None
    unsaved: bool = False
    _drag: _Drag | None = None
    _undo: list = field(default_factory=list)

    @property
    def dragging(self) -> bool:
        return self._drag is not None

    def editable(self) -> list[int]:
        """Indices of the objects whose points can be picked now."""
        return [i for i, obj in enumerate(self.scene.objects) if point_key(obj) is not None and shows_points(obj)]

    def pick(self, camera, size, x: float, y: float, radius: float) -> PointRef | None:
        """The shown editable point nearest to pixel ``(x, y)`` within ``radius`` pixels (the nearer to the
        camera on a tie), or None."""
        best, best_key = None, None
        for object_index in self.editable():
            projected = camera.project(world_points(self.scene.objects[object_index]), *size)
            distance = np.hypot(projected[:, 0] - x, projected[:, 1] - y)
            distance[projected[:, 2] <= 0] = np.inf
            k = int(np.argmin(distance))
            key = (float(distance[k]), float(projected[k, 2]))
            if key[0] <= radius and (best_key is None or key < best_key):
                best, best_key = PointRef(object_index, k), key
        return best

    def _snapshot(self, object_index: int) -> _Snapshot:
        obj = self.scene.objects[object_index]
        return _Snapshot(object_index, obj.params, obj.geometry)

    def _push(self, snapshot: _Snapshot) -> None:
        self._undo.append(snapshot)
        self.unsaved = True

    # -- dragging --------------------------------------------------------------------------------
    def begin_drag(self, ref: PointRef, camera, size, x: float, y: float) -> None:
        """Grab point ``ref`` under the cursor (it becomes the selection)."""
        obj = self.scene.objects[ref.object_index]
        grabbed = world_points(obj)[ref.index]
        if object_points(obj).shape[1] == 2:
            plane_point, normal = object_plane(obj)
        else:
            plane_point, normal = grabbed, camera.back.copy()
        hit = ray_plane(*cursor_ray(camera, x, y, *size), plane_point, normal)
        offset = grabbed - hit if hit is not None else np.zeros(3)
        self.selected = ref
        self._drag = _Drag(ref, plane_point, normal, offset, self._snapshot(ref.object_index))

    def drag_to(self, camera, size, x: float, y: float) -> None:
        """Move the grabbed point to where the cursor ray meets its drag plane.

        Raises :class:`EditError` (the point stays where it was) when the
        new position is invalid for the object, e.g. two coincident kappa points.
        """
        drag = self._drag
        if drag is None:
            return
        hit = ray_plane(*cursor_ray(camera, x, y, *size), drag.plane_point, drag.plane_normal)
        if hit is None:
            return
        obj = self.scene.objects[drag.ref.object_index]
        dimension = object_points(obj).shape[1]
        try:
            move_point(obj, drag.ref.index, to_object(obj, hit + drag.offset, dimension))
        except ValueError as exc:
            raise EditError(str(exc)) from None
        if not drag.moved:
            drag.moved = True
            self._push(drag.snapshot)

    def end_drag(self) -> None:
        self._drag = None

    # -- adding and removing -----------------------------------------------------------------------
    def add_point(self, camera, size, x: float, y: float) -> PointRef:
        """Insert a point at the cursor into the nearest shown curve's point list.

        It goes between the two neighbours of the polygon edge nearest the
        cursor on screen (before the first or after the last point when the
        cursor lies beyond an open polygon's end), in the object's plane for
        2D curves, else in the plane through that edge's nearest point
        facing the camera. The new point becomes the selection.
        """
        cursor = np.array([x, y], dtype=np.float64)
        best = None
        for object_index in self.editable():
            obj = self.scene.objects[object_index]
            if not obj.is_curve or not obj.object_kind.resizable:
                continue
            world = world_points(obj)
            screen = camera.project(world, *size)
            closed = bool(obj.params.get("closed", False))
            count = world.shape[0]
            edges = [(i, i + 1) for i in range(count - 1)] + ([(count - 1, 0)] if closed and count > 2 else [])
            for i, j in edges:
                u = _segment_parameter(cursor, screen[i, :2], screen[j, :2])
                if not closed and i == 0 and u < 0.0:
                    insert_at = 0
                elif not closed and j == count - 1 and u > 1.0:
                    insert_at = count
                else:
                    insert_at = j if j > i else count
                clamped = min(max(u, 0.0), 1.0)
                on_screen = screen[i, :2] + clamped * (screen[j, :2] - screen[i, :2])
                distance = float(np.linalg.norm(cursor - on_screen))
                if best is None or distance < best[0]:
                    best = (distance, object_index, insert_at, world[i] + clamped * (world[j] - world[i]))
        if best is None:
            raise EditError("shift-click adds a point to a curve whose control points are shown (press C); "
                            "none is shown")
        _, object_index, insert_at, anchor = best
        obj = self.scene.objects[object_index]
        dimension = object_points(obj).shape[1]
        plane_point, normal = object_plane(obj) if dimension == 2 else (anchor, camera.back.copy())
        hit = ray_plane(*cursor_ray(camera, x, y, *size), plane_point, normal)
        if hit is None:
            raise EditError("the cursor ray runs parallel to the curve's plane; turn the view and try again")
        snapshot = self._snapshot(object_index)
        try:
            insert_point(obj, insert_at, to_object(obj, hit, dimension))
        except ValueError as exc:
            raise EditError(str(exc)) from None
        self._push(snapshot)
        self.selected = PointRef(object_index, insert_at)
        return self.selected

    def remove_selected(self) -> PointRef:
        """Remove the selected point; returns what was removed."""
        ref = self.selected
        if ref is None:
            raise EditError("no point is selected; click a control point first")
        snapshot = self._snapshot(ref.object_index)
        try:
            remove_point(self.scene.objects[ref.object_index], ref.index)
        except ValueError as exc:
            raise EditError(str(exc)) from None
        self._push(snapshot)
        self.selected = None
        return ref

    # -- undo and save -----------------------------------------------------------------------------
    def undo(self) -> int:
        """Restore the object changed by the last edit; returns its index."""
        if not self._undo:
            raise EditError("nothing to undo")
        snapshot = self._undo.pop()
        obj = self.scene.objects[snapshot.object_index]
        obj.params, obj.geometry = snapshot.params, snapshot.geometry
        obj.revision += 1
        self.selected = None
        self.unsaved = bool(self._undo)
        return snapshot.object_index

    def save(self, path) -> Path:
        """Write the scene (with its edits) as JSON to ``path``, atomically."""
        path = Path(path)
        self.scene.save(path)
        self.unsaved = False
        return path
