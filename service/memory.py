"""Returning freed memory to the operating system after a large query.

A 100 MB query payload is copied out of Zenoh into Python bytes and dropped again; glibc's
allocator keeps the freed pages of such copies in its arenas (the service's RSS stayed at
206 MB after one such query). ``malloc_trim(0)`` hands them back. Elsewhere than on glibc this
does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache
from typing import Any


@cache
def _libc() -> Any:
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        library = ctypes.CDLL(name)
        return library if hasattr(library, "malloc_trim") else None
    except OSError:
        return None


def release_freed_memory() -> bool:
    """Give the allocator's free pages back to the operating system; False where it cannot."""
    library = _libc()
    if library is None:
        return False
    library.malloc_trim(0)
    return True
