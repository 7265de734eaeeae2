"""Shared fixtures: the one EGL context (checked for GL errors around each test), paths."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.paths import SHARED_MESHES


@pytest.fixture(scope="session")
def _session_ctx():
    from app.errors import ShadelabError
    from app.gpu.offscreen import shared_context

    try:
        return shared_context()
    except ShadelabError as exc:
        pytest.skip(f"no OpenGL context through EGL: {exc}")


@pytest.fixture
def egl_ctx(_session_ctx):
    """The process-wide standalone context; a test must leave no GL error behind."""
    ctx = _session_ctx
    assert ctx.error == "GL_NO_ERROR", "a GL error was pending before the test"
    yield ctx
    assert ctx.error == "GL_NO_ERROR", "the test left a GL error"


@pytest.fixture(scope="session")
def shared_meshes() -> Path:
    if not SHARED_MESHES.is_dir():
        pytest.skip(f"{SHARED_MESHES} is absent (a fresh clone has no ../shared/meshes)")
    return SHARED_MESHES
