"""twinarm.planner: the pure analytical dual-arm planner (no I/O, imports nothing of the rest)."""

from .errors import CODES, PlanningError
from .model import ArmModel, RobotModel, load_model
from .planning import plan
from .presets import PRESETS, preset
from .result import PLANNER_VERSION, Plan, PlanOptions, Report, Trajectory

__all__ = [
    "CODES",
    "PLANNER_VERSION",
    "PRESETS",
    "ArmModel",
    "Plan",
    "PlanOptions",
    "PlanningError",
    "Report",
    "RobotModel",
    "Trajectory",
    "load_model",
    "plan",
    "preset",
]
