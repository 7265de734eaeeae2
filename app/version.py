"""shadelab's version, from one place: the package metadata that pyproject.toml's
`version` becomes when shadelab is installed (a source checkout run without installing
reads pyproject.toml itself)."""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path

_PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def _version() -> str:
    try:
        return metadata.version("shadelab")
    except metadata.PackageNotFoundError:
        try:
            return tomllib.loads(_PYPROJECT.read_text(encoding="utf-8"))["project"]["version"]
        except (OSError, KeyError, tomllib.TOMLDecodeError):
            return "unknown"


__version__ = _version()
