"""Atomic output files: write to a temporary file beside the target, then rename."""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from app.errors import ShadelabError

OUTPUT_KINDS = (".png", ".npz", ".npy")
# zlib level. A 1024² sphere: level 1 36 ms, 199 KiB; 6 74 ms, 117 KiB; 9 441 ms, 95 KiB.
PNG_COMPRESS_LEVEL = 1


def check_output_path(path: str | Path, kinds=OUTPUT_KINDS) -> Path:
    """Refuse an output we could not write, before any rendering work."""
    p = Path(path)
    if p.is_dir():
        raise ShadelabError("is a directory, not an output file", p)
    if p.suffix.lower() not in kinds:
        raise ShadelabError(f"unknown output type {p.suffix or '(none)'!r}; use "
                            f"{', '.join(kinds)}", p)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ShadelabError("output folder does not exist", parent)
    if not os.access(parent, os.W_OK):
        raise ShadelabError("output folder is not writable", parent)
    return p


def atomic_write(path: str | Path, write: Callable[[io.BufferedWriter], None]) -> Path:
    """Run write(file) on a temporary file in the same folder, then rename it into place.

    A failure leaves no partial file and never touches an existing file at `path`."""
    p = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    except OSError as exc:
        raise ShadelabError(f"cannot write: {exc.strerror}", p) from None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except OSError as exc:
        _remove(tmp)
        raise ShadelabError(f"cannot write: {exc.strerror}", p) from None
    except BaseException:
        _remove(tmp)
        raise
    return p


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def write_png(path, rgb8: np.ndarray, text: dict[str, str] | None = None) -> Path:
    """8-bit RGB (row 0 at the top) with tEXt metadata chunks."""
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for key, value in (text or {}).items():
        info.add_itxt(key, value) if not value.isascii() else info.add_text(key, value)
    image = Image.fromarray(np.ascontiguousarray(rgb8, np.uint8), "RGB")
    return atomic_write(path, lambda f: image.save(f, format="PNG", pnginfo=info,
                                                   compress_level=PNG_COMPRESS_LEVEL))


def write_npz(path, **arrays: np.ndarray) -> Path:
    return atomic_write(path, lambda f: np.savez(f, **arrays))


def write_npy(path, array: np.ndarray) -> Path:
    return atomic_write(path, lambda f: np.save(f, array))
