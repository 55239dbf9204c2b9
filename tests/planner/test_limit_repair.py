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


PYTHON_RUN_TIMEOUT_S = 120
"""s: the plain-Python run of the kernels (``NUMBA_DISABLE_JIT=1``) in a subprocess."""
KERNEL_CASE = """
import sys
import numpy as np
from twinarm.planner._arm_angle_limits import FeasibleArmAngles
from twinarm.planner._limit_repair import _cheapest_offsets, _offset_grid
rng = np.random.default_rng(5)
offsets = _offset_grid()
n, m = 8, offsets.size
q = rng.uniform(-np.pi, np.pi, (n, m, 7)) * 0.2 + rng.uniform(-1.0, 1.0, (n, 1, 7))
allowed = rng.random((n, m)) < 0.8
planned = np.cumsum(rng.normal(0.0, 0.05, n))
zero = int(np.argmin(np.abs(offsets)))
allowed[:, zero] = True
came_from = _cheapest_offsets(q, allowed, planned, offsets, zero)
edges = np.sort(rng.uniform(-np.pi, np.pi, (n, 7)), axis=1)
edges = np.hstack([np.full((n, 1), -np.pi), edges, np.full((n, 1), np.pi)])
cells = FeasibleArmAngles(edges, rng.random((n, 8)) < 0.5)
inside = cells.contains(rng.uniform(-7.0, 7.0, (n, 50)))
sys.stdout.buffer.write(came_from.tobytes() + inside.tobytes())
"""


def test_the_offset_path_and_cell_kernels_run_as_python_give_the_same_bits() -> None:
    import os
    import subprocess
    import sys

    def run(**environment: str) -> bytes:
        done = subprocess.run(
            [sys.executable, "-c", KERNEL_CASE],
            capture_output=True,
            timeout=PYTHON_RUN_TIMEOUT_S,
            env={**os.environ, **environment},
            check=False,
        )
        assert done.returncode == 0, done.stderr.decode()
        return done.stdout

    compiled = run()
    assert len(compiled) > 0
    assert run(NUMBA_DISABLE_JIT="1") == compiled
