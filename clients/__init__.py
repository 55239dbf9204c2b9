"""twinarm.clients: the Python client SDK and the ``twinarm`` command line.

Depends on ``twinarm.schemas`` and Zenoh only; numpy is imported when a plan is returned.
"""

from .client import PlannerClient, PlannerError, PlanResult, ServiceUnavailable

__all__ = ["PlanResult", "PlannerClient", "PlannerError", "ServiceUnavailable"]
