"""Atomic output files: write to a temporary file beside the target, then rename.

Temporaries are named ``.NAME.shadelab-PID-XXXXXXXX.tmp`` (docs/limits.md#output-files). One
is removed when its write fails or the process is interrupted (SIGINT, or SIGTERM, which the
command line turns into an exception); one left by a killed process (SIGKILL, power loss)
is removed by a later write to the same folder once it is STALE_SECONDS old and its process
is gone. A new file gets the permissions the umask allows (0666 & ~umask, as any program's
new files); a replaced file keeps its mode, so a private 0600 file stays private.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import stat
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from app.errors import ShadelabError
from app.paths import os_error_text, shortened

OUTPUT_KINDS = (".png", ".npz", ".npy")
# zlib level. A 1024² sphere: level 1 36 ms, 199 KiB; 6 74 ms, 117 KiB; 9 441 ms, 95 KiB.
PNG_COMPRESS_LEVEL = 1
TEMP_MARK = ".shadelab-"
STALE_SECONDS = 300.0  # a temporary this old, whose process is gone, was left by a kill
NAME_MAX = 255  # bytes per file name on Linux file systems (pathconf where it answers)
_TEMP_NAME = re.compile(r"^\..*\.shadelab-(\d+)-[0-9a-f]{8}\.tmp$", re.DOTALL)


def check_output_path(path: str | Path, kinds=OUTPUT_KINDS) -> Path:
    """Refuse an output we could not write, before any rendering work."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if "\0" in str(p):
        raise ShadelabError("the path contains a NUL character, which no file name can hold",
                            str(p).replace("\0", "\\0"))
    check_name_length(p)
    try:
        if stat.S_ISDIR(os.stat(p).st_mode):
            raise ShadelabError("is a directory, not an output file", p)
    except FileNotFoundError:
        pass
    except OSError as exc:
        raise ShadelabError(f"cannot write: {os_error_text(exc)}", p) from None
    if p.suffix.lower() not in kinds:
        raise ShadelabError(f"unknown output type {p.suffix or '(none)'!r}; use "
                            f"{', '.join(kinds)}", p)
    try:
        parent_is_dir = stat.S_ISDIR(os.stat(parent).st_mode)
    except FileNotFoundError:
        parent_is_dir = False
    except OSError as exc:
        raise ShadelabError(f"cannot write to this folder: {os_error_text(exc)}",
                            parent) from None
    if not parent_is_dir:
        raise ShadelabError("output folder does not exist", parent)
    if not os.access(parent, os.W_OK):
        raise ShadelabError("output folder is not writable", parent)
    return p


def check_name_length(path: Path) -> None:
    """Refuse a file or folder name longer than the file system allows (ENAMETOOLONG)."""
    limit = _name_max(path.parent if str(path.parent) else Path("."))
    size = len(os.fsencode(path.name))
    if size > limit:
        raise ShadelabError(f"the name is too long for the file system ({size} bytes; at "
                            f"most {limit})", shortened(path))


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return NAME_MAX


def temporary_name(final: Path) -> str:
    """`.NAME.shadelab-PID-XXXXXXXX.tmp`, NAME cut so the whole stays within NAME_MAX bytes."""
    # os.urandom is what secrets.token_hex reads, without the hashlib and random it imports
    tail = f"{TEMP_MARK}{os.getpid()}-{os.urandom(4).hex()}.tmp"
    room = _name_max(final.parent if str(final.parent) else Path(".")) - len(tail) - 2
    name = os.fsencode(final.name)[:max(room, 1)].decode("utf-8", "ignore") or "out"
    return f".{name}.{tail}"


def remove_stale_temporaries(folder: Path, now: float | None = None) -> list[Path]:
    """Remove this program's temporaries in `folder` (files or folders) older than
    STALE_SECONDS whose process no longer exists; returns what was removed."""
    now = time.time() if now is None else now
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _TEMP_NAME.match(entry.name)
        if match is None:
            continue
        try:
            age = now - entry.stat(follow_symlinks=False).st_mtime
            if age < STALE_SECONDS or _process_exists(int(match.group(1))):
                continue
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            continue  # another process removed it first, or it is not ours to remove
    return removed


