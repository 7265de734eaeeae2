"""Where the bundled shaders and assets are, in a source checkout and in an installed wheel."""

from __future__ import annotations

from functools import cache
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


@cache
def _resource(name: str) -> Path:
    # The wheel carries shaders/ and assets/ inside the package (pyproject force-include);
    # a source checkout or an editable install has them beside the package.
    for candidate in (_PACKAGE / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"shadelab installation is missing its {name}/ folder")


def shader_dir() -> Path:
    return _resource("shaders")


def assets_dir() -> Path:
    return _resource("assets")


def scenes_dir() -> Path:
    return assets_dir() / "scenes"


def default_scene_path() -> Path:
    return scenes_dir() / "default.toml"
