"""The decorators of the planner's kernels: one place that says how they are compiled.

* No ``fastmath`` and no ``parallel``: the compiler keeps the order of every floating-point
  operation as written (no reassociation, no fused multiply-adds), so a kernel gives the same
  bits in every process and every run.
* ``error_model="numpy"``: a division by zero gives inf or nan, as numpy does, instead of
  raising.
* ``cache=True``: compiled code is kept on disk (see :mod:`twinarm.planner.kernels` for the
  folder). Where numba finds no folder it can write, the kernel is compiled without a cache:
  a slower start, never a failure.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
from numba.core.typing.templates import Signature

OPTIONS: dict[str, Any] = {"error_model": "numpy", "fastmath": False, "nogil": True}
"""Compiler options of every kernel and callee."""


def kernel(signature: str | Signature) -> Callable[[Callable[..., Any]], Any]:
    """An entry point called from Python, compiled at once for ``signature`` (numba's
    signature string, or a signature of numba types where a string cannot say it, e.g.
    read-only arrays) or loaded from the cache."""

    def compile_it(function: Callable[..., Any]) -> Any:
        try:
            return numba.njit(signature, cache=True, **OPTIONS)(function)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            return numba.njit(signature, cache=False, **OPTIONS)(function)

    return compile_it


def callee(function: Callable[..., Any]) -> Any:
    """A function called only from kernels (compiled into them, for their argument types)."""
    return numba.njit(**OPTIONS)(function)


def inlined(function: Callable[..., Any]) -> Any:
    """A function called only from kernels whose code numba copies into each caller before
    compiling it (no compiled library of its own). For the callers of large kernels: each
    compiled library links and optimizes its callees' code again, so a chain of callees each
    calling :func:`._pairs.pair_gaps` would compile it once per link of the chain."""
    return numba.njit(inline="always", **OPTIONS)(function)


__all__ = ["OPTIONS", "callee", "inlined", "kernel"]
