"""Keeping the service's memory bounded: freed memory goes back to the operating system.

glibc's allocator keeps freed memory for reuse. Two patterns made the service's RSS grow and
stay: a 100 MB query payload copied out of Zenoh into Python bytes (RSS 206 MB afterwards),
and the planner's arrays for long motions (up to 200,000 samples, tens of MB each), which
planner threads allocate in arenas of their own. The service process and every planner
process (``twinarm.service._workers``) call :func:`bound_retained_memory`, which fixes glibc's
mmap threshold at :data:`MMAP_THRESHOLD_BYTES`, so that every larger block is mapped on its own
and unmapped when freed (by default the threshold grows after each such block is freed, up to
32 MiB, after which blocks of that size fragment the arenas instead);
:func:`release_freed_memory` hands what is left free in the arenas back. Elsewhere than on
glibc both do nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache
from typing import Any

MMAP_THRESHOLD_BYTES = 1024 * 1024
"""Blocks of at least this size (bytes) are mapped on their own and returned when freed. A
plan of the usual few hundred samples allocates arrays of tens of kB, below it."""
_M_MMAP_THRESHOLD = -3
"""glibc's ``mallopt`` parameter number of the mmap threshold (malloc.h)."""


@cache
def _glibc() -> Any:
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        library = ctypes.CDLL(name)
    except OSError:
        return None
    return library if hasattr(library, "malloc_trim") and hasattr(library, "mallopt") else None


def bound_retained_memory() -> bool:
    """Fix the mmap threshold at :data:`MMAP_THRESHOLD_BYTES`; False where it cannot."""
    library = _glibc()
    return library is not None and bool(library.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES))


def release_freed_memory() -> bool:
    """Give the allocator's free pages back to the operating system; False where it cannot."""
    library = _glibc()
    if library is None:
        return False
    library.malloc_trim(0)
    return True


__all__ = [
    "MMAP_THRESHOLD_BYTES",
    "bound_retained_memory",
    "release_freed_memory",
]
