"""The verification's limit check, compiled: every sample's joint positions, velocities and
accelerations within their limits, in one pass (:func:`twinarm.planner._verification.check_limits`
says which limits and tolerances; the first violation is then found and named there).

The arrays may be read-only (a returned motion's samples): the kernel reads them only.
"""

from __future__ import annotations

from numba import types

from ._jit import kernel

_SAMPLES = types.Array(types.float64, 2, "A", readonly=True)
_LIMITS = types.Array(types.float64, 1, "A", readonly=True)


@kernel(
    types.boolean(
        _SAMPLES,
        _SAMPLES,
        _SAMPLES,
        types.Array(types.float64, 2, "A", readonly=True),
        types.float64,
        _LIMITS,
        _LIMITS,
        types.float64,
    )
)
def within_limits(q, v, a, positions, position_slack, velocity, acceleration, rate_slack):
    """Whether every sample of q, v, a (each (N, 14): rad, rad/s, rad/s^2) lies within its
    limits: ``positions`` (14, 2) rad widened by ``position_slack`` rad, and ``|v|``, ``|a|``
    at most ``velocity``, ``acceleration`` (each (14,)) times ``rate_slack``."""
    for n in range(q.shape[0]):
        for j in range(q.shape[1]):
            lo, hi = positions[j, 0] - position_slack, positions[j, 1] + position_slack
            if not (q[n, j] >= lo and q[n, j] <= hi):
                return False
            if not abs(v[n, j]) <= velocity[j] * rate_slack:
                return False
            if not abs(a[n, j]) <= acceleration[j] * rate_slack:
                return False
    return True


__all__ = ["within_limits"]
