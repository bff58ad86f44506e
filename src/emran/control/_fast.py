"""The sliding mode law (25), (28)-(32) compiled for one sample: the controller's hot path.

The pure functions of ``smc`` are the reference; these kernels re-state them with loops over the
n joints (closed-form 2x2 solves when n == 2, LAPACK otherwise) and write into a per-step block
of rows (``ROW_*``), so that a step costs microseconds instead of numpy's per-call overhead.
``tests/study/test_fast_paths.py`` checks them against the pure functions on random cases.

Each kernel checks its inputs first and returns a nonzero code, having written no state, when
one is not finite, g is singular or a result overflows, so that the controller can raise or fall
back before any state changes.
"""

import math

import numpy as np
from numba import njit

# rows of the per-step block (n columns each); chi(k) is the last three rows, ROW_CHI onwards
ROW_S, ROW_SIGMA, ROW_SIGMA_TILDE, ROW_N, ROW_N_HAT = 0, 1, 2, 3, 4
ROW_U_EQ, ROW_U_N, ROW_U, ROW_U_OUT, ROW_CHI = 5, 6, 7, 8, 9
N_ROWS = 12
# rows of the history (the previous sample): qd, f, u (applied), s, u_n; g(k-1) is separate
HIST_QD, HIST_F, HIST_U, HIST_S, HIST_U_N = 0, 1, 2, 3, 4
N_HIST = 5


