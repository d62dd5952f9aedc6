"""Keep freed memory for the next array (glibc ``mallopt``): fewer page faults.

The cycle evaluator creates many short-lived arrays of 10^4-10^6 elements. With glibc's
default (dynamic) settings, memory freed at the top of the heap goes back to the operating
system as soon as more than ``M_TRIM_THRESHOLD`` is free, and the next array of that size
then costs a page fault per 4 KiB page, which the kernel must also zero. On the P2+P4
candidate grid this was about a third of the time (measured: the parallel cost kernel over
UDDS, repeated in one process, 16.5 ms per call without and 10.1 ms with these settings,
alternating runs on the 2-core development machine). `keep_freed_memory` sets, through
``mallopt(3)`` (Linux man-pages,
"mallopt - set memory allocation parameters"):

- ``M_TOP_PAD`` = `TOP_PAD_BYTES`: extra memory requested from and kept at the heap top;
- ``M_TRIM_THRESHOLD`` = `TRIM_THRESHOLD_BYTES`: free memory at the top before trimming;
- ``M_MMAP_THRESHOLD`` = `MMAP_THRESHOLD_BYTES`: requests above it use ``mmap``.

The process then keeps up to ~128 MiB of freed memory for reuse. Nothing is done off
glibc, or when the user has set any ``MALLOC_*`` environment variable (their choice wins),
or when ``HEVSIZE_KEEP_FREED_MEMORY=0``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import platform

#: ``mallopt`` parameter numbers, glibc ``malloc.h``.
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3
#: Memory kept at the top of the heap when it grows [bytes].
TOP_PAD_BYTES: int = 64 << 20
#: Free memory at the top of the heap before it is returned to the system [bytes].
TRIM_THRESHOLD_BYTES: int = 128 << 20
#: Allocations above this size are served by ``mmap`` [bytes] (glibc's dynamic maximum).
MMAP_THRESHOLD_BYTES: int = 32 << 20

#: Outcome of the first call (None: not tried yet).
_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Apply the settings once per process (later calls return the first outcome); True
    if they are in effect."""
    global _applied
    if _applied is None:
        _applied = _apply()
    return _applied


def _apply() -> bool:
    if os.environ.get("HEVSIZE_KEEP_FREED_MEMORY", "1") == "0":
        return False
    if any(name.startswith("MALLOC_") for name in os.environ):
        return False
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return all(
            libc.mallopt(param, value) == 1
            for param, value in (
                (_M_TOP_PAD, TOP_PAD_BYTES),
                (_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES),
                (_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES),
            )
        )
    except (OSError, AttributeError):
        return False
