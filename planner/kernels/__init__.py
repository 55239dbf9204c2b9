"""The planner's compiled loops (numba): forward kinematics and the collision world's gaps.

Importing this package loads no numba: the planner's numpy-facing modules
(:mod:`..kinematics`, :mod:`..scene`, :mod:`..distance`, :mod:`..verification`) import its
modules at their first call, so a process that only parses requests (the service's Zenoh
front) never loads the compiler. Each module compiles its kernels as it is imported (explicit
signatures: nothing compiles later, on a first plan), or loads them from numba's on-disk cache.

* :mod:`._jit`: the decorators (no fastmath, no parallel reductions, IEEE division: the same
  bits in every process and run; a cache folder that cannot be written costs a compile at every
  start, never a failure).
* :mod:`._arm_angles`: which feasible cell holds each arm angle (the joint-limit repair).
* :mod:`._chains`: both arms' DH chains, frame by frame.
* :mod:`._gaps`: the distances between two primitives (segments, boxes, half-spaces).
* :mod:`._pairs`: a scene's primitives and every checked pair's gap, at many configurations.
* :mod:`._approach`: the verification's check of a motion's samples and of each level of its
  subdivision (built on :mod:`._pairs`).
* :mod:`._limits`: the verification's limit check of a motion's samples.
* :mod:`._edges`: straight joint-space edges certified clear (the searches' edge checks).
* :mod:`._offset_paths`: the joint-limit repair's shortest path over arm-angle offsets.
* :mod:`._phase_passes`: the time law's backward and forward phase-plane passes.
* :mod:`._rotations`: the IK's joint-pair rotations (numpy's fused multiply-adds).
* :mod:`._splines`: the time law's joint splines and their derivatives at many times.

The cache folder is numba's: ``NUMBA_CACHE_DIR`` when set, else ``__pycache__`` beside these
sources when it can be written, else the user's cache folder (``~/.cache/numba``).
``NUMBA_DISABLE_JIT=1`` runs the same functions as plain Python (debugging, coverage).

numba keys a cached kernel by its own source file only: after editing a module whose functions
another module's kernels call (:mod:`._gaps`, :func:`._chains.arm_chain`, the kernels of
:mod:`._pairs` that :mod:`._approach` and :mod:`._edges` call), delete the cache (the ``*.nbi``
and ``*.nbc`` files) or touch the calling module. An install writes every file anew.
"""

from __future__ import annotations

import importlib
import time
from types import ModuleType

import numpy as np

MODULES = (
    "_approach",
    "_arm_angles",
    "_chains",
    "_edges",
    "_gaps",
    "_limits",
    "_offset_paths",
    "_pairs",
    "_phase_passes",
    "_rotations",
    "_splines",
)
"""Every kernel module of this package (each compiles or loads its kernels as it is imported):
what :func:`load` imports, and what a fork server imports before it forks planner processes
(``twinarm.service``), so that they share the kernels' pages."""


def load() -> float:
    """Compile or load every kernel now (idempotent); returns the seconds it took."""
    began = time.perf_counter()
    for name in MODULES:
        importlib.import_module(f"{__name__}.{name}")
    return time.perf_counter() - began


_LOADED: dict[str, ModuleType] = {}


def compiled(name: str) -> ModuleType:
    """The kernel module ``name`` (``"chains"``, ``"pairs"``, ``"edges"``, ...), imported
    (compiled or loaded) at its first use; later calls cost a dictionary look-up, not an import
    statement."""
    module = _LOADED.get(name)
    if module is None:
        module = importlib.import_module(f"{__name__}._{name}")  # the internal module
        _LOADED[name] = module
    return module


def writable(array: np.ndarray) -> np.ndarray:
    """``array`` as a float64 array the kernels accept: their signatures take writable arrays,
    so a read-only one (a model's constant, a returned trajectory) is copied."""
    array = np.asarray(array, dtype=float)
    return array if array.flags.writeable else array.copy()


__all__ = ["MODULES", "compiled", "load", "writable"]
