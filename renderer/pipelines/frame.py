"""Per-frame state: the camera matrices (cropped to the tile being drawn), viewport, lights and tolerance,
and the uniforms every render stage reads from them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from curvepatch.renderer.gpu.uniforms import mat4
from curvepatch.renderer.scene.camera import Camera
from curvepatch.renderer.scene.kinds import CURVE
from curvepatch.renderer.scene.styles import srgb_to_linear

#: Linear-light hemisphere ambient: from above (sky) and below (ground), view space.
SKY = (0.93, 0.96, 1.0)
GROUND = (0.40, 0.38, 0.36)

#: Curves are tessellated this much finer than ``tolerance_px``: a stroke's
#: anti-aliased edge shows sub-pixel offsets (0.5 px moves edge pixels by up
#: to half their range), a shaded surface's interior does not. Strand
#: families (hair: thousands of thin strokes) keep ``tolerance_px``.
CURVE_TOLERANCE_FACTOR = 0.25


def tile_crop(image_size: tuple[int, int], offset: tuple[int, int], size: tuple[int, int]) -> np.ndarray:
    """Clip-space matrix mapping the image rectangle ``offset + size`` (pixels, origin bottom-left)
    onto the whole NDC square: ``x' = sx x + tx w`` with ``sx = W / w``, ``tx = (W - 2 x0 - w) / w``."""
    (W, H), (x0, y0), (w, h) = image_size, offset, size
    m = np.eye(4)
    m[0, 0], m[0, 3] = W / w, (W - 2.0 * x0 - w) / w
    m[1, 1], m[1, 3] = H / h, (H - 2.0 * y0 - h) / h
    return m


@dataclass
class FrameState:
    """Camera, target and lighting for one draw, with the uniforms derived from them.

    ``viewport``: the target's size in pixels; ``image_size`` and
    ``tile_offset`` (pixels, origin bottom-left) place the target inside the
    whole image when it is one tile of it.
    """

    camera: Camera
    viewport: tuple[int, int]
    image_size: tuple[int, int]
    tile_offset: tuple[int, int]
    lights: tuple
    tolerance_px: float
    #: Uniform mode: segments per curve piece / patch edge (``settings.uniform_level``); ``None``: adaptive.
    uniform_level: int | None = None
    view: np.ndarray = field(init=False)
    projection: np.ndarray = field(init=False)

    def __post_init__(self):
        W, H = self.image_size
        self.view = self.camera.view_matrix()
        full = self.camera.projection_matrix(W / H)
        self.projection = tile_crop(self.image_size, self.tile_offset, self.viewport) @ full

    def model_view_projection(self, obj) -> np.ndarray:
        return self.projection @ self.view @ obj.transform.matrix()

    def tolerance_px_for(self, obj) -> float:
        """The pixel tolerance for ``obj``: :data:`CURVE_TOLERANCE_FACTOR` finer for single curves."""
        return self.tolerance_px * (CURVE_TOLERANCE_FACTOR if obj.category == CURVE else 1.0)

    def object_tolerance(self, obj, world_points: np.ndarray) -> float:
        """``obj``'s pixel tolerance in its own units, at its point nearest to the camera."""
        scale = max(abs(s) for s in obj.transform.scale)
        return self.tolerance_px_for(obj) / self.pixels_per_unit(world_points) / scale

    def pixel_box(self, model: np.ndarray, points: np.ndarray, pad: float) -> tuple[int, int, int, int] | None:
        """Scissor box ``(x, y, w, h)`` (target pixels) around object-space ``points`` ``(N, 3)`` grown by
        ``pad`` pixels, clipped to the target; ``None`` when it misses the target. Points behind the
        camera make the box the whole target (their projection is unbounded)."""
        w, h = self.viewport
        if points.size == 0:
            return None
        homogeneous = np.concatenate([points, np.ones((points.shape[0], 1))], axis=1)
        clip = homogeneous @ (self.projection @ self.view @ model).T
        if np.any(clip[:, 3] <= 1e-9):
            return (0, 0, w, h)
        ndc = clip[:, :2] / clip[:, 3:4]
        x = (ndc[:, 0] * 0.5 + 0.5) * w
        y = (ndc[:, 1] * 0.5 + 0.5) * h
        x0, x1 = max(int(math.floor(x.min() - pad)), 0), min(int(math.ceil(x.max() + pad)), w)
        y0, y1 = max(int(math.floor(y.min() - pad)), 0), min(int(math.ceil(y.max() + pad)), h)
        if x1 <= x0 or y1 <= y0:
            return None
        return (x0, y0, x1 - x0, y1 - y0)

    def pixels_per_unit(self, world_points: np.ndarray) -> float:
        """Largest screen scale (pixels per world unit) over ``world_points`` ``(N, 3)``."""
        H = self.image_size[1]
        if self.camera.projection == "orthographic" or world_points.size == 0:
            return self.camera.pixels_per_unit(1.0, H)
        # depth = (eye - p) . back: its minimum from one matrix-vector product, without an (N, 3) temporary.
        back = self.camera.back
        nearest = max(float(self.camera.eye @ back - (world_points @ back).max()), self.camera.near)
        return self.camera.pixels_per_unit(nearest, H)

    def common_uniforms(self) -> dict:
        """The uniforms every render stage may read: matrices, target placement, lights, tolerance."""
        rotation = self.view[:3, :3]
        directions = np.zeros((3, 3), dtype=np.float32)
        colors = np.zeros((3, 3), dtype=np.float32)
        for i, light in enumerate(self.lights[:3]):
            d = np.asarray(light.direction, dtype=np.float64)
            directions[i] = d if light.space == "view" else rotation @ d
            colors[i] = srgb_to_linear(light.color[:3]) * light.intensity
        return {
            "u_view": mat4(self.view),
            "u_projection": mat4(self.projection),
            "u_view_projection": mat4(self.projection @ self.view),
            "u_viewport": tuple(float(v) for v in self.viewport),
            "u_image_size": tuple(float(v) for v in self.image_size),
            "u_tile_offset": tuple(float(v) for v in self.tile_offset),
            "u_eye_world": tuple(self.camera.eye),
            "u_view_axis_world": tuple(self.camera.back),
            "u_orthographic": int(self.camera.projection == "orthographic"),
            "u_light_count": min(len(self.lights), 3),
            "u_light_direction": directions.tobytes(),
            "u_light_color": colors.tobytes(),
            "u_sky": SKY,
            "u_ground": GROUND,
            "u_tolerance_px": float(self.tolerance_px),
        }
