"""twinarm.evaluation: the planner measured over seeded suites, and checked independently.

``checker``: the independent trajectory checker (imports nothing from the planner).
``scenarios``: seeded scenario families (random, crossing, uniform). ``suite``: a stored or
generated scenario suite. ``baseline``: the naive straight-line motion.
``runner``: plans, checks and times every scenario. ``report``: Markdown and JSON reports,
``plots``: their PNG figures. ``toppra_ratio`` and ``ompl_rrt``: the reference planners.
``render``: a plan drawn in 3D. Modules that need optional packages import them lazily. The
other modules (underscore names) are internal helpers of these.
"""

__all__: list[str] = []  # the modules are the interface
