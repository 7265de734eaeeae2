import pytest


@pytest.fixture(scope="module")
def bench_engine(_session_ctx):
    """One GLEngine per module (the tessellation sweep renders many frames); no GL error may
    be left behind."""
    from app.gpu.engine import GLEngine

    assert _session_ctx.error == "GL_NO_ERROR"
    engine = GLEngine(_session_ctx)
    yield engine
    engine.release()
    assert _session_ctx.error == "GL_NO_ERROR"
