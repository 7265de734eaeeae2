import pytest


@pytest.fixture
def gl_engine(egl_ctx):
    from app.gpu.engine import GLEngine

    engine = GLEngine(egl_ctx)
    yield engine
    engine.release()
