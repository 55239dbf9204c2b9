"""twinarm.planner: the pure analytical dual-arm planner (no I/O, imports nothing of the rest)."""

from .errors import CODES, PlanningError
from .model import ArmModel, RobotModel, load_model
from .presets import PRESETS, preset

__all__ = ["CODES", "PRESETS", "ArmModel", "PlanningError", "RobotModel", "load_model", "preset"]
