"""The IK's joint-pair rotations, compiled: ``R Rz(theta_a) Rx(alpha_a) Rz(theta_b) Rx(alpha_b)``
for many R (:func:`twinarm.planner._inverse_kinematics.solve`).

numpy's stacked 3x3 product (``@``) sums each entry as fused multiply-adds, ``fma(a2, b2,
fma(a1, b1, a0 b0))``; :func:`fused` is that operation (one rounding), so the kernel gives
numpy's bits. The sines and cosines come from numpy (its vectorised ones differ from the C
library's in the last bit).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from numba import types
from numba.extending import intrinsic, overload

from ._jit import OPTIONS, callee, kernel


def fused(a: float, b: float, c: float) -> float:
    """``a * b + c`` rounded once (IEEE fused multiply-add). As plain Python (``NUMBA_DISABLE_JIT``)
    exactly, with fractions; compiled, the processor's instruction."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        return a * b + c  # a zero sum is exact: the float operations give its sign
    return float(exact)


@intrinsic
def _fma(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    """LLVM's ``llvm.fma.f64``."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
        return builder.fma(*args)

    return signature, codegen


@overload(fused, jit_options=OPTIONS)
def _fused(a, b, c):  # type: ignore[no-untyped-def]
    return lambda a, b, c: _fma(a, b, c)


@callee
def rz_rx(c, s, ca, sa, out):
    """Write ``Rz(theta) Rx(alpha)`` (3, 3) into out from cos, sin of theta (c, s) and of alpha
    (ca, sa), as numpy builds it."""
    out[0, 0], out[0, 1], out[0, 2] = c, -s * ca, s * sa
    out[1, 0], out[1, 1], out[1, 2] = s, c * ca, -c * sa
    out[2, 0], out[2, 1], out[2, 2] = 0.0, sa, ca


@callee
def product(a, b, out):
    """out = a @ b (each (3, 3)) as numpy's ``@`` sums it."""
    for i in range(3):
        for j in range(3):
            out[i, j] = fused(a[i, 2], b[2, j], fused(a[i, 1], b[1, j], a[i, 0] * b[0, j]))


@kernel(
    "void(float64[:, :, :], float64[:], float64[:], float64, float64, float64[:], float64[:],"
    " float64, float64, float64[:, :, :])"
)
def pair_turns(
    r, cos_a, sin_a, cos_alpha_a, sin_alpha_a, cos_b, sin_b, cos_alpha_b, sin_alpha_b, out
):
    """``out[n] = r[n] @ (Rz(theta_a) Rx(alpha_a) @ Rz(theta_b) Rx(alpha_b))`` (each (N, 3, 3))
    from the cosines and sines (N,) of theta_a and theta_b and those of alpha_a, alpha_b."""
    first = np.empty((3, 3))
    second = np.empty((3, 3))
    pair = np.empty((3, 3))
    for n in range(r.shape[0]):
        rz_rx(cos_a[n], sin_a[n], cos_alpha_a, sin_alpha_a, first)
        rz_rx(cos_b[n], sin_b[n], cos_alpha_b, sin_alpha_b, second)
        product(first, second, pair)
        product(r[n], pair, out[n])


__all__ = ["fused", "pair_turns", "product", "rz_rx"]
