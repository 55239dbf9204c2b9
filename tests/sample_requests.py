"""Start and goal configurations of the default model (dual-iiwa14) that the planner can plan.

Both arms start with bent elbows reaching forward, and each swings outward a little.
Joint order: the left arm's 7 joints, then the right arm's (rad).
"""

SAMPLE_START = [0.0, 0.5, 0.0, -1.2, 0.0, 0.6, 0.0,
                0.0, 0.5, 0.0, -1.2, 0.0, 0.6, 0.0]
SAMPLE_GOAL = [0.3, 0.7, 0.0, -1.0, 0.0, 0.5, 0.0,
               -0.3, 0.7, 0.0, -1.0, 0.0, 0.5, 0.0]
