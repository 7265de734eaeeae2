"""The Python API: load a scene or mesh, render a mode, get NumPy arrays.

    import app
    scene = app.load("builtin:torus?sections=24")     # or a .toml scene or a mesh file
    frame = app.render(scene, mode="gouraud", size=(512, 512))
    frame.color   # (512, 512, 3) float32, unclamped; row 0 at the top
    frame.depth   # (512, 512) float32 window depth, 1.0 = background
    frame.face    # (512, 512) int32 prepared-triangle index, -1 = background
    frame.color8  # (512, 512, 3) uint8, the 8-bit image as GL produced it
    frame         # in a notebook: the image itself (Frame._repr_png_)
    app.show(scene, size=(256, 256))  # the classic methods and their error heat maps

A module-level mesh cache lives here, in the front end, so that repeated calls are cheap
(the engines are created once per process by app/engines.py); the core modules keep no state.
"""

from __future__ import annotations

from pathlib import Path

from app.engines import engine
from app.frame import Frame
from app.grid import ImageGrid, method_grid
from app.loading import load as load_path
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.render_options import check_request
from app.rendering import render_frame
from app.scene import Scene
from app.shading import CLASSIC

__all__ = ["engine", "load", "prepare", "render", "show"]

_MESHES = MeshCache(limit=8)


def load(path: str | Path | None = None, cache: MeshCache | None = None) -> Scene:
    """A scene file, a mesh file (a default scene is fitted around it) or ``builtin:NAME``;
    None loads the bundled default scene. `cache` (default: this module's) holds the mesh
    loaded to fit the scene."""
    return load_path(path, cache or _MESHES)


def prepare(scene: Scene) -> PreparedScene:
    return prepare_scene(scene, _MESHES)


def render(scene: Scene | PreparedScene, mode: str | None = None, size=None, *,
           engine_name: str = "gl", samples: int = 0, camera=None,
           analysis: bool = True) -> Frame:
    """Render one mode of a scene into a Frame (colour, depth, face ids, 8-bit image).

    analysis=False (GL only) renders just the 8-bit image, the cheaper path PNG output uses."""
    check_request(mode, size, samples, engine_name, camera)  # before the scene is prepared
    prepared = scene if isinstance(scene, PreparedScene) else prepare(scene)
    return render_frame(prepared, mode, size, engine_name=engine_name, samples=samples,
                        camera=camera, analysis=analysis)


def show(scene: Scene | PreparedScene | str | Path | None = None, mode: str = "all",
         size=None, *, engine_name: str = "gl", camera=None, error: bool = True) -> ImageGrid:
    """An image grid for a notebook: `mode` ("all": the classic methods side by side, or one
    method) rendered and, where a truth exists, each one's signed error heat map below it
    (against the analytic truth, or a labelled stand-in). A path or builtin is loaded."""
    check_request(None if mode == "all" else mode, size, 0, engine_name, camera)
    if not isinstance(scene, Scene | PreparedScene):
        scene = load(scene)
    prepared = scene if isinstance(scene, PreparedScene) else prepare(scene)
    modes = list(CLASSIC) if mode == "all" else [mode]
    return method_grid(prepared, modes, size, engine_name=engine_name, camera=camera,
                       error=error)
