"""Freed memory kept for reuse by the rest of a capture (glibc only).

A capture of a big mesh allocates and frees a series of arrays of tens to hundreds of MB: the
file's bytes, sort keys, edge buckets, sums, then the driver's copies of the buffers. glibc
serves each allocation above 32 MB with a fresh mmap and unmaps it when it is freed, so every
such array pays again for the kernel to fault in and zero its pages: at 5.2M faces several
hundred MB, most of a second of system time on a virtual machine. keep_freed_memory() makes
the heap serve every size and keep what is freed, so later arrays (the driver's too) reuse
pages already faulted in. A capture is short-lived: the memory goes back to the system when
it exits (docs/scale.md#freed-memory-reused).
"""

from __future__ import annotations

import ctypes
import os

M_TRIM_THRESHOLD, M_MMAP_MAX = -1, -4  # mallopt parameters (malloc.h)
KEEP = (1 << 31) - 1  # bytes of free memory kept at the top of the heap: all of it


def keep_freed_memory() -> bool:
    """Freed memory is reused, not unmapped and faulted in again; False where the C library
    is not glibc (nothing is changed there)."""
    try:  # "glibc 2.36" where the C library is glibc (no platform import: 3 ms)
        if not os.confstr("CS_GNU_LIBC_VERSION").startswith("glibc"):
            return False
    except (AttributeError, ValueError, OSError):  # not a glibc system
        return False
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    return bool(mallopt(M_MMAP_MAX, 0)) and bool(mallopt(M_TRIM_THRESHOLD, KEEP))
