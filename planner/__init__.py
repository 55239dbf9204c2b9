"""twinarm.planner: the pure analytical dual-arm planner (no I/O, imports nothing of the rest).

This package is the interface, with :mod:`.method` (the paper's steps), :mod:`.urdf` (URDF in
and out) and :mod:`.kernels` (the compiled loops, loaded ahead); every other module is internal
and says so by its underscore name (the msgspec way).
"""

from ._errors import CODES, PlanningError
from ._model import ArmModel, RobotModel, load_model
from ._options import OPTION_BOUNDS, Bound
from ._planning import plan
from ._presets import PRESETS, example_gripper, preset
from ._result import PLANNER_VERSION, Plan, PlanOptions, Report, Trajectory

__all__ = [
    "CODES",
    "OPTION_BOUNDS",
    "PLANNER_VERSION",
    "PRESETS",
    "ArmModel",
    "Bound",
    "Plan",
    "PlanOptions",
    "PlanningError",
    "Report",
    "RobotModel",
    "Trajectory",
    "example_gripper",
    "load_model",
    "plan",
    "preset",
]
