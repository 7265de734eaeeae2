"""What a PATH names, as a Scene: a scene file, a mesh file or a builtin (a default scene is
fitted around a bare mesh), or nothing (the bundled default scene).

Shared by every front end (the API, `shadelab render`, `compare`, the viewer).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from app.fitted_scene import fitted_scene
from app.prepared import MeshCache, object_parts
from app.resources import default_scene_path
from app.scene import Scene
from app.scene_file import load_scene, resolve_mesh_spec
from app.scene_parts import resolve_parts

SCENE_SUFFIXES = (".toml",)


def load(path: str | Path | None, cache: MeshCache) -> Scene:
    """The Scene for `path`, its objects resolved to the parts they draw
    (app/scene_parts.py); None loads the bundled default scene. `cache` holds the meshes
    loaded (preparing the scene then reuses them)."""
    if path is None:
        return resolve_parts(load_scene(default_scene_path()), cache)
    text = str(path)
    if Path(text).suffix.lower() in SCENE_SUFFIXES:
        return resolve_parts(load_scene(text), cache)
    spec = resolve_mesh_spec(text, Path.cwd())
    if not spec.startswith("builtin:"):  # absolute, links kept: messages name what was typed
        spec = os.path.abspath(spec)
    parts = resolve_parts(fitted_scene(spec, (0, 0, 0), 1.0, source=text), cache).objects
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    meshes = [cache.mesh_and_layouts(obj.mesh, obj.normals, obj.crease_angle,
                                     object_parts(obj), obj.winding)[0] for obj in parts]
    for mesh in meshes:  # the parts' bounding box, in the file's coordinates
        low = np.minimum(low, mesh.center + mesh.positions.min(axis=0))
        high = np.maximum(high, mesh.center + mesh.positions.max(axis=0))
    center = (low + high) / 2
    radius = max(float(np.sqrt(((mesh.positions + mesh.center - center) ** 2).sum(axis=1).max()))
                 for mesh in meshes)
    return fitted_scene(parts, center, radius, source=text)
