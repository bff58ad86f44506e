"""Compiled one-state forms of the hot path: f and g of (24), the amplifier's saturation.

``dynamics`` broadcasts over grids; a controller needs f and g at one state per sample, where
numpy's per-call overhead (tens of microseconds) dwarfs the arithmetic. These kernels re-state the
formulas of ``dynamics`` in scalar form for the 2-link arm;
``tests/study/test_fast_paths.py`` checks them against those pure functions on random states.
Each returns False, having written nothing, when an input is not finite, so that the caller
can raise before any state changes.
"""

import math

from numba import njit

from emran.robots import lumped as L

_B11, _BC, _J2, _ARM2, _CPL, _G1, _G2 = L.B11, L.B_COS, L.J2, L.ARM2, L.COUPLING, L.G1, L.G2
_GAIN, _VISC, _EMF = L.GAIN.start, L.VISCOUS.start, L.EMF.start


@njit(cache=True)
def all_finite(x):
    """Whether every entry of the 1-D array ``x`` is finite."""
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def drift_and_input_into(theta, q, qd, f, g):
    """Write f(q, qd) (2,) and g(q) (2, 2) of (24) into ``f``, ``g``; False if q, qd not finite."""
    if not (all_finite(q) and all_finite(qd)):
        return False
    c3, s3 = math.cos(q[1]), math.sin(q[1])
    # (22) B(q), symmetric
    b11 = theta[_B11] + 2.0 * theta[_BC] * c3
    b12 = theta[_J2] + theta[_BC] * c3 + theta[_CPL]
    b22 = theta[_J2] + theta[_ARM2]
    # (22) C(q, qd) qd from the Christoffel symbols, h = -B_COS sin q3
    h = -theta[_BC] * s3
    c1 = h * qd[1] * qd[0] + h * (qd[0] + qd[1]) * qd[1]
    c2 = -h * qd[0] * qd[0]
    # (22) G(q)
    g2 = theta[_G2] * math.cos(q[0] + q[1])
    g1 = theta[_G1] * math.cos(q[0]) + g2
    # C qd + F_v qd + G, F_v = k_r^2 (F_m + k_t k_v / R_a) (PAPER-NOTES 12)
    r1 = c1 + (theta[_VISC] + theta[_EMF]) * qd[0] + g1
    r2 = c2 + (theta[_VISC + 1] + theta[_EMF + 1]) * qd[1] + g2
    det = b11 * b22 - b12 * b12
    # (24) f = -B^-1 (C qd + F_v qd + G)
    f[0] = -(b22 * r1 - b12 * r2) / det
    f[1] = -(b11 * r2 - b12 * r1) / det
    # (24) g = B^-1 diag(k_r k_t / R_a)
    g[0, 0] = b22 * theta[_GAIN] / det
    g[0, 1] = -b12 * theta[_GAIN + 1] / det
    g[1, 0] = -b12 * theta[_GAIN] / det
    g[1, 1] = b11 * theta[_GAIN + 1] / det
    return True


@njit(cache=True)
def saturate_into(u, limit, out):
    """Write clip(u, -limit, limit) into ``out``; False (nothing written) if u is not finite."""
    if not all_finite(u):
        return False
    for j in range(u.shape[0]):
        out[j] = min(max(u[j], -limit), limit)
    return True
