"""EKF update of a parameter (sub)vector (11)-(13), (16)-(19); AEKF noise estimates (20)-(21).

The filter is written in predict/update form (PAPER-NOTES 5): the stored covariance is the
posterior P+, each update step first forms the prior P- = P+ + q I with this step's process
noise q, which for a constant q is the same filter as (11)-(13). Shapes: ``w`` (nu,),
``P`` (nu, nu), ``H`` (nu, n), ``e`` (n,), ``r`` (n,) the diagonal of R.

The posterior is computed as P+ = P- - V^T V with V = L^-1 (P- H)^T and S = L L^T, the
standard form (I - K H^T) P- expressed through one Cholesky factor, then symmetrised. We
chose this over the Joseph form because it costs O(nu^2 n) instead of O(nu^3) (the full
MRAN update has nu in the hundreds), the Cholesky factor of S is needed anyway for the gain,
and V^T V is the only floating-point asymmetry source, which the symmetrisation removes;
the measurement-noise floor keeps S positive definite and the tests check that P stays
positive definite over long runs.
"""

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular

from emran.network._state import VB_ITERATIONS


def prior_covariance(P_post, process_noise):
    """P- = P+ + q I (the sigma_eta^2 I term of (13), (19), PAPER-NOTES 5).

    >>> prior_covariance(np.eye(2), 0.5)
    array([[1.5, 0. ],
           [0. , 1.5]])
    """
    return P_post + process_noise * np.eye(P_post.shape[0])


def ekf_update(w, P_prior, H, e, r):
    """One EKF measurement update; returns ``(w+, P+)``.

    Raises FloatingPointError when S is not finite and LinAlgError when it is not positive
    definite (the learner then restores its state).

    >>> w, P = ekf_update(np.zeros(1), np.eye(1), np.eye(1), np.array([1.0]), np.array([1.0]))
    >>> w, P
    (array([0.5]), array([[0.5]]))
    """
    U = P_prior @ H  # P- H, (nu, n)
    S = np.diag(r) + H.T @ U  # (12) S = R + H^T P- H
    if not np.isfinite(S).all():  # an overflowed P- or H: refused as the compiled step does
        raise FloatingPointError("non-finite innovation covariance S")
    L, _ = cho_factor(S, lower=True, check_finite=False)
    V = solve_triangular(L, U.T, lower=True, check_finite=False)  # L^-1 (P- H)^T
    a = solve_triangular(L, e, lower=True, check_finite=False)  # L^-1 e
    w_post = w + V.T @ a  # (11) w += K e with K = P- H S^-1 = V^T L^-1
    P_post = P_prior - V.T @ V  # (13) P+ = (I - K H^T) P- = P- - P- H S^-1 H^T P-
    return w_post, 0.5 * (P_post + P_post.T)


def measurement_noise_one_stage(e, H, P_prior, floor):
    """One-stage estimates r_hat_i = max(e_i^2 - H_i^T P- H_i, floor) of (21), shape (n,).

    PAPER-NOTES 5.1: the prior P- already holds this step's process noise, so it is not
    added a second time as the paper's formula would.

    >>> measurement_noise_one_stage(np.array([2.0]), np.eye(1), np.eye(1), 1e-8)
    array([3.])
    """
    hph = np.einsum("ji,jk,ki->i", H, P_prior, H)  # H_i^T P- H_i
    return np.maximum(e**2 - hph, floor)  # (21)


def process_noise_one_stage(e, H, P_post, r, floor):
    """One-stage estimate of (20): mean_i max((e_i^2 - H_i^T P+ H_i - r_i) / H_i^T H_i, floor).

    ``P_post`` is the posterior of the previous step (before this step's prior) and ``r`` the
    smoothed measurement noise just updated (PAPER-NOTES 5.2).

    >>> process_noise_one_stage(np.array([3.0]), np.eye(1), np.eye(1), np.array([1.0]), 0.0)
    7.0
    """
    hph = np.einsum("ji,jk,ki->i", H, P_post, H)  # H_i^T P+ H_i
    hh = np.sum(H * H, axis=0)  # H_i^T H_i
    return float(np.mean(np.maximum((e**2 - hph - r) / hh, floor)))  # (20)


def push(ring, count, value):
    """Store ``value`` at slot ``count mod l`` of a ring buffer (axis 0); returns count + 1."""
    ring[count % ring.shape[0]] = value
    return count + 1


