"""Frame quality while the view moves. No GL, no window.

Frames drawn while the view moves (an orbit, pan or zoom, the turntable, a
view transition, a control-point drag) are motion frames: :data:`MOTION_SAMPLES`
MSAA samples and :data:`MOTION_TOLERANCE_FACTOR` times the tolerance (at
most the scene format's largest tolerance). :data:`REFINE_DELAY` seconds
after the last motion frame, the same view is drawn once more at the
scene's quality. :class:`MotionQuality` keeps that schedule and says which
samples and tolerance a frame takes.
"""

from __future__ import annotations

from dataclasses import dataclass

from curvepatch.renderer.viewer.display import TOLERANCE_RANGE

#: MSAA samples of a motion frame (at most the scene's).
MOTION_SAMPLES = 1
#: A motion frame's tolerance over the scene's.
MOTION_TOLERANCE_FACTOR = 4.0
#: Seconds from the last motion frame to the full-quality redraw.
REFINE_DELAY = 0.15


@dataclass(frozen=True)
class FrameQuality:
    """What one frame is drawn with: ``samples`` (MSAA) and ``tolerance_px`` (pixels)."""

    samples: int
    tolerance_px: float


def motion_tolerance(tolerance_px: float) -> float:
    """The tolerance of a motion frame: :data:`MOTION_TOLERANCE_FACTOR` times ``tolerance_px``, at most the
    scene format's largest (:data:`renderer.viewer.display.TOLERANCE_RANGE`)."""
    return min(tolerance_px * MOTION_TOLERANCE_FACTOR, TOLERANCE_RANGE[1])


class MotionQuality:
    """The motion-frame schedule. ``enabled`` False: every frame at full quality."""

    def __init__(self, enabled: bool = True):
        self.enabled = enabled
        #: Whether the last frame drawn was a motion frame.
        self.last_motion = False
        self._refine_at: float | None = None

    def is_motion(self, moving: bool) -> bool:
        """Whether a frame of a view that is ``moving`` is a motion frame."""
        return moving and self.enabled

    @staticmethod
    def quality(samples: int, tolerance_px: float, max_samples: int, motion: bool) -> FrameQuality:
        """A frame's quality for a scene of ``samples`` and ``tolerance_px`` on a driver allowing
        ``max_samples``: the scene's (samples clamped to the driver's), or a motion frame's."""
        samples = min(samples, max(1, int(max_samples)))
        if motion:
            return FrameQuality(min(MOTION_SAMPLES, samples), motion_tolerance(tolerance_px))
        return FrameQuality(samples, tolerance_px)

    def drawn(self, motion: bool, now: float) -> None:
        """A frame was drawn at time ``now`` (seconds): a motion frame schedules the full-quality redraw
        :data:`REFINE_DELAY` later, a full-quality frame cancels it."""
        self.last_motion = motion
        self._refine_at = now + REFINE_DELAY if motion else None

    def refine_due(self, moving: bool, now: float) -> bool:
        """Whether the full-quality redraw is due at ``now``: the view stopped and the delay has passed."""
        return not moving and self._refine_at is not None and now >= self._refine_at

    def seconds_to_refine(self, now: float) -> float | None:
        """Seconds from ``now`` to the scheduled redraw (0 when overdue), None when none is scheduled."""
        return None if self._refine_at is None else max(self._refine_at - now, 0.0)
