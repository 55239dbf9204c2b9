"""The compiled kernels: the same functions run as plain Python (``NUMBA_DISABLE_JIT=1``) give
the same bits, and a cache folder that cannot be written costs a compile, never a failure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from twinarm.planner import preset
from twinarm.planner._kinematics import pair_points
from twinarm.planner._scene import build_scene
from twinarm.planner._world import shapes_from_documents

OBSTACLES = [
    {"type": "box", "name": "crate", "center": [0.6, 0.0, 0.25], "half_sizes": [0.1, 0.2, 0.15]},
    {"type": "sphere", "name": "ball", "center": [0.4, 0.35, 0.7], "radius": 0.1},
]
"""A box and a sphere on the table: every kind of pair but box-box and box-plane."""
SCRIPT = """
import sys
import numpy as np
from twinarm.planner import preset
from twinarm.planner._kinematics import pair_points
from twinarm.planner._scene import build_scene
from twinarm.planner._world import shapes_from_documents
model = preset("dual-iiwa14")
scene = build_scene(model, shapes_from_documents({obstacles!r}, "o", True))
q = np.array({q!r})
sys.stdout.buffer.write(pair_points(model, q).tobytes() + scene.gaps(scene.geometry(q)).tobytes())
"""
SUBPROCESS_TIMEOUT_S = 120


def configurations() -> np.ndarray:
    model = preset("dual-iiwa14")
    limits = model.position_limits
    return np.random.default_rng(8).uniform(limits[:, 0], limits[:, 1], (3, 14))


def compiled_bytes(q: np.ndarray) -> bytes:
    model = preset("dual-iiwa14")
    scene = build_scene(model, shapes_from_documents(OBSTACLES, "o", True))
    return pair_points(model, q).tobytes() + scene.gaps(scene.geometry(q)).tobytes()


def run(q: np.ndarray, **environment: str) -> subprocess.CompletedProcess[bytes]:
    code = SCRIPT.format(obstacles=OBSTACLES, q=q.tolist())
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        env={**os.environ, **environment},
        check=False,
    )


def test_the_kernels_run_as_python_give_the_same_bits() -> None:
    q = configurations()
    done = run(q, NUMBA_DISABLE_JIT="1")
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout == compiled_bytes(q)


def test_a_cache_folder_that_cannot_be_written_still_plans(tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    q = configurations()
    done = run(q, NUMBA_CACHE_DIR=str(blocker / "cache"))
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout == compiled_bytes(q)


NO_CACHE_FOLDER = """
import numba.core.caching as caching
caching.CacheImpl._locator_classes = []  # no folder numba could write: as in a read-only image
from twinarm.planner.kernels._jit import kernel
def plus_one(x):
    return x + 1.0
print(kernel("float64(float64)")(plus_one)(1.0))
"""


def test_a_kernel_with_no_cache_folder_at_all_is_compiled_without_one() -> None:
    """Where numba finds no folder it can write (a read-only file system, no home), caching a
    kernel raises; the kernel is then compiled without a cache."""
    done = subprocess.run(
        [sys.executable, "-c", NO_CACHE_FOLDER],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "2.0"
