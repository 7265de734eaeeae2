"""The compiled preparation passes (prep.c): built once per machine with the system's C
compiler, kept in the user's cache, loaded with ctypes (docs/scale.md#compiled-passes).

Nothing here is required: without a compiler, with an unwritable cache, or with
SHADELAB_NATIVE=0, library() returns None and the NumPy code runs instead (the same numbers,
slower). The build is keyed by a hash of the source, the flags and the compiler's path, so an
edited prep.c or another compiler builds anew; it is written to a temporary name and renamed,
so processes that build at once (batch workers) never load half a file.
"""

from __future__ import annotations

import ctypes
import functools
import os
import shutil
import sys
from pathlib import Path

SOURCE = Path(__file__).with_name("prep.c")
# -ffp-contract=off: no fused multiply-add, so every product is rounded as NumPy rounds it;
# no -ffast-math and no -march: the same IEEE operations in the same order on any x86-64 (the
# AVX2 clone of a loop does them four at a time, prep.c: CLONED). -fno-trapping-math and
# -fno-math-errno let -O3 run branch-free loops and sqrt in vector registers: no exception
# flag or errno is ever read, and the values are the same.
FLAGS = ("-O3", "-std=c99", "-fPIC", "-shared", "-pthread", "-ffp-contract=off",
         "-fno-fast-math", "-fno-trapping-math", "-fno-math-errno")
BUILD_SECONDS = 120  # a compiler that takes longer is treated as absent
DISABLE = "SHADELAB_NATIVE"  # "0": never build or load it


def cache_dir() -> Path:
    """SHADELAB_CACHE_DIR, else $XDG_CACHE_HOME/shadelab, else ~/.cache/shadelab."""
    if os.environ.get("SHADELAB_CACHE_DIR"):
        return Path(os.environ["SHADELAB_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "shadelab"


def compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def library_path(cc: str) -> Path:
    import hashlib  # here: only a big mesh's first pass needs it

    key = hashlib.sha256(SOURCE.read_bytes())
    key.update(repr((FLAGS, cc, sys.platform)).encode())
    return cache_dir() / f"prep-{key.hexdigest()[:16]}.so"


@functools.cache
def library() -> ctypes.CDLL | None:
    """The loaded library, built first where it is not in the cache; None where it cannot be."""
    if os.environ.get(DISABLE, "1") == "0" or not sys.platform.startswith("linux"):
        return None
    cc = compiler()
    if cc is None:
        return None
    try:
        path = library_path(cc)
        if not path.is_file():
            _build(cc, path)
        return ctypes.CDLL(str(path))
    except OSError:
        return None  # no cache folder, a failed build, a file that does not load


def _build(cc: str, path: Path) -> None:
    """Compile prep.c to `path`; OSError where that fails. (subprocess and tempfile are
    imported here: a process that finds the library built never needs them.)"""
    import subprocess
    import tempfile

    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".prep-", suffix=".so")
    os.close(handle)
    try:
        try:
            subprocess.run([cc, *FLAGS, "-o", temporary, str(SOURCE), "-lm"], check=True,
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=BUILD_SECONDS)
        except subprocess.SubprocessError as exc:  # it failed or took too long
            raise OSError(f"{cc} could not build {SOURCE.name}: {exc}") from None
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
