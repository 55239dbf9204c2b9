"""The joint-limit repair's feasible arm angles, compiled: which cell of each sample's cut
circle holds an arm angle (:class:`twinarm.planner._arm_angle_limits.FeasibleArmAngles`)."""

from __future__ import annotations

from ._jit import kernel


@kernel("void(float64[:, :], float64[:, :], boolean[:, :], boolean[:, :])")
def feasible_cells(edges, wrapped, feasible, out):
    """Whether each arm angle ``wrapped`` (N, M) rad, in (-pi, pi], lies in a feasible cell:
    its cell is the number of inner edges ``edges[n, 1:-1]`` (edges (N, K + 1)) at or below it,
    and ``out`` (N, M) is ``feasible`` (N, K) there."""
    for n in range(wrapped.shape[0]):
        for m in range(wrapped.shape[1]):
            cell = 0
            for k in range(1, edges.shape[1] - 1):
                if edges[n, k] <= wrapped[n, m]:
                    cell += 1
            out[n, m] = feasible[n, cell]


__all__ = ["feasible_cells"]
