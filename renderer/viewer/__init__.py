"""The realtime viewer: ``curvepatch view`` (see ``docs/viewer.md``).

* :mod:`renderer.viewer.app` -- :class:`Viewer`, the GLFW window, its input
  handlers, frame loop, screenshots and live reload;
* :mod:`renderer.viewer.editing` -- control-point picking, drags, insertion,
  removal and undo (no GL);
* :mod:`renderer.viewer.display` -- the display toggles as style changes (no GL);
* :mod:`renderer.viewer.synthetic` -- synthetic input that drives a viewer
  through its handlers (tests, scripts, benchmarks);
* :mod:`renderer.viewer.arcball` -- the camera maths (no GL).

Importing this package loads glfw and moderngl.
"""

from __future__ import annotations

from curvepatch.renderer.viewer.app import HELP, Viewer, available_pipelines
from curvepatch.renderer.viewer.editing import EditError, Editor, PointRef
from curvepatch.renderer.viewer.synthetic import SyntheticInput

__all__ = ["Viewer", "Editor", "EditError", "PointRef", "SyntheticInput", "HELP", "available_pipelines"]
