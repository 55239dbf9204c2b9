"""The paper's method, step by step, for readers who follow it (``examples/05_paper_scenario.py``).

A thin public face over the planner's internal modules (the msgspec way: underscore modules,
public re-exports). The steps, in the paper's order (``docs/method.md``):

1. :func:`plan_wrists`: both wrists on straight lines, pushed apart at their closest approach.
2. :func:`elbow_circles`, :func:`strategy_elbows`, :func:`over_side`: each elbow on its
   redundancy circle, the two as far apart as possible.
3. :func:`strategy_hand`, :func:`side_of`: each hand turned away from the other arm.
4. :func:`solve`: the analytical S-R-S inverse kinematics of a wrist, a hand and an elbow.
"""

from ._elbows import elbow_circles, over_side, strategy_elbows
from ._hands import side_of, strategy_hand
from ._inverse_kinematics import solve
from ._wrists import WristPath, plan_wrists

__all__ = [
    "WristPath",
    "elbow_circles",
    "over_side",
    "plan_wrists",
    "side_of",
    "solve",
    "strategy_elbows",
    "strategy_hand",
]
