"""The one error type a user sees: the CLI prints it as ``shadelab: error: …`` and exits 2."""

from __future__ import annotations

from pathlib import Path


class ShadelabError(Exception):
    """Bad input or an environment problem, described in one line for the user."""

    def __init__(self, message: str, path: str | Path | None = None):
        self.path = None if path is None else str(path)
        self.detail = message
        super().__init__(f"{self.path}: {message}" if self.path else message)


class ShaderError(ShadelabError):
    """A GLSL compile or link error, with the shader file and line the driver blamed."""
