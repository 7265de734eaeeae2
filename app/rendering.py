"""Rendering a scene's modes through a named engine: what the API, `shadelab render` and
the demo's triptych share."""

from __future__ import annotations

from app.engines import engine
from app.errors import ShadelabError
from app.frame import Frame, assert_finite
from app.loading import load
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.shading import MODES, for_mode
from app.uniforms import frame_uniforms


def render_frame(prepared: PreparedScene, mode: str | None = None, size=None, *,
                 engine_name: str = "gl", samples: int = 0, camera=None,
                 analysis: bool = True) -> Frame:
    """One mode (None: the scene's own) of a prepared scene. analysis=False (GL only)
    renders just the 8-bit image, the cheaper path PNG output uses."""
    mode = mode or prepared.scene.render.mode
    if mode not in MODES:
        raise ShadelabError(f"unknown mode {mode!r}; use one of {', '.join(MODES)}")
    uniforms = frame_uniforms(prepared, camera, size)
    eng = engine(engine_name)
    if engine_name == "gl":
        frame = eng.render(prepared, uniforms, mode, samples=samples, analysis=analysis)
    else:
        frame = eng.render(prepared, uniforms, mode)
    frame.info["specular_model"] = for_mode(uniforms.specialisation, mode).specular_model
    return frame


def render_modes(path, modes: list[str | None], size, engine_name: str, samples: int,
                 analysis: bool = True, specular_models: list[str | None] = (None,)
                 ) -> tuple[PreparedScene, list[Frame]]:
    """Load PATH, prepare it and render each mode (None: the scene's own) with each specular
    model (None: the scene's own), models outermost. Analysis frames (float colour, depth,
    ids) are checked finite; analysis=False renders only GL's 8-bit image. `size`, where
    given, overrides the scene's."""
    cache = MeshCache()  # one command's meshes: loading and preparing share them
    scene = load(path, cache).with_render(size=size and tuple(size))
    frames = []
    for model in specular_models:
        prepared = prepare_scene(scene.with_render(specular_model=model), cache)
        frames += [render_frame(prepared, mode, engine_name=engine_name, samples=samples,
                                analysis=analysis) for mode in modes]
    for frame in frames:
        if frame.color is not None:
            assert_finite(frame)
    return prepared, frames
