"""Files a mesh file refers to (an OBJ's .mtl libraries), read with the same care as the
mesh file itself: a regular file (symlinks resolved), of bounded size, read once."""

from __future__ import annotations

import stat
from pathlib import Path

from app.errors import ShadelabError

MAX_COMPANION_BYTES = 256 << 20


def companion_bytes(path: Path) -> bytes:
    """The bytes of a companion file; a ShadelabError naming it if it cannot be read."""
    spec = str(path)
    try:
        info = path.resolve(strict=True).stat()
    except (OSError, RuntimeError) as exc:
        raise ShadelabError(f"cannot be read ({getattr(exc, 'strerror', None) or exc})",
                            spec) from None
    if not stat.S_ISREG(info.st_mode):
        raise ShadelabError("is not a regular file", spec)
    if info.st_size > MAX_COMPANION_BYTES:
        raise ShadelabError(f"is {info.st_size} bytes, more than the "
                            f"{MAX_COMPANION_BYTES >> 20} MiB a companion file may have", spec)
    try:
        with open(path, "rb") as handle:
            return handle.read(MAX_COMPANION_BYTES + 1)[:MAX_COMPANION_BYTES]
    except OSError as exc:
        raise ShadelabError(f"cannot be read ({exc.strerror or exc})", spec) from None
