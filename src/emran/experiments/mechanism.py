"""Why the standard SMC's error with the payload is what it is: the law's own error dynamics.

With no estimate (n_hat = 0) and the loop inside the sector, (29)-(31) leave
sigma(k+1) = T n(k), so s(k+1) = alpha s(k) + T n(k), and the tracking error pi = q - q_d obeys
pi(k+1) = Lambda pi(k) + s(k) (27)-(28). For a constant n the steady error is
T n / ((1 - alpha)(1 - lambda)) per joint (PAPER-NOTES 4). :func:`steady_error` compares that
prediction, from the n(k) the run measured, with the error the run had.
"""

from __future__ import annotations

import numpy as np

from emran.metrics import iae

__all__ = ["error_recursion", "rest_window", "steady_error", "steady_gain"]

REST_SPEED = 1e-9
"""rad/s below which the reference is at rest (its generator's round-off)."""


def steady_gain(lambdas, alpha: float, dt: float) -> np.ndarray:
    """T / ((1 - alpha)(1 - lambda_j)) per joint (s): the steady error (rad) per rad/s of a
    constant n(k) of (25) (n is T times the unmodelled acceleration, so the error per rad/s^2 of
    it is T^2 / ((1 - alpha)(1 - lambda_j))).

    >>> steady_gain([0.92, 0.91], 0.95, 0.01).round(4)
    array([2.5   , 2.2222])
    """
    lam = np.asarray(lambdas, dtype=float)
    # the fixed point of the recursion above for a constant n (PAPER-NOTES 4)
    return dt / ((1.0 - alpha) * (1.0 - lam))


def error_recursion(n: np.ndarray, lambdas, alpha: float, dt: float) -> np.ndarray:
    """pi(k) of s(k+1) = alpha s(k) + T n(k), pi(k+1) = Lambda pi(k) + s(k), from rest.

    ``n`` (N, joints) is n(k); returns pi (N, joints).

    >>> error_recursion(np.ones((3, 1)), [0.5], 0.5, 0.1)[:, 0].round(3)
    array([0. , 0. , 0.1])
    """
    n = np.asarray(n, dtype=float)
    lam = np.asarray(lambdas, dtype=float)
    s = np.zeros(n.shape[1])
    pi = np.zeros_like(n)
    for k in range(n.shape[0] - 1):
        pi[k + 1] = lam * pi[k] + s  # (27)-(28) pi(k+1) = Lambda pi(k) + s(k)
        s = alpha * s + dt * n[k]  # (29), (34) with n_hat = 0: s(k+1) = alpha s(k) + T n(k)
    return pi


def rest_window(qd_ref: np.ndarray, start: int) -> slice:
    """The second half of the longest stretch, from sample ``start`` on, where the reference is
    at rest on every joint (the error has settled to its steady value there).

    >>> rest_window(np.array([[1.0], [0.0], [0.0], [0.0], [0.0], [1.0]]), 0)
    slice(3, 5, None)
    """
    rest = np.all(np.abs(np.asarray(qd_ref)[start:]) < REST_SPEED, axis=1)
    best, best_len, i = (0, 0), 0, 0
    while i < rest.size:
        if rest[i]:
            j = i
            while j < rest.size and rest[j]:
                j += 1
            if j - i > best_len:
                best, best_len = (i, j), j - i
            i = j
        else:
            i += 1
    if best_len < 2:
        raise ValueError("qd_ref: the reference never rests for two samples")
    lo, hi = best
    return slice(start + lo + (hi - lo) // 2, start + hi)


def steady_error(result, lambdas, alpha: float, dt: float, start: int) -> dict:
    """The standard SMC's steady error on the reference's longest rest after ``start``: predicted
    by T n / ((1 - alpha)(1 - lambda)) from the mean n(k) there, and simulated (mean of
    q - q_d there), both in deg; plus the IAE (40) of the recursion driven by the measured n(k)
    beside the simulated one, in deg*s."""
    window = rest_window(result.qd_ref, start)
    n = np.nan_to_num(np.asarray(result.n, dtype=float))[1:]   # result.n[k] is n(k-1)
    n_mean = n[window.start - 1:window.stop - 1].mean(axis=0)
    gain = steady_gain(lambdas, alpha, dt)
    pi = error_recursion(n, lambdas, alpha, dt)
    return {
        "window_s": [float(window.start * dt), float(window.stop * dt)],
        "n_mean": [float(v) for v in n_mean],
        "gain_s": [float(v) for v in gain],
        "predicted_deg": [float(v) for v in np.degrees(gain * n_mean)],
        "simulated_deg": [float(v) for v in
                          np.degrees(result.tracking_error[window].mean(axis=0))],
        "recursion_iae": [float(v) for v in iae(pi, dt)],
        "simulated_iae": [float(v) for v in iae(result.tracking_error, dt)],
    }
