"""Scenes: objects with styles, a camera, lights and settings; their JSON format (the object kinds' table in
:mod:`.kinds`), field readers, overlays, captions and the built-in example scenes. No GL: a scene is data
that the pipelines draw.
"""
