"""twinarm.service: the imperative shell around the planner (Zenoh queryables, MCAP log, lifecycle).

Importing this package is light: the planner, Zenoh and mcap are imported by the modules that
need them.
"""

from importlib import metadata


def _version() -> str:
    try:
        return metadata.version("twinarm")
    except metadata.PackageNotFoundError:  # running from a source tree that is not installed
        return "0.0.0+unknown"


SERVICE_VERSION = _version()
"""Version of the twinarm distribution that serves (written into every log)."""

__all__ = ["SERVICE_VERSION"]
