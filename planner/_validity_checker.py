"""What the searches take of a validity checker: batched checks of straight joint-space edges
and, for the coordination diagram, of configurations (:class:`twinarm.planner._validity.Validity`
is the planner's; the search's one-arm checkers give edges only)."""

from __future__ import annotations

from typing import Protocol

import numpy as np


class EdgeChecker(Protocol):
    """Batched motion validity, joint positions in rad (D joints: 14, or 7 for one arm)."""

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Shapes (M, D), (M, D) -> bool (M,): whether each straight edge ``q0[m] -> q1[m]`` is
        valid throughout."""
        ...


class ValidityChecker(EdgeChecker, Protocol):
    """Batched motion and state validity."""

    def configurations(self, q: np.ndarray) -> np.ndarray:
        """Shape (N, D) -> bool (N,): whether each configuration is valid."""
        ...


__all__ = ["EdgeChecker", "ValidityChecker"]
