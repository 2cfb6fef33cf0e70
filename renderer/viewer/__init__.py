"""The realtime viewer: ``curvepatch view`` (see ``docs/viewer.md``).

* :mod:`renderer.viewer.window` -- :class:`Viewer`, the GLFW window: it wires
  the window's events to the parts below, draws frames, takes screenshots;
* :mod:`renderer.viewer.controls` -- the key and mouse tables and the help
  made from them (no GL);
* :mod:`renderer.viewer.animator` -- the camera over time: preset and stored
  views, transitions, the turntable (no GL);
* :mod:`renderer.viewer.watcher` -- live reload of the scene file (no GL);
* :mod:`renderer.viewer.quality` -- motion frames and the full-quality redraw after them (no GL);
* :mod:`renderer.viewer.editing` -- control-point picking, drags, insertion,
  removal and undo (no GL);
* :mod:`renderer.viewer.display` -- the display toggles as style changes (no GL);
* :mod:`renderer.viewer.synthetic` -- synthetic input that drives a viewer
  through its handlers (tests, scripts, benchmarks);
* :mod:`renderer.viewer.arcball` -- the camera maths (no GL).

Importing this package loads glfw and moderngl.
"""

from __future__ import annotations

from curvepatch.renderer.viewer.controls import HELP
from curvepatch.renderer.viewer.editing import EditError, Editor, PointRef
from curvepatch.renderer.viewer.synthetic import SyntheticInput
from curvepatch.renderer.viewer.window import Viewer, available_pipelines

__all__ = ["Viewer", "Editor", "EditError", "PointRef", "SyntheticInput", "HELP", "available_pipelines"]
