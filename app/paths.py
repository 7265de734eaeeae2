"""Paths a user typed: ``~`` expanded without surprises, and what an OSError on a path means.

Both input files (app/inputs.py) and outputs (app/io.py) report a failed system call on a
path through `os_error_text`, so "name too long" or "symbolic link loop" reads the same for
a mesh, a scene, ``-o`` and ``--out``.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from app.errors import ShadelabError

_WORDS = {
    errno.ENOENT: "no such file",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.ELOOP: "is a symbolic link loop (or more than 40 links deep)",
    errno.ENAMETOOLONG: "the name is too long for the file system",
    errno.ENOTDIR: "a part of the path is not a folder",
    errno.EISDIR: "is a directory",
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "disk quota exceeded",
    errno.EROFS: "the file system is read-only",
    errno.EIO: "input/output error",
    errno.EFBIG: "the file is too large for the file system",
    errno.EMFILE: "too many open files",
    errno.ENXIO: "no such device",
    errno.ENODEV: "no such device",
}


def os_error_text(exc: OSError) -> str:
    """What a failed system call on a path means, in words (no errno numbers, no path)."""
    return _WORDS.get(exc.errno, exc.strerror or type(exc).__name__)


def shortened(path: str | os.PathLike) -> str:
    """A path whose last name is too long to read in a one-line message, shortened
    ('aaaa…aaaa.png'); other paths unchanged."""
    path = Path(path)
    name = path.name
    if len(name) <= 60:
        return str(path)
    return str(path.parent / f"{name[:24]}…{name[-24:]}")


def user_path(spec: str | os.PathLike) -> Path:
    """`spec` with a leading ``~`` or ``~user`` expanded; an unknown user is bad input (pathlib
    raises RuntimeError for it, which would otherwise end as an internal error)."""
    path = Path(spec)
    if not str(spec).startswith("~"):
        return path
    try:
        return path.expanduser()
    except (RuntimeError, KeyError):
        user = str(spec)[1:].split("/", 1)[0]
        what = f"no user named {user!r}" if user else "no home directory is known"
        raise ShadelabError(f"cannot expand '~{user}': {what}", spec) from None


def resolved(spec: str | os.PathLike) -> Path:
    """An absolute path with ``~`` expanded and symbolic links followed as far as they go.

    Never raises for a loop or a missing file (the reader reports those, naming the file);
    pathlib's resolve() raises RuntimeError on a loop in Python 3.11."""
    return Path(os.path.realpath(user_path(spec)))
