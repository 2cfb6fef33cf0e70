"""The viewer's camera over time: preset views, stored views, transitions and the turntable. No GL, no window.

A :class:`CameraAnimator` holds the current :class:`~renderer.viewer.arcball.Orbit`
and moves it on in :meth:`~CameraAnimator.advance`, given the time in
seconds: a transition to another orbit eases along
:func:`~renderer.viewer.arcball.interpolate` with
:func:`~renderer.viewer.arcball.smoothstep` over :data:`TRANSITION_SECONDS`;
the turntable turns the orbit about the scene's up axis at
:data:`TURNTABLE_SPEED`. Input that moves the camera directly (a drag, a
zoom) calls :meth:`~CameraAnimator.stop` and sets ``orbit``.
"""

from __future__ import annotations

import math

import numpy as np

from curvepatch.geometry import Quaternion
from curvepatch.renderer.scene.camera import look_at_orientation, view_direction
from curvepatch.renderer.viewer.arcball import Orbit, interpolate, smoothstep

#: Turntable speed, radians per second.
TURNTABLE_SPEED = math.radians(30.0)
#: Duration of the transition to another view, seconds.
TRANSITION_SECONDS = 0.45
#: Default views of the number keys: name, (azimuth, elevation) in degrees about the scene's up axis
#: (key 1 is the scene's own camera, the home view).
PRESET_VIEWS = {
    2: ("front", (0.0, 0.0)),
    3: ("right", (90.0, 0.0)),
    4: ("top", (0.0, 90.0)),
    5: ("back", (180.0, 0.0)),
    6: ("left", (-90.0, 0.0)),
    7: ("bottom", (0.0, -90.0)),
}


def preset_orbit(orbit: Orbit, up, azimuth_deg: float, elevation_deg: float) -> Orbit:
    """``orbit`` turned to look at its target from ``azimuth_deg``/``elevation_deg`` about the world axis ``up``
    (:func:`~renderer.scene.camera.view_direction`), keeping its target, distance and lens.

    Screen-up is ``up``, except straight down or up the axis (``|elevation| >= 90``), where the front
    direction becomes screen-up (looking down) or screen-down (looking up).
    """
    up = np.asarray(up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    if abs(elevation_deg) >= 90.0:
        front = view_direction(up, azimuth_deg, 0.0)
        back = up * math.copysign(1.0, elevation_deg)
        screen_up = -front * math.copysign(1.0, elevation_deg)
    else:
        back, screen_up = view_direction(up, azimuth_deg, elevation_deg), up
    rotation = look_at_orientation(orbit.target + back, orbit.target, screen_up)
    return orbit.with_orientation(Quaternion.from_matrix(rotation))


class CameraAnimator:
    """The current orbit, a transition in progress, the turntable and the views stored in the number keys.

    Times are seconds on one clock (any origin).
    """

    def __init__(self, orbit: Orbit):
        self.orbit = orbit
        self.turntable = False
        #: Views stored by number key (Ctrl+1..9).
        self.views: dict[int, Orbit] = {}
        self._transition: tuple[Orbit, Orbit, float] | None = None
        self._last: float | None = None

    @property
    def transitioning(self) -> bool:
        return self._transition is not None

    @property
    def moving(self) -> bool:
        """True while :meth:`advance` changes the orbit (turntable playing or a transition under way)."""
        return self.turntable or self._transition is not None

    def go_to(self, orbit: Orbit, now: float) -> None:
        """Start a transition from the current orbit to ``orbit`` at time ``now``."""
        self._transition = (self.orbit, orbit, now)

    def stop(self) -> None:
        """End a transition where it is (the orbit stays as last advanced)."""
        self._transition = None

    def jump(self, orbit: Orbit) -> None:
        """Show ``orbit`` at once, ending any transition."""
        self._transition = None
        self.orbit = orbit

    def toggle_turntable(self) -> bool:
        """Play or pause the turntable (ending any transition); returns whether it plays."""
        self.turntable = not self.turntable
        self._transition = None
        return self.turntable

    def advance(self, now: float, up) -> bool:
        """Move the orbit on to time ``now``: the turntable by ``TURNTABLE_SPEED * dt`` about the world axis
        ``up`` (``dt``: seconds since the last call, 0 on the first), a transition to its eased point (its end
        once ``TRANSITION_SECONDS`` have passed). True when the orbit changed."""
        dt = 0.0 if self._last is None else max(now - self._last, 0.0)
        self._last = now
        changed = False
        if self.turntable and dt > 0.0:
            self.orbit = self.orbit.turned(up, TURNTABLE_SPEED * dt)
            changed = True
        if self._transition is not None:
            start, end, began = self._transition
            s = (now - began) / TRANSITION_SECONDS
            self.orbit = interpolate(start, end, smoothstep(s))
            if s >= 1.0:
                self.orbit = end
                self._transition = None
            changed = True
        return changed

    def store(self, number: int) -> None:
        """Store the current orbit in number key ``number``."""
        self.views[number] = self.orbit
