"""The joint-limit repair's exact shortcuts: the same values as the plain computation."""

from __future__ import annotations

import numpy as np
from twinarm.planner._geometry import wrap
from twinarm.planner._limit_repair import _largest_turns

TRIALS = 60
"""Seeded random arrays compared."""


def test_the_largest_turns_are_the_largest_wrapped_sizes_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    for trial in range(TRIALS):
        change = rng.uniform(-7.0, 7.0, (int(rng.integers(2, 200)), int(rng.integers(1, 40)), 6))
        change[rng.random(change.shape) < 0.01] = np.nan  # a stretched elbow's joints
        change[:, :, 0] = np.pi  # sizes exactly at the wrap
        change[::2, :, 1] = -np.pi
        change[:, ::3, 2] = 0.0  # joints a carried hand keeps
        change[1::2, ::3, 3] = -0.0
        expected = np.abs(wrap(change)).max(axis=0)
        assert _largest_turns(change).tobytes() == expected.tobytes(), trial
