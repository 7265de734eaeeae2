"""The Python API as the README documents it, and the headless context's failure message."""

from __future__ import annotations

import numpy as np
import pytest

import app
from app.errors import ShadelabError


def test_the_readme_api_example(egl_ctx):
    scene = app.load("builtin:torus?sections=24")
    frame = app.render(scene, mode="gouraud", size=(64, 48))
    assert frame.color.shape == (48, 64, 3) and frame.color.dtype == np.float32
    assert frame.depth.shape == (48, 64) and frame.face.dtype == np.int32
    assert frame.color8.dtype == np.uint8 and np.isfinite(frame.color).all()
    assert ((frame.face >= 0) == (frame.depth < 1)).all()
    reference = app.render(scene, mode="gouraud", size=(64, 48), engine_name="numpy")
    np.testing.assert_array_equal(reference.face, frame.face)
    assert np.abs(reference.color8.astype(int) - frame.color8).max() <= 1


def test_an_unknown_mode_or_engine_is_a_clean_error(egl_ctx):
    scene = app.load("builtin:cube")
    with pytest.raises(ShadelabError, match="unknown mode"):
        app.render(scene, mode="sepia")
    with pytest.raises(ShadelabError, match="unknown engine"):
        app.render(scene, engine_name="vulkan")


def test_no_egl_context_names_what_to_install(monkeypatch):
    import moderngl

    from app.gpu import offscreen

    def refuse(**kwargs):
        raise Exception("eglGetDisplay failed")  # what glcontext raises, a plain Exception

    monkeypatch.setattr(moderngl, "create_standalone_context", refuse)
    with pytest.raises(ShadelabError) as info:
        offscreen.create_context()
    message = str(info.value)
    assert "eglGetDisplay failed" in message and "libegl1" in message
    assert "--engine numpy" in message


def test_import_app_is_cheap_and_lazy():
    from tests.cli_util import loaded_from, modules_loaded_by

    modules = modules_loaded_by("import app")
    assert "app" in modules
    assert not loaded_from(modules, "numpy", "moderngl", "trimesh", "PIL", "matplotlib")
