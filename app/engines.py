"""The render engines by name, each created once per process: "gl" (OpenGL through EGL,
headless) and "numpy" (the reference renderer). Shared by every front end."""

from __future__ import annotations

from app.errors import ShadelabError

ENGINE_NAMES = ("gl", "numpy")

_ENGINES: dict[str, object] = {}


def engine(name: str = "gl"):
    """The engine called `name`, created on first use (the GL one opens the EGL context)."""
    if name not in _ENGINES:
        if name == "gl":
            from app.gpu.engine import GLEngine
            _ENGINES[name] = GLEngine()
        elif name == "numpy":
            from app.reference.render import ReferenceEngine
            _ENGINES[name] = ReferenceEngine()
        else:
            raise ShadelabError(f"unknown engine {name!r}; use {' or '.join(ENGINE_NAMES)}")
    return _ENGINES[name]
