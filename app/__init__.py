"""shadelab: flat, Gouraud and Phong shading, shown, measured and verified.

The public Python API (documented in the README) is re-exported lazily so that
``import app`` stays cheap and pulls in no GL, window or plotting module.
"""

from __future__ import annotations

_API = {
    "__version__": "app.version",
    "load": "app.api",
    "render": "app.api",
    "show": "app.api",
    "load_scene": "app.scene_file",
    "ShadelabError": "app.errors",
    "MODES": "app.shading",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'app' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