def _process_exists(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # someone else's live process (or no way to tell): leave it
    return True


def current_umask() -> int:
    """The process umask, read without changing it (Linux reports it in /proc)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: read it by setting it, and put it back at once
    os.umask(mask)
    return mask


def output_mode(path: Path) -> int:
    """An existing file's permission bits (kept when it is replaced), else 0666 & ~umask."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode) & 0o777  # (never set-id bits)
    except OSError:
        return 0o666 & ~current_umask()


def atomic_write(path: str | Path, write: Callable[[io.BufferedWriter], None]) -> Path:
    """Run write(file) on a temporary file in the same folder, then rename it into place.

    A failure leaves no partial file and never touches an existing file at `path`."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    check_name_length(p)
    remove_stale_temporaries(folder)
    tmp = folder / temporary_name(p)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                     0o600)
    except OSError as exc:
        raise ShadelabError(f"cannot write: {os_error_text(exc)}", p) from None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, output_mode(p))
        os.replace(tmp, p)
    except OSError as exc:
        _remove(tmp)
        raise ShadelabError(f"cannot write: {os_error_text(exc)}", p) from None
    except BaseException:  # a failed writer, Ctrl-C, SIGTERM (raised by the CLI's handler)
        _remove(tmp)
        raise
    return p


def staging_folder(final: str | Path, what: str = "folder") -> Path:
    """A new, empty temporary sibling of `final` to write a folder's files into; publish it
    with publish_folder, or discard_folder it. Refuses a `final` that is a file."""
    final = Path(final)
    check_name_length(final)
    try:
        if final.exists() and not final.is_dir():
            raise ShadelabError("exists and is not a folder", final)
        parent = final.parent if str(final.parent) else Path(".")
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(parent)
        staging = parent / temporary_name(final)
        staging.mkdir(mode=0o700)
    except OSError as exc:
        raise ShadelabError(f"cannot create the {what}: {os_error_text(exc)}", final) from None
    return staging


def publish_folder(staging: Path, final: str | Path) -> Path:
    """Give the finished folder its name: one rename when `final` is absent or empty; into an
    existing folder, file by file (each a rename, which needs no space: a full disk cannot
    leave a half-written report). Other files already in `final` are kept."""
    final = Path(final)
    try:
        os.chmod(staging, 0o777 & ~current_umask())
        try:
            os.rename(staging, final)  # atomic; replaces an empty folder too
            return final
        except OSError as exc:
            if not final.is_dir():
                raise
            del exc  # a non-empty folder: move the files in
        for entry in sorted(os.listdir(staging)):
            os.replace(staging / entry, final / entry)
        os.rmdir(staging)
    except OSError as exc:
        raise ShadelabError(f"cannot move the finished files into place: "
                            f"{os_error_text(exc)}", final) from None
    return final


def discard_folder(staging: Path) -> None:
    """Remove an unpublished staging folder (a failed or interrupted run); none is no-op."""
    shutil.rmtree(staging, ignore_errors=True)


def _remove(path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def write_png(path, rgb8: np.ndarray, text: dict[str, str] | None = None) -> Path:
    """8-bit RGB (row 0 at the top) with tEXt metadata chunks."""
    return atomic_write(path, lambda f: _save_png(f, rgb8, text))


def png_bytes(rgb8: np.ndarray, text: dict[str, str] | None = None) -> bytes:
    """The PNG write_png writes, as bytes (a notebook's _repr_png_)."""
    buffer = io.BytesIO()
    _save_png(buffer, rgb8, text)
    return buffer.getvalue()


def _save_png(f, rgb8: np.ndarray, text: dict[str, str] | None) -> None:
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for key, value in (text or {}).items():
        info.add_itxt(key, value) if not value.isascii() else info.add_text(key, value)
    image = Image.fromarray(np.ascontiguousarray(rgb8, np.uint8), "RGB")
    image.save(f, format="PNG", pnginfo=info, compress_level=PNG_COMPRESS_LEVEL)


def write_npz(path, **arrays: np.ndarray) -> Path:
    return atomic_write(path, lambda f: np.savez(f, **arrays))


def write_npy(path, array: np.ndarray) -> Path:
    return atomic_write(path, lambda f: np.save(f, array))
