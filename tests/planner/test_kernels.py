"""The compiled kernels: the same functions run as plain Python (``NUMBA_DISABLE_JIT=1``) give
the same bits, and a cache folder that cannot be written costs a compile, never a failure."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from twinarm.planner import RobotModel, preset
from twinarm.planner._errors import PlanningError
from twinarm.planner._kinematics import pair_points
from twinarm.planner._line_profile import line_samples
from twinarm.planner._scene import Scene, build_scene
from twinarm.planner._verification import check_limits, closest_approach
from twinarm.planner._world import shapes_from_documents

OBSTACLES = [
    {"type": "box", "name": "crate", "center": [0.6, 0.0, 0.25], "half_sizes": [0.1, 0.2, 0.15]},
    {"type": "sphere", "name": "ball", "center": [0.4, 0.35, 0.7], "radius": 0.1},
]
"""A box and a sphere on the table: every kind of pair but box-box and box-plane."""
SCRIPT = """
import sys
import numpy as np
from twinarm.planner import RobotModel, preset
from twinarm.planner._scene import Scene
from twinarm.planner._kinematics import pair_points
from twinarm.planner._scene import build_scene
from twinarm.planner._world import shapes_from_documents
from twinarm.planner._errors import PlanningError
from twinarm.planner._line_profile import line_samples
from twinarm.planner._verification import check_limits, closest_approach
{motion}
model = preset("dual-iiwa14")
scene = build_scene(model, shapes_from_documents({obstacles!r}, "o", True))
q = np.array({q!r})
sys.stdout.buffer.write(pair_points(model, q).tobytes() + scene.gaps(scene.geometry(q)).tobytes())
sys.stdout.buffer.write(motion_bytes(scene, model, q))
"""
SUBPROCESS_TIMEOUT_S = 120


def configurations() -> np.ndarray:
    model = preset("dual-iiwa14")
    limits = model.position_limits
    return np.random.default_rng(8).uniform(limits[:, 0], limits[:, 1], (3, 14))


def compiled_bytes(q: np.ndarray) -> bytes:
    model = preset("dual-iiwa14")
    scene = build_scene(model, shapes_from_documents(OBSTACLES, "o", True))
    return (
        pair_points(model, q).tobytes()
        + scene.gaps(scene.geometry(q)).tobytes()
        + motion_bytes(scene, model, q)
    )


def motion_bytes(scene: Scene, model: RobotModel, q: np.ndarray) -> bytes:
    """The verification of the line from q[0] to q[1] (compiled: :mod:`.kernels._approach`,
    :mod:`.kernels._limits`) with a safety distance below every gap (the bodies may overlap),
    then with two just below its least gap (which subdivide: three levels, then four and a
    refusal), as bytes: each kind's least gap, sample position and closest points, or the
    refusal. Samples every 0.2 s keep the check short when it runs as Python."""
    line = line_samples(q[0], q[1], model.velocity_limits, model.acceleration_limits, 0.2)
    p = line.positions
    v, a = line.velocities, line.accelerations
    check_limits(model, line.time, p, v, a, model.velocity_limits, model.acceleration_limits)
    free = closest_approach(scene, p, -1.0)
    out: list[object] = [(c.gap, c.index, *c.points[0], *c.points[1]) for c in free.by_kind]
    for below in (1e-3, 1e-9):
        try:
            found = closest_approach(scene, p, free.gap - below)
            out += [(c.gap, c.index, *c.points[0], *c.points[1]) for c in found.by_kind]
        except PlanningError as error:
            out.append((error.code, error.message, sorted(error.detail.items())))
    return repr(out).encode()


def run(q: np.ndarray, **environment: str) -> subprocess.CompletedProcess[bytes]:
    motion = inspect.getsource(motion_bytes)
    code = SCRIPT.format(obstacles=OBSTACLES, q=q.tolist(), motion=motion)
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