def float_array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (no copy when it is one); finiteness is checked
    by the kernels."""
    try:
        array = np.asarray(value, dtype=np.float64)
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


@njit(cache=True)
def scaled_norm(x):
    """||x|| by scaling with max |x_i| first, so that squaring cannot overflow (x finite)."""
    largest = 0.0
    for v in x:
        largest = max(largest, abs(v))
    if largest == 0.0:
        return 0.0
    square = 0.0
    for v in x:
        square += (v / largest) ** 2
    return largest * math.sqrt(square)


@njit(cache=True)
def _solve(g, b, x):
    """x = g^-1 b; False if g is singular (2x2 only; LAPACK raises for larger n)."""
    n = b.shape[0]
    if n == 2:
        det = g[0, 0] * g[1, 1] - g[0, 1] * g[1, 0]
        if det == 0.0:
            return False
        x[0] = (g[1, 1] * b[0] - g[0, 1] * b[1]) / det
        x[1] = (g[0, 0] * b[1] - g[1, 0] * b[0]) / det
        return True
    x[:] = np.linalg.solve(g, b)
    return True


@njit(cache=True)
def surface_into(q, qd, q_ref, qd_ref, f, g, history, g_prev, started, Lambda, alpha, dt, g_norm,
                 out):
    """s, sigma, sigma~, n(k-1), chi(k) and u_eq(k) of one sample into ``out``; returns
    (code, ||sigma~||).

    code 0: done; 5, 6: f, g is not finite; 7: g is singular; 8: a result is not finite (finite
    inputs too large for the law). The caller checks the measurement q, qd and the reference
    q_ref, qd_ref first (both callers do: the controller's step and the compiled loop); a
    non-finite one would give code 8. ``history`` is only read.
    """
    if not _finite(f):
        return 5, 0.0
    if not _finite(g):
        return 6, 0.0
    n = q.shape[0]
    rhs = np.empty(n)
    for i in range(n):
        lq, lqd, lr0, lr1 = 0.0, 0.0, 0.0, 0.0
        for j in range(n):
            lq += Lambda[i, j] * q[j]
            lqd += Lambda[i, j] * qd[j]
            lr0 += Lambda[i, j] * q_ref[0, j]
            lr1 += Lambda[i, j] * q_ref[1, j]
        # (28) s(k) = (I - Lambda) q_s(k) + T qdot_s(k) - q_d(k+1) + Lambda q_d(k)
        s = q[i] - lq + dt * qd[i] - q_ref[1, i] + lr0
        out[ROW_S, i] = s
        # (30) T^2 g u_eq = -(I - Lambda) q_s - T (2I - Lambda) qdot_s - T^2 f
        #                   - Lambda q_d(k+1) + q_d(k+2) + alpha s(k)
        rhs[i] = (lq - q[i] - dt * (2.0 * qd[i] - lqd) - dt * dt * f[i] - lr1 + q_ref[2, i]
                  + alpha * s) / (dt * dt)
    u_eq = np.empty(n)
    if not _solve(g, rhs, u_eq):
        return 7, 0.0
    for i in range(n):
        s = out[ROW_S, i]
        out[ROW_U_EQ, i] = u_eq[i]
        # (29) sigma(k) = s(k) - alpha s(k-1), with s(-1) := s(0)
        sigma = s - alpha * (history[HIST_S, i] if started else s)
        out[ROW_SIGMA, i] = sigma
        # (32) sigma~(k) = sigma(k) / (T^2 (g_M + rho_g))
        out[ROW_SIGMA_TILDE, i] = sigma / (dt * dt * g_norm)
        if started:
            gu = 0.0
            for j in range(n):
                gu += g_prev[i, j] * history[HIST_U, j]
            # (25) n(k-1) = qdot_s(k) - qdot_s(k-1) - T f(k-1) - T g(k-1) u(k-1)
            out[ROW_N, i] = qd[i] - history[HIST_QD, i] - dt * (history[HIST_F, i] + gu)
        else:
            out[ROW_N, i] = 0.0
        # (33) chi(k) = [q_s(k), u_n(k-1), n(k-1)]
        out[ROW_CHI, i] = q[i]
        out[ROW_CHI + 1, i] = history[HIST_U_N, i] if started else 0.0
        out[ROW_CHI + 2, i] = out[ROW_N, i]
    for row in (ROW_S, ROW_SIGMA, ROW_SIGMA_TILDE, ROW_N, ROW_U_EQ):
        if not _finite(out[row]):
            return 8, 0.0
    return 0, scaled_norm(out[ROW_SIGMA_TILDE])


@njit(cache=True)
def switching_into(qd, f, g, n_hat, inside, sigma_tilde_norm, rho_s, theta, outside_paper, dt,
                   limit, out, history, g_prev):
    """u_n(k) of (31), u(k) = sat(u_eq + u_n) into ``out``, then the history; returns
    (code, saturated).

    code 0: done; 1: n_hat is not finite; 2: u_n(k) overflowed (nothing written in either case).
    """
    if not _finite(n_hat):
        return 1, False
    n = qd.shape[0]
    u_n = np.zeros(n)
    if inside:
        b = np.empty(n)
        for i in range(n):
            b[i] = n_hat[i] / dt
        if not _finite(b):  # a finite n_hat near the largest float overflows over T
            return 2, False
        # (31), corrected (PAPER-NOTES 1): u_n = -(T g)^-1 n_hat
        _solve(g, b, u_n)  # g was checked by surface_into
        for i in range(n):
            u_n[i] = -u_n[i]
    elif outside_paper:
        for i in range(n):
            # (31) u_n = Theta (||sigma~|| - rho_s) [1/sqrt(n), ..., 1/sqrt(n)]^T
            u_n[i] = theta[i] * ((sigma_tilde_norm - rho_s) / math.sqrt(n))
    if not _finite(u_n):
        return 2, False
    saturated = False
    for i in range(n):
        u_raw = out[ROW_U_EQ, i] + u_n[i]
        u = min(max(u_raw, -limit[i]), limit[i])
        saturated = saturated or u != u_raw
        out[ROW_N_HAT, i] = n_hat[i]
        out[ROW_U_N, i] = u_n[i]
        out[ROW_U, i] = u
        out[ROW_U_OUT, i] = u
        history[HIST_QD, i] = qd[i]
        history[HIST_F, i] = f[i]
        history[HIST_U, i] = u
        history[HIST_S, i] = out[ROW_S, i]
        history[HIST_U_N, i] = u_n[i]
        for j in range(n):
            g_prev[i, j] = g[i, j]
    return 0, saturated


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
