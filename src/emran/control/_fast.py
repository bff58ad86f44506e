"""Compiled one-sample kernels of the controllers other than the sliding mode law (whose one
compiled form is the C library's, :mod:`emran.control.law`): the PID step, and the checks every
controller's step shares.

Each kernel checks its inputs first and returns a nonzero code, having written no state, when
one is not finite or a result overflows, so that the controller can raise or fall back before
any state changes.
"""

import math

import numpy as np
from numba import njit


def float_array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``shape`` (no copy when it is one), as the
    compiled law takes it; finiteness is checked by the kernels."""
    try:
        array = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a float array of shape {shape}") from exc
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array


@njit(cache=True)
def _finite(a):
    for v in a.flat:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def all_finite(a, b):
    """Whether every entry of both arrays is finite (one compiled call for a measurement pair)."""
    return _finite(a) and _finite(b)


# rows of a PID step's block (n columns each)
PID_ERROR, PID_RATE, PID_INTEGRAL, PID_U_RAW, PID_U, PID_U_OUT = 0, 1, 2, 3, 4, 5
PID_ROWS = 6


@njit(cache=True)
def pid_into(q, qd, q_ref, qd_ref, integral_prev, rate_prev, started, kp, ki, kd, smoothing, dt,
             limit, conditional, out):
    """One step of :class:`~emran.control.PIDController` into ``out``; returns (code, saturated).

    Gains and ``limit`` have one entry per joint or one for all. code 0: done; 1, 2, 3, 4: q, qd,
    q_ref, qd_ref is not finite (nothing written); 5: the error, its rate, the integral or the
    output overflowed, each of which makes the output u_raw non-finite (``out`` written, not to
    be used).
    """
    if not _finite(q_ref):
        return 3, False
    if not _finite(qd_ref):
        return 4, False
    if not _finite(q):
        return 1, False
    if not _finite(qd):
        return 2, False
    saturated = False
    for i in range(q.shape[0]):
        p, n_i, d = kp[i % kp.shape[0]], ki[i % ki.shape[0]], kd[i % kd.shape[0]]
        u_max = limit[i % limit.shape[0]]
        error = q_ref[0, i] - q[i]
        rate = qd_ref[0, i] - qd[i]
        prev = integral_prev[i] if started else 0.0
        if started:
            # backward Euler of 1 / (tau s + 1), as filtered_rate
            rate = smoothing * rate_prev[i] + (1.0 - smoothing) * rate
        integral = prev + dt * error
        # u = Kp e + Ki integral + Kd edot, as pid_output
        u_raw = p * error + n_i * integral + d * rate
        if conditional and abs(u_raw) > u_max and error * u_raw > 0.0:
            integral = prev
            u_raw = p * error + n_i * integral + d * rate
        u = min(max(u_raw, -u_max), u_max)
        saturated = saturated or u != u_raw
        out[PID_ERROR, i] = error
        out[PID_RATE, i] = rate
        out[PID_INTEGRAL, i] = integral
        out[PID_U_RAW, i] = u_raw
        out[PID_U, i] = u
        out[PID_U_OUT, i] = u
    # a non-finite rate or integral makes u_raw non-finite (Kd rate, Ki integral: inf, or NaN
    # for a zero gain), except an integral the anti-windup replaced by the finite previous one
    if not _finite(out[PID_U_RAW]):
        return 5, False
    return 0, saturated
