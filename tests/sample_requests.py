"""Start and goal configurations of the default model (dual-iiwa14) that the planner can plan.

Both arms start with bent elbows reaching forward and up, and each swings outward a little.
Joint order: the left arm's 7 joints, then the right arm's (rad).
"""

SAMPLE_START = [0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0, 0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0]
SAMPLE_GOAL = [0.2, 0.7, 0.0, -1.3, 0.0, 0.9, 0.0, -0.2, 0.7, 0.0, -1.3, 0.0, 0.9, 0.0]
