"""What a PATH names, as a Scene: a scene file, a mesh file or a builtin (a default scene is
fitted around a bare mesh), or nothing (the bundled default scene).

Shared by every front end (the API, `shadelab render`, `compare`, the viewer).
"""

from __future__ import annotations

import os
from pathlib import Path

from app.fitted_scene import fitted_scene
from app.prepared import MeshCache
from app.resources import default_scene_path
from app.scene import Scene, SceneObject
from app.scene_file import load_scene, resolve_mesh_spec

SCENE_SUFFIXES = (".toml",)


def load(path: str | Path | None, cache: MeshCache) -> Scene:
    """The Scene for `path`; None loads the bundled default scene. `cache` holds the mesh
    loaded to fit a scene around it (preparing the scene then reuses it)."""
    if path is None:
        return load_scene(default_scene_path())
    text = str(path)
    if Path(text).suffix.lower() in SCENE_SUFFIXES:
        return load_scene(text)
    spec = resolve_mesh_spec(text, Path.cwd())
    if not spec.startswith("builtin:"):  # absolute, links kept: messages name what was typed
        spec = os.path.abspath(spec)
    obj = SceneObject(mesh=spec)  # the fitted scene's object: the dataclass defaults
    mesh, _ = cache.mesh_and_layouts(obj.mesh, obj.normals, obj.crease_angle)
    radius = float((mesh.positions ** 2).sum(axis=1).max() ** 0.5)
    return fitted_scene(spec, mesh.center, radius, source=text)
