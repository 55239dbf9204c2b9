"""twinarm.log: the MCAP log format of a service run, written and read.

``recorder``: writes every query and its reply or error, crash-safe, with the model attached.
``reader``: reads, summarises and recovers log files. ``_scene`` (internal): the optional
Foxglove scene channel. Used by the service (writing), replay and render (reading); imports neither.
"""

__all__: list[str] = []  # the modules are the interface
