"""Viewer screenshots: a PNG with ``shadelab render``'s text chunks, under a new name each time.

The file is written completely under a temporary name and then hard-linked to its final
name; a link never replaces an existing file, so two viewers sharing a folder (or a name
that appears between the check and the write) can never overwrite a screenshot.
"""

from __future__ import annotations

import errno
import os
import time
from pathlib import Path

import numpy as np

from app.errors import ShadelabError
from app.io import temporary_name, write_png

MAX_TRIES = 1000  # names tried per screenshot before giving up
_NO_HARD_LINKS = {errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.ENOSYS, errno.EXDEV}


def _safe(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_" else "-" for c in text)
    return keep.strip("-")[:40] or "scene"


def screenshot_stem(scene_name: str, mode: str, number: int) -> str:
    """`<scene>-<mode>-<YYYYmmdd-HHMMSS>-<n>`: sorts by time, says what it shows."""
    return f"{_safe(scene_name)}-{_safe(mode)}-{time.strftime('%Y%m%d-%H%M%S')}-{number:03d}"


def save_new_png(folder: str | Path, stem: str, rgb8: np.ndarray,
                 text: dict[str, str]) -> Path:
    """Write rgb8 (row 0 at the top) to folder/stem.png, or stem-2.png, ... if taken.

    The folder is created if missing. Raises ShadelabError (folder not writable, disk full)
    with no partial file left behind."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ShadelabError(f"cannot create the screenshot folder: {exc.strerror}",
                            folder) from None
    # named as app/io.py names temporaries, so a later write removes it if a kill leaves it
    staging = folder / temporary_name(folder / f"{stem}.png")
    write_png(staging, rgb8, text)  # atomic itself; raises ShadelabError on failure
    try:
        for attempt in range(1, MAX_TRIES + 1):
            final = folder / (f"{stem}.png" if attempt == 1 else f"{stem}-{attempt}.png")
            try:
                _link_exclusive(staging, final)
                return final
            except FileExistsError:
                continue
            except OSError as exc:
                raise ShadelabError(f"cannot write: {exc.strerror}", final) from None
        raise ShadelabError(f"no free name after {MAX_TRIES} tries", folder / stem)
    finally:
        try:
            staging.unlink()
        except OSError:
            pass


def _link_exclusive(staging: Path, final: Path) -> None:
    """Give the finished file its final name, failing with FileExistsError if taken."""
    try:
        os.link(staging, final)
    except OSError as exc:
        if exc.errno not in _NO_HARD_LINKS:
            raise
        # A file system without hard links: an exclusive create, then the bytes.
        data = staging.read_bytes()
        fd = os.open(final, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # & ~umask
        with os.fdopen(fd, "wb") as f:
            f.write(data)
