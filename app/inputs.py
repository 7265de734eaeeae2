"""Reading an input file a user named: a regular file, within the size limit, read bounded.

Every file shadelab reads on a user's behalf (mesh files, scene files, a glTF's buffers, an
OBJ's material library) comes through `read_input` (or `input_view`, its form for the mesh
readers that copy what they keep: a big file is mapped, not copied, app/mapped_file.py), which

- expands ``~`` and follows symbolic links; a loop is reported as a loop;
- refuses anything that is not a regular file once the links are followed (a directory, a
  named pipe, which would block forever, a character or block device such as /dev/zero,
  which never ends, a socket), before opening it;
- refuses a file larger than the input limit, from its size, before reading a byte;
- opens it non-blocking and checks the opened file again (a pipe swapped in after the check
  cannot block), then reads at most the limit (a file that grows while read is refused).

The limit (docs/limits.md#input-files) is DEFAULT_MAX_INPUT_MB megabytes, or the
SHADELAB_MAX_INPUT_MB environment variable, or the ``--max-input-mb`` flag of the commands
that read files (which sets that variable for the command's duration).
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
from pathlib import Path

from app.errors import ShadelabError
from app.limits import DEFAULT_MAX_INPUT_MB
from app.mapped_file import leased_mapping, let_go
from app.paths import os_error_text, shortened, user_path

MAX_INPUT_ENV = "SHADELAB_MAX_INPUT_MB"
MB = 1 << 20
MAP_MIN_BYTES = 8 * MB  # input_view maps files from this size: below it the copy is cheap
OUT_OF_MEMORY = "is too large to load (out of memory)"
NUL_IN_PATH = "the path contains a NUL character, which no file name can hold"
_NOT_REGULAR = (
    (stat.S_ISDIR, "is a directory, not a {what}"),
    (stat.S_ISFIFO, "is a named pipe (FIFO), not a regular file: shadelab reads only files"),
    (stat.S_ISCHR, "is a character device, not a regular file: shadelab reads only files"),
    (stat.S_ISBLK, "is a block device, not a regular file: shadelab reads only files"),
    (stat.S_ISSOCK, "is a socket, not a regular file: shadelab reads only files"),
)


def input_limit() -> int:
    """The input limit in bytes: SHADELAB_MAX_INPUT_MB (a positive number) or the default."""
    text = os.environ.get(MAX_INPUT_ENV, "").strip()
    if not text:
        return DEFAULT_MAX_INPUT_MB * MB
    return int(parse_megabytes(text, MAX_INPUT_ENV) * MB)


def parse_megabytes(text: str, where: str | None) -> float:
    """A positive, finite number of megabytes, or a ShadelabError naming `where`."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < 1e9:  # (NaN fails too)
        raise ShadelabError(f"must be a positive number of megabytes, got {text!r}", where)
    return value


@contextlib.contextmanager
def input_limit_override(megabytes: float | None):
    """Set the input limit for a block (the CLI's --max-input-mb); None leaves it alone. An
    environment variable, so worker processes a command starts inherit it."""
    if megabytes is None:
        yield
        return
    saved = os.environ.get(MAX_INPUT_ENV)
    os.environ[MAX_INPUT_ENV] = repr(float(megabytes))
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop(MAX_INPUT_ENV, None)
        else:
            os.environ[MAX_INPUT_ENV] = saved


@contextlib.contextmanager
def out_of_memory_names(spec):
    """A MemoryError anywhere in the block (reading, parsing, preparing) becomes the one-line
    error naming the file: `FILE: is too large to load (out of memory)`."""
    try:
        yield
    except MemoryError:
        raise ShadelabError(OUT_OF_MEMORY, spec) from None


def describe_size(size: int) -> str:
    return f"{size / MB:.1f} MB" if size >= MB / 10 else f"{size} bytes"


def regular_file(spec: str | os.PathLike, what: str = "file") -> tuple[Path, os.stat_result]:
    """The path (``~`` expanded) and its stat, after following symbolic links; a ShadelabError
    naming `spec` for anything that is not a regular file or cannot be examined."""
    path = user_path(spec)
    try:
        info = os.stat(path)
    except OSError as exc:
        named = shortened(spec) if exc.errno == errno.ENAMETOOLONG else spec
        raise ShadelabError(_missing_text(path, exc), named) from None
    except ValueError:  # "embedded null byte"
        raise ShadelabError(NUL_IN_PATH, spec) from None
    _refuse_not_regular(info, what, spec, path)
    return path, info


def read_input(spec: str | os.PathLike, what: str = "file", limit: int | None = None) -> bytes:
    """The bytes of the regular file `spec` (see the module docstring); `what` names it in
    messages ("mesh file"); `limit` in bytes defaults to input_limit()."""
    with _opened(spec, what, limit) as (fd, size, limit):
        return _read_opened(fd, size, limit, spec)


