"""Compiled preparation passes, optional: built on first use, NumPy where they cannot be."""

from app.native.kernels import Passes, loaded, passes, status

__all__ = ["Passes", "loaded", "passes", "status"]