def window_mean(ring):
    """Exact mean of the last l one-stage estimates held in a full ring buffer (PAPER-NOTES 4).

    The buffer is seeded with the initial value (sigma_v^2(0) or sigma_eta^2(0)), so it always
    holds l values. The paper's recursions print off-by-ones: (21) keeps l_v values but divides
    by l_v + 1, (20) keeps l_eta - 1 values and divides by (l_eta + 1) n; the derivation from
    "the mean of the last l one-stage estimates" gives this exact mean (PAPER-NOTES 4).

    >>> window_mean(np.array([[1.0, 2.0], [3.0, 4.0]]))
    array([2., 3.])
    """
    return np.sum(ring, axis=0) / ring.shape[0]


# --------------------------------------------------------------------------- "vb" estimator
# A departure from (20)-(21) (PAPER-NOTES 16, docs/adaptive-filter.md): R by the variational-
# Bayes adaptive Kalman filter of Sarkka and Nummenmaa (IEEE TAC 2009), q by a whiteness test
# on the innovations. R_i ~ InvGamma(alpha, beta_i) (one alpha for all outputs: each output
# sees one sample a step).


def vb_measurement_noise(e, A, alpha, beta, rho, floor, iterations=VB_ITERATIONS):
    """One VB step for the diagonal R; returns ``(alpha+, beta+, R)``.

    ``A`` = H^T P- H (n, n) is the prior's predicted output covariance of this step. Predict
    (Sarkka and Nummenmaa's heuristic dynamics, forgetting ``rho``): alpha- = rho (alpha - 1)
    + 1, beta- = rho beta. Update, ``iterations`` fixed-point passes starting at
    R = beta- / alpha-:

        S = R + A,  e+ = R S^-1 e (the residual after the update),
        (H^T P+ H)_ii = (A - A S^-1 A)_ii,
        beta_i = beta-_i + (e+_i^2 + (H^T P+ H)_ii) / 2,  alpha = alpha- + 1/2,  R = beta / alpha.

    Every R_i is kept >= ``floor`` (S stays positive definite).

    >>> a, b, R = vb_measurement_noise(np.array([1.0]), np.array([[1.0]]), 1.0,
    ...                                np.array([1.0]), 1.0, 1e-8, iterations=1)
    >>> a, b, R  # S = 2, e+ = 0.5, A+ = 0.5: beta = 1 + (0.25 + 0.5) / 2
    (1.5, array([1.375]), array([0.91666667]))
    """
    alpha_prior = rho * (alpha - 1.0) + 1.0
    beta_prior = rho * beta
    alpha_post = alpha_prior + 0.5
    R = np.maximum(beta_prior / alpha_prior, floor)
    for _ in range(iterations):
        L, _ = cho_factor(np.diag(R) + A, lower=True)
        e_post = R * cho_solve((L, True), e)
        a_post = np.diag(A) - np.einsum("ik,ki->i", A, cho_solve((L, True), A))
        beta = beta_prior + 0.5 * (e_post**2 + a_post)
        R = np.maximum(beta / alpha_post, floor)
    return alpha_post, beta, R


def whitened_innovation(e, S):
    """u = L^-1 e with S = L L^T: N(0, I) and white in time when the filter is consistent."""
    return solve_triangular(np.linalg.cholesky(S), e, lower=True)


def drift_test(u, u_prev, c0, c1, q, gain, smoothing, q_min, q_max):
    """Move q by the innovations' lag-one correlation; returns ``(c0, c1, q_next)``.

    c0 and c1 are exponentially weighted means (factor ``smoothing``) of u_k^T u_k / n and
    u_k^T u_{k-1} / n, rho_1 = c1 / c0 their correlation. A filter whose q is too small lags a
    drifting target and its innovations are positively correlated; one whose q is too large
    chases the noise and they are negatively correlated; at the right q they are white
    (Mehra 1970). So log q += gain * rho_1, clipped to [q_min, q_max].

    >>> c0, c1, q = drift_test(np.array([1.0]), np.array([1.0]), 1.0, 0.0, 1e-4, 1.0, 0.5,
    ...                        1e-12, 1.0)
    >>> c0, c1, round(q / 1e-4, 6)  # rho_1 = 0.5: q grows by e^0.5
    (1.0, 0.5, 1.648721)
    """
    n = u.shape[0]
    c0 = (1.0 - smoothing) * c0 + smoothing * float(u @ u) / n
    c1 = (1.0 - smoothing) * c1 + smoothing * float(u @ u_prev) / n
    corr = c1 / c0 if c0 > 0.0 else 0.0
    return c0, c1, float(min(max(q * np.exp(gain * corr), q_min), q_max))
