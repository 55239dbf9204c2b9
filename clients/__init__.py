"""twinarm.clients: the Python client SDK.

``_client``: :class:`PlannerClient`, plans and models over Zenoh. ``_shapes``: :class:`Sphere`,
:class:`Capsule`, :class:`Box` and :class:`Plane`, the helpers that build a request's obstacles
and held objects. ``_session``: Zenoh session configurations with safe defaults (also used by
the service). Depends on ``twinarm.schemas`` and Zenoh only; numpy is imported when a plan is
returned. The modules are internal (underscore names); this package is the interface.
"""

from ._client import PlannerClient, PlannerError, PlanResult, ServiceUnavailable
from ._session import InvalidEndpoint
from ._shapes import Box, Capsule, Plane, Sphere

__all__ = [
    "Box",
    "Capsule",
    "InvalidEndpoint",
    "PlanResult",
    "Plane",
    "PlannerClient",
    "PlannerError",
    "ServiceUnavailable",
    "Sphere",
]
