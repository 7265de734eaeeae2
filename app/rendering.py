"""Rendering a scene's modes through a named engine: what the API, `shadelab render` and
the demo's triptych share."""

from __future__ import annotations

from app.engines import engine
from app.frame import Frame, assert_finite
from app.loading import load
from app.prepared import MeshCache, PreparedScene, prepare_scene, without_arrays
from app.render_options import check_reference_size, check_request
from app.shading import CLASSIC, SPECULAR_MODELS, for_mode
from app.uniforms import frame_uniforms


def render_frame(prepared: PreparedScene, mode: str | None = None, size=None, *,
                 engine_name: str = "gl", samples: int = 0, camera=None,
                 analysis: bool = True) -> Frame:
    """One mode (None: the scene's own) of a prepared scene. analysis=False (GL only)
    renders just the 8-bit image, the cheaper path PNG output uses. The request is checked
    as the command line checks it (app/render_options.py), with the same words."""
    size, samples = check_request(mode, size, samples, engine_name, camera)
    mode = mode or prepared.scene.render.mode
    uniforms = frame_uniforms(prepared, camera, size)
    eng = engine(engine_name)
    if engine_name == "gl":
        frame = eng.render(prepared, uniforms, mode, samples=samples, analysis=analysis)
    else:
        check_reference_size(uniforms.size)
        frame = eng.render(prepared, uniforms, mode)
    frame.info["specular_model"] = for_mode(uniforms.specialisation, mode).specular_model
    return frame


def requested_panels(mode: str | None, specular_model: str | None
                     ) -> tuple[list[str | None], list[str | None]]:
    """(modes, specular models) a command asks for: "all" is every classic method or every
    model; None is the scene's own."""
    modes = list(CLASSIC) if mode == "all" else [mode]
    models = list(SPECULAR_MODELS) if specular_model == "all" else [specular_model]
    return modes, models


def render_modes(path, modes: list[str | None], size, engine_name: str, samples: int,
                 analysis: bool = True, specular_models: list[str | None] = (None,),
                 keep_meshes: bool = True) -> tuple[PreparedScene, list[Frame]]:
    """Load PATH, prepare it and render each mode (None: the scene's own) with each specular
    model (None: the scene's own), models outermost. Analysis frames (float colour, depth,
    ids) are checked finite; analysis=False renders only GL's 8-bit image. `size`, where
    given, overrides the scene's. keep_meshes=False (a caller that only writes the frames):
    with the GL engine, everything the frames draw is uploaded first and the meshes' arrays
    let go before the first draw, so that the driver's drawing reuses their memory; the
    scene returned then has the meshes' counts and flags, not their arrays."""
    cache = MeshCache()  # one command's meshes: loading and preparing share them
    scene = load(path, cache).with_render(size=size and tuple(size))
    scenes = [prepare_scene(scene.with_render(specular_model=model), cache)
              for model in specular_models]
    cache.let_sources_go()  # everything drawn is prepared: the file's arrays are not needed
    if not keep_meshes and engine_name == "gl":
        gl = engine(engine_name)
        for prepared in scenes:
            for mode in modes:
                check_request(mode, None, samples, engine_name, None)  # as render_frame will
                gl.upload(prepared, mode or prepared.scene.render.mode)
        cache.let_prepared_go()
        scenes = without_arrays(scenes)
    frames = []
    for prepared in scenes:
        frames += [render_frame(prepared, mode, engine_name=engine_name, samples=samples,
                                analysis=analysis) for mode in modes]
    for frame in frames:
        if frame.color is not None:
            assert_finite(frame)
    return prepared, frames
