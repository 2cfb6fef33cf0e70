"""The built-in example scenes shipped in the package (``scene/examples/*.json``) and the scene made
for a bare patch file or tea set model: what ``curvepatch render/view --example NAME`` and ``--patches FILE`` open.

Only the standard library is imported at module level (the command line parser imports this)."""

from __future__ import annotations

import os
from pathlib import Path

#: The built-in scene rendered when no scene is given.
DEMO = "demo"
#: Folder of the built-in example scenes.
EXAMPLES_DIR = Path(__file__).resolve().parent / "examples"


def builtin_examples() -> dict[str, Path]:
    """Built-in example scenes shipped in the package: name -> JSON path."""
    return {p.stem: p for p in sorted(EXAMPLES_DIR.glob("*.json"))}


def example_path(name: str) -> Path:
    """The path of built-in example ``name``; an unknown name lists the known ones."""
    from curvepatch.renderer.scene.fields import SceneError

    examples = builtin_examples()
    if name not in examples:
        import difflib

        close = difflib.get_close_matches(name, list(examples), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SceneError(f"--example: unknown example {name!r}{hint}; known examples: {', '.join(examples)}")
    return examples[name]


def load_example(name: str):
    """The built-in example ``name`` as a :class:`renderer.Scene`."""
    from curvepatch.renderer.scene.scene import Scene

    return Scene.load(example_path(name))


def patch_file_scene(path: str | os.PathLike):
    """A scene showing one patch file (the teapot text format) with a fitted camera.

    Files in that format are z-up (the Utah teapot's convention), so the
    camera's up vector is +z.
    """
    path = Path(path)
    return _patch_set_scene({"path": str(path.resolve())}, path.name,
                            path.parent.resolve() if str(path.parent) else Path.cwd())


def tea_set_scene(name: str):
    """The scene :func:`patch_file_scene` makes, for the built-in tea set model ``name`` (``"teapot"``, ...)."""
    return _patch_set_scene({"model": name}, name, Path.cwd())


def _patch_set_scene(source: dict, title: str, base_dir: Path):
    """One porcelain ``patch_set`` object (``source``: its ``path`` or ``model`` key), camera up +z."""
    from curvepatch.renderer.scene.camera import CameraSpec
    from curvepatch.renderer.scene.scene import Scene

    scene = Scene(base_dir=base_dir)
    scene.add({"type": "patch_set", **source,
               "style": {"color": "porcelain", "material": {"specular": 0.5, "shininess": 64}}})
    scene.camera = CameraSpec({"up": [0.0, 0.0, 1.0], "azimuth_deg": 25.0, "elevation_deg": 18.0})
    scene.title = title
    return scene
