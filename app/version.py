"""shadelab's version, from one place: pyproject.toml's `version`. A source checkout (installed
editable or not at all) reads the pyproject.toml beside the package; an installed wheel, which
has none, reads the package metadata that `version` became.

The checkout's file comes first because importlib.metadata costs every PNG-writing process
~40 ms of imports (email, zipfile, csv) where tomllib, which scene files need anyway, costs 5.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

_PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def _version() -> str:
    declared = _checkout_version()
    if declared is not None:
        return declared
    from importlib import metadata

    try:
        return metadata.version("shadelab")
    except metadata.PackageNotFoundError:
        return "unknown"


def _checkout_version() -> str | None:
    """The version pyproject.toml beside the package declares, if it is shadelab's."""
    try:
        project = tomllib.loads(_PYPROJECT.read_text(encoding="utf-8"))["project"]
    except (OSError, KeyError, TypeError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None
    if not isinstance(project, dict) or project.get("name") != "shadelab":
        return None
    version = project.get("version")
    return version if isinstance(version, str) else None


__version__ = _version()