class StillViewed(Exception):
    """What an input_view block kept still views the mapping (a copy was due)."""


@contextlib.contextmanager
def input_view(spec: str | os.PathLike, what: str = "file", limit: int | None = None):
    """read_input's checks, then the file's bytes for the block: a read-only mapping of them
    for a regular file of MAP_MIN_BYTES or more where a read lease is granted
    (app/mapped_file.py), else read_input's bytes. Either supports len, slicing (to bytes),
    find, struct.unpack_from and np.frombuffer, and is valid inside the block only: whatever
    the block keeps must be copied out. Raises StillViewed after a block that kept a view of
    the mapping (the caller reads the file again with read_input)."""
    with _opened(spec, what, limit) as (fd, size, limit):
        mapping = leased_mapping(fd, size) if size >= MAP_MIN_BYTES else None
        if mapping is None:
            yield _read_opened(fd, size, limit, spec)
            return
        try:
            yield mapping
        except BaseException as error:
            _forget_locals(error)  # the failed parse's views of the mapping: unmapped now
            let_go(fd, mapping)
            raise
        if not let_go(fd, mapping):
            raise StillViewed(spec)


def _forget_locals(error: BaseException) -> None:
    """Clear the local variables of the finished frames an error (and the errors it was
    raised from) passed through: nothing reads them again, and they hold its views."""
    import traceback  # here: only a failed read of a mapped file needs it

    seen = set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        traceback.clear_frames(error.__traceback__)
        error = error.__context__


@contextlib.contextmanager
def _opened(spec, what: str, limit: int | None):
    """(fd, size, limit) of the regular file `spec`, opened read-only and checked again once
    open (what was opened, not what the name pointed to a moment ago); closed after."""
    limit = input_limit() if limit is None else int(limit)
    path, info = regular_file(spec, what)
    _refuse_large(info.st_size, limit, spec)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ShadelabError(f"cannot be read ({os_error_text(exc)})", spec) from None
    try:
        try:
            opened = os.fstat(fd)
        except OSError as exc:
            raise ShadelabError(f"cannot be read ({os_error_text(exc)})", spec) from None
        _refuse_not_regular(opened, what, spec, path)
        _refuse_large(opened.st_size, limit, spec)
        yield fd, opened.st_size, limit
    finally:
        os.close(fd)


def _read_opened(fd: int, size: int, limit: int, spec) -> bytes:
    try:
        with open(fd, "rb", buffering=0, closefd=False) as stream:
            return _bounded_read(stream, size, limit, spec)
    except MemoryError:
        raise ShadelabError(OUT_OF_MEMORY, spec) from None
    except OSError as exc:
        raise ShadelabError(f"cannot be read ({os_error_text(exc)})", spec) from None


def _missing_text(path: Path, exc: OSError) -> str:
    if exc.errno == errno.ENOENT and os.path.islink(path):
        return f"is a symbolic link to {os.readlink(path)!r}, which does not exist"
    if exc.errno in (errno.ENOENT, errno.ELOOP):
        return os_error_text(exc)
    return f"cannot be read ({os_error_text(exc)})"


def _refuse_not_regular(info: os.stat_result, what: str, spec, path: Path) -> None:
    if stat.S_ISREG(info.st_mode):
        return
    text = next((text for test, text in _NOT_REGULAR if test(info.st_mode)),
                "is not a regular file: shadelab reads only files")
    if os.path.islink(path):  # name what the link leads to: "x.obj ... (/dev/zero)"
        text = text.replace(", not", f" ({os.path.realpath(path)}), not", 1)
    raise ShadelabError(text.format(what=what), spec)


def _refuse_large(size: int, limit: int, spec) -> None:
    if size > limit:
        raise ShadelabError(f"is {describe_size(size)}, over the input limit of "
                            f"{describe_size(limit)} (raise it with --max-input-mb or "
                            f"{MAX_INPUT_ENV})", spec)


def _bounded_read(stream, expected: int, limit: int, spec) -> bytes:
    """Read to the end, at most `limit` bytes. The first read asks for the stated size plus
    one byte: one allocation of the file's size, and the common case is then one more read
    that finds the end. /proc files state 0 and are read in chunks up to the limit."""
    chunks = [stream.read(min(expected, limit) + 1) or b""]
    total = len(chunks[0])
    while True:
        if total > limit:
            raise ShadelabError(f"grew past the input limit of {describe_size(limit)} while "
                                "being read", spec)
        chunk = stream.read(min(limit + 1 - total, 1 << 24))
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)
