"""The per-sample law of the reference generator [71] and the compiled loops that run it.

The law is the discrete-time minimum-time filter of Zanasi, Guarino Lo Bianco and Tonielli
(Automatica 36, 2000) in the form written in PAPER-NOTES 2: a double integrator x, xdot driven by an
acceleration u with |u| <= U and |xdot| <= V, sampled every T, that reaches a target r in minimum
time. The paper cites it as [71] and gives no formula, so every line below cites PAPER-NOTES 2.

One source of truth: :func:`filter_step` is the only implementation of the law; the loops call it
per joint and per sample. Every function here is numba-compiled; ``filter_step.py_func`` is the same
code run by the interpreter (the tests compare the two).
"""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def sign(a):
    """sgn(a) with sgn(0) = 0, as the law uses it."""
    if a > 0.0:
        return 1.0
    if a < 0.0:
        return -1.0
    return 0.0


@njit(cache=True)
def saturate(a):
    """sat(a): a clipped to [-1, 1]."""
    return min(1.0, max(-1.0, a))


@njit(cache=True)
def published_acceleration(x, xdot, r, r_prev, T, U, V):
    """The acceleration u_k of the published law (PAPER-NOTES 2), before the speed-lowering branch.

    Parameters
    ----------
    x, xdot : float
        State at sample k (x_k, xdot_k).
    r, r_prev : float
        Target at samples k and k-1 (r_k, r_{k-1}).
    T, U, V : float
        Sampling time, acceleration bound, velocity bound (T U < V).

    Returns
    -------
    float
        u_k, with |u_k| <= U.
    """
    rdot = (r - r_prev) / T  # PAPER-NOTES 2: rdot_k = (r_k - r_{k-1}) / T
    e = x - r  # PAPER-NOTES 2: e = x_k - r_k
    edot = xdot - rdot  # PAPER-NOTES 2: edot = xdot_k - rdot_k
    z = (e / T + edot / 2.0) / (T * U)  # PAPER-NOTES 2: z = (e/T + edot/2) / (T U)
    zdot = edot / (T * U)  # PAPER-NOTES 2: zdot = edot / (T U)
    m = math.floor((1.0 + math.sqrt(1.0 + 8.0 * abs(z))) / 2.0)  # PAPER-NOTES 2: m
    sigma = zdot + z / m + (m - 1.0) / 2.0 * sign(z)  # PAPER-NOTES 2: sigma
    # PAPER-NOTES 2: u_k = -U sat(sigma) (1 + sgn(xdot_k sgn(sigma) + V - T U)) / 2;
    # the second factor stops accelerating once one more step would pass V (it never decelerates)
    return -U * saturate(sigma) * (1.0 + sign(xdot * sign(sigma) + V - T * U)) / 2.0


@njit(cache=True)
def speed_lowering_acceleration(u, xdot, T, U, V):
    """The branch PAPER-NOTES 2 adds: above V, bring the speed down at the acceleration bound.

    The published law only stops accelerating above V, so after V is lowered below the current
    speed it coasts at the old speed. Here, while |xdot| > V, the speed decreases by at least
    min(T U, |xdot| - V) per sample (the full bound U until the last step, which lands on V), or
    faster if the published law asks for a stronger deceleration.

    Parameters
    ----------
    u : float
        The published law's acceleration.
    xdot, T, U, V : float
        Velocity at sample k, sampling time, bounds.

    Returns
    -------
    float
        The acceleration to apply, |.| <= U.
    """
    speed = abs(xdot)
    if speed <= V:
        return u
    direction = sign(xdot)
    return direction * min(u * direction, -min(U, (speed - V) / T))


@njit(cache=True)
def filter_step(x, xdot, r, r_prev, T, U, V):
    """One sample of the reference generator for one joint.

    Parameters
    ----------
    x, xdot : float
        Position and velocity at sample k.
    r, r_prev : float
        Target at samples k and k-1.
    T, U, V : float
        Sampling time and the acceleration and velocity bounds in force at sample k.

    Returns
    -------
    x_next, xdot_next, u : float
        Position and velocity at sample k+1 and the acceleration u_k held over [kT, (k+1)T).

    Examples
    --------
    >>> x, xdot, u = filter_step(0.0, 0.0, 1.0, 1.0, 0.01, 2.0, 1.0)
    >>> float(u), float(xdot), float(x)
    (2.0, 0.02, 0.0001)
    """
    u = published_acceleration(x, xdot, r, r_prev, T, U, V)
    u = speed_lowering_acceleration(u, xdot, T, U, V)
    xdot_next = xdot + T * u  # PAPER-NOTES 2: xdot_{k+1} = xdot_k + T u_k
    # PAPER-NOTES 2: x_{k+1} = x_k + T/2 (xdot_{k+1} + xdot_k)
    x_next = x + T / 2.0 * (xdot_next + xdot)
    return x_next, xdot_next, u


@njit(cache=True)
def step_joints(x, xdot, r, r_prev, T, U, V):
    """:func:`filter_step` on every joint: all arguments but T are float arrays (n,).

    Returns new arrays x_next, xdot_next, u, each (n,).
    """
    n = x.shape[0]
    x_next = np.empty(n)
    xdot_next = np.empty(n)
    u = np.empty(n)
    for i in range(n):
        x_next[i], xdot_next[i], u[i] = filter_step(x[i], xdot[i], r[i], r_prev[i], T, U[i], V[i])
    return x_next, xdot_next, u


@njit(cache=True)
def run_filter(x0, xdot0, targets, T, U, V):
    """Run the generator over a whole target sequence from the state x0, xdot0.

    Parameters
    ----------
    x0, xdot0 : ndarray, shape (n,)
        State at sample 0.
    targets, U, V : ndarray, shape (N, n)
        Target r_k and bounds in force at each step k. The target before sample 0 is taken equal
        to targets[0] (no derivative kick at the start).
    T : float
        Sampling time.

    Returns
    -------
    q, qd : ndarray, shape (N + 1, n)
        Samples 0..N (row k+1 is the result of step k).
    qdd : ndarray, shape (N, n)
        Acceleration u_k held over step k.
    """
    N, n = targets.shape
    q = np.empty((N + 1, n))
    qd = np.empty((N + 1, n))
    qdd = np.empty((N, n))
    q[0] = x0
    qd[0] = xdot0
    for i in range(n):
        r_prev = targets[0, i]
        for k in range(N):
            r = targets[k, i]
            q[k + 1, i], qd[k + 1, i], qdd[k, i] = filter_step(
                q[k, i], qd[k, i], r, r_prev, T, U[k, i], V[k, i]
            )
            r_prev = r
    return q, qd, qdd
