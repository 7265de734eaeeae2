"""A big input file's bytes without a copy: the file mapped read-only, under a read lease.

Reading a file copies it into fresh memory, and on a virtual machine the first touch of fresh
pages is the larger part of that cost (a 100 MB PLY: about 80 ms to read, 10 ms to map). A
bare mapping is not safe, though: if the file is truncated while mapped, the next read of a
page it lost kills the process with SIGBUS, which no Python code can catch. So a file is
mapped only under a read lease (fcntl F_SETLEASE, Linux), which

- the kernel grants only while no one has the file open for writing (nor mapped writable);
- makes anyone who then opens it for writing, or truncates it, wait until the lease is let
  go: for the parse of the mapping, well under a second per 100 MB of a binary body. The
  kernel breaks a lease that is held longer than /proc/sys/fs/lease-break-time (45 s by
  default), so files are mapped only where that is at least MIN_BREAK_SECONDS.

The lease's break notice is a signal: SIGURG here, which is ignored by default (SIGIO, the
usual one, would end the process), so no handler is needed and any thread may map. Renaming
or deleting the file does not touch the mapping (it keeps the old file).

The caller copies what it keeps out of the mapping before it is let go (app/inputs.py checks
that nothing still views it). Where a lease is not granted (the file open for writing, another
user's file without CAP_LEASE, a filesystem without leases, SIGURG handled by someone) the
caller reads the file instead.
"""

from __future__ import annotations

import mmap
import os
import signal

MIN_BREAK_SECONDS = 10
_BREAK_TIME = "/proc/sys/fs/lease-break-time"


def leased_mapping(fd: int, size: int) -> mmap.mmap | None:
    """A read-only mapping of the first `size` bytes of `fd` (opened read-only, a regular
    file of that size), with a read lease taken on `fd`; None where either is not
    to be had (nothing is left held then). let_go(fd, mapping) ends both."""
    if not _leases_usable():
        return None
    import fcntl  # POSIX only: imported where a lease is taken (the module loads anywhere)

    try:
        fcntl.fcntl(fd, fcntl.F_SETSIG, signal.SIGURG)
        fcntl.fcntl(fd, fcntl.F_SETLEASE, fcntl.F_RDLCK)
    except OSError:  # EAGAIN: open for writing; EACCES: not ours; EINVAL: no leases here
        return None
    try:
        if os.fstat(fd).st_size != size:  # changed before the lease: read it instead
            raise OSError("the file changed")
        return mmap.mmap(fd, size, prot=mmap.PROT_READ,
                         flags=mmap.MAP_SHARED | getattr(mmap, "MAP_POPULATE", 0))
    except (OSError, ValueError):
        _unlease(fd)
        return None


def let_go(fd: int, mapping: mmap.mmap) -> bool:
    """Unmap and end the lease; False (the lease ended all the same) where something still
    views the mapping, which then stays mapped until that view is gone."""
    try:
        mapping.close()
        closed = True
    except BufferError:
        closed = False
    _unlease(fd)
    return closed


def _unlease(fd: int) -> None:
    import fcntl

    try:
        fcntl.fcntl(fd, fcntl.F_SETLEASE, fcntl.F_UNLCK)
    except OSError:
        pass  # closing the file ends it too


def _leases_usable() -> bool:
    if not hasattr(signal, "SIGURG") or not os.path.exists(_BREAK_TIME):  # not Linux
        return False
    if signal.getsignal(signal.SIGURG) is not signal.SIG_DFL:
        return False  # someone handles SIGURG: a lease's break notice would reach them
    try:
        with open(_BREAK_TIME, "rb") as stream:
            return int(stream.read(32)) >= MIN_BREAK_SECONDS
    except (OSError, ValueError):
        return False
