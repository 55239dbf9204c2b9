"""twinarm.cli: the ``twinarm`` command line, the application layer.

``main``: the commands (serve, plan, model, replay, log, evaluate, render). ``_serve``: the
service's command (flags derived from its settings, ready line, signals). ``_replay``: a log
replayed through a planner or a running service. ``replay_testing``: logged exchanges as pytest
cases. ``_evaluate``: the evaluation and render commands. Heavy packages (service, planner,
evaluation) are imported by the command that needs them. ``main`` and ``replay_testing`` are
the public modules; the others are internal (underscore names).
"""

__all__: list[str] = []  # the modules are the interface
