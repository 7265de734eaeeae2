"""The Python API: load a scene or mesh, render a mode, get NumPy arrays.

    import app
    scene = app.load("builtin:torus?sections=24")     # or a .toml scene or a mesh file
    frame = app.render(scene, mode="gouraud", size=(512, 512))
    frame.color   # (512, 512, 3) float32, unclamped; row 0 at the top
    frame.depth   # (512, 512) float32 window depth, 1.0 = background
    frame.face    # (512, 512) int32 prepared-triangle index, -1 = background
    frame.color8  # (512, 512, 3) uint8, the 8-bit image as GL produced it

A module-level mesh cache and engines (one EGL context) live here, in the front end, so that
repeated calls are cheap; the core modules keep no state.
"""

from __future__ import annotations

import os
from pathlib import Path

from app.errors import ShadelabError
from app.frame import Frame
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.render_options import check_reference_size, check_samples, check_size
from app.resources import default_scene_path
from app.scene import Camera, Scene, fitted_scene, load_scene, resolve_mesh_spec
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms

_MESHES = MeshCache(limit=8)
_ENGINES: dict[str, object] = {}

SCENE_SUFFIXES = (".toml",)


def load(path: str | Path | None = None, cache: MeshCache | None = None) -> Scene:
    """A scene file, a mesh file (a default scene is fitted around it) or ``builtin:NAME``;
    None loads the bundled default scene. `cache` (default: this module's) holds the mesh
    loaded to fit the scene; the viewer passes its own so that it can drop it again."""
    if path is None:
        return load_scene(default_scene_path())
    text = str(path)
    if Path(text).suffix.lower() in SCENE_SUFFIXES:
        return load_scene(text)
    spec = resolve_mesh_spec(text, Path.cwd())
    if not spec.startswith("builtin:"):  # absolute, links kept: messages name what was typed
        spec = os.path.abspath(spec)
    mesh, _ = (cache or _MESHES).prepare(spec, "file", 30.0)
    radius = float((mesh.positions ** 2).sum(axis=1).max() ** 0.5)
    return fitted_scene(spec, mesh.center, radius, source=text)


def prepare(scene: Scene) -> PreparedScene:
    return prepare_scene(scene, _MESHES)


def engine(name: str = "gl"):
    """The GL engine (EGL, headless) or the NumPy reference engine, created once."""
    if name not in _ENGINES:
        if name == "gl":
            from app.gpu.engine import GLEngine
            _ENGINES[name] = GLEngine()
        elif name == "numpy":
            from app.reference.render import ReferenceEngine
            _ENGINES[name] = ReferenceEngine()
        else:
            raise ShadelabError(f"unknown engine {name!r}; use gl or numpy")
    return _ENGINES[name]


def render(scene: Scene | PreparedScene, mode: str | None = None, size=None, *,
           engine_name: str = "gl", samples: int = 0, camera=None,
           analysis: bool = True) -> Frame:
    """Render one mode of a scene into a Frame (colour, depth, face ids, 8-bit image).

    analysis=False (GL only) renders just the 8-bit image, the cheaper path PNG output uses."""
    # the command line's checks, with its words, before anything is loaded or allocated
    eng = engine(engine_name)
    samples = check_samples(samples, engine_name)
    size = None if size is None else check_size(size)
    if camera is not None and not isinstance(camera, Camera):
        raise ShadelabError(f"camera must be an app.scene.Camera, got {type(camera).__name__}")
    if mode is not None and mode not in MODE_NAMES:
        raise ShadelabError(f"unknown mode {mode!r}; use one of {', '.join(MODE_NAMES)}")
    prepared = scene if isinstance(scene, PreparedScene) else prepare(scene)
    mode = mode or prepared.scene.render.mode
    uniforms = frame_uniforms(prepared, camera, size)
    if engine_name == "gl":
        return eng.render(prepared, uniforms, mode, samples=samples, analysis=analysis)
    check_reference_size(uniforms.size)
    return eng.render(prepared, uniforms, mode)
