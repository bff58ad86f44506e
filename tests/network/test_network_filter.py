"""The "vb" noise estimator (docs/adaptive-filter.md) on streams whose truth is known, and the
pure functions of ``kalman`` it is built from."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import kalman as kf

S2 = 0.01  # the streams' noise variance
BASE = EMRANConfig.paper(error_threshold=0.1, rms_threshold=0.06, distance_threshold=0.5,
                         measurement_noise0=1e-3, process_noise0=1e-4)
VB = BASE.replace(noise_estimator="vb")


def stream(seed, N=6000, s2=S2):
    """x uniform on [-2, 2], f = sin 2x, a slow drift of amplitude 0.5, Gaussian noise s2."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (N, 1))
    drift = 0.5 * np.sin(2 * np.pi * np.arange(N) / 3000)
    return X, np.sin(2 * X[:, 0]), drift, rng.normal(0, np.sqrt(s2), N)


def test_vb_with_no_prediction_uncertainty_is_the_inverse_gamma_posterior():
    """rho = 1 and A = 0: beta = beta0 + sum e^2 / 2, alpha = alpha0 + N / 2 exactly."""
    e = np.random.default_rng(0).normal(size=(200, 2))
    alpha, beta = 1.0, np.array([0.5, 2.0])
    for ek in e:
        alpha, beta, R = kf.vb_measurement_noise(ek, np.zeros((2, 2)), alpha, beta, 1.0, 1e-12)
    assert alpha == 1.0 + 100.0
    np.testing.assert_allclose(beta, [0.5, 2.0] + 0.5 * np.sum(e**2, axis=0), rtol=1e-12)
    np.testing.assert_allclose(R, beta / alpha, rtol=1e-12)


def test_vb_posterior_terms_equal_a_direct_kalman_update():
    """e+ = R S^-1 e is y - H^T w+ and (A - A S^-1 A) is H^T P+ H of the same update."""
    rng = np.random.default_rng(1)
    nu, n = 5, 2
    H = rng.normal(size=(nu, n))
    M = rng.normal(size=(nu, nu))
    P = M @ M.T + np.eye(nu)
    e, r = rng.normal(size=n), np.array([0.3, 0.7])
    w, P_post = kf.ekf_update(np.zeros(nu), P, H, e, r)
    alpha, beta, _ = kf.vb_measurement_noise(e, H.T @ P @ H, 3.0, 3 * r, 1.0, 1e-12,
                                             iterations=1)
    # with alpha = 3, beta = 3r (and rho = 1) the first pass starts at R = r exactly
    e_post = e - H.T @ w
    np.testing.assert_allclose(beta, 3 * r + 0.5 * (e_post**2 + np.diag(H.T @ P_post @ H)),
                               rtol=1e-10)
    assert alpha == 3.5


@pytest.mark.parametrize("corr_sign", [1.0, -1.0])
def test_drift_test_moves_q_with_the_sign_of_the_lag_one_correlation(corr_sign):
    u_prev = np.array([1.0, -2.0])
    _, c1, q = kf.drift_test(corr_sign * u_prev, u_prev, 1.0, 0.0, 1e-4, 0.1, 0.1, 1e-9, 1.0)
    assert np.sign(c1) == corr_sign
    assert (q > 1e-4) == (corr_sign > 0)
    assert kf.drift_test(u_prev, u_prev, 1.0, 0.0, 0.9, 100.0, 1.0, 1e-9, 1.0)[2] == 1.0
    assert kf.drift_test(-u_prev, u_prev, 1.0, 0.0, 1e-8, 100.0, 1.0, 1e-9, 1.0)[2] == 1e-9


@pytest.mark.parametrize("seed", [0, 1])
def test_stationary_stream_gives_the_noise_to_r_and_almost_nothing_to_q(seed):
    X, f, _, v = stream(seed)
    net = EMRAN(1, 1, VB)
    r = []
    for k, (x, y) in enumerate(zip(X, f + v, strict=True)):
        net.learn_one(x, np.array([y]))
        if k >= len(X) - 1000:
            r.append(net.measurement_noise[0])
    assert abs(np.mean(r) / S2 - 1.0) < 0.2
    assert net.process_noise < 1e-2 * S2


def test_drifting_target_is_tracked_nearly_as_well_as_by_the_best_fixed_q():
    """Prequential error against the noiseless target over 3 seeds, against the fixed-q EKF
    (R = s2, the truth) whose q is chosen in hindsight from a grid; and against the paper's
    AEKF, which takes the noise for drift."""

    def error(cfg):
        sq = []
        for seed in range(3):
            X, f, drift, v = stream(seed)
            batch = EMRAN(1, 1, cfg).learn_many(X, (f + drift + v)[:, None])
            sq.append((batch.predictions[1000:, 0] - (f + drift)[1000:]) ** 2)
        return float(np.sqrt(np.mean(sq)))

    best = min(error(BASE.replace(adaptive=False, process_noise0=q, measurement_noise0=S2))
               for q in (1e-6, 1e-5, 3e-5, 1e-4, 1e-3))
    vb = error(VB)
    assert vb <= 1.2 * best
    assert vb < 0.5 * error(BASE)


def test_r_follows_a_step_in_the_noise_level_within_a_window():
    """The noise variance goes from s2 to 9 s2 at sample 3000; within 3 / (1 - rho) = 300
    samples r_hat is on the new level: within 10 % on average, 50 % everywhere."""
    X, f, _, v = stream(2)
    v = np.r_[v[:3000], 3.0 * v[3000:]]
    net = EMRAN(1, 1, VB)
    r = np.empty(len(X))
    for k, (x, y) in enumerate(zip(X, f + v, strict=True)):
        net.learn_one(x, np.array([y]))
        r[k] = net.measurement_noise[0]
    assert abs(r[2999] / S2 - 1.0) < 0.3
    after = r[3300:] / (9 * S2)
    assert abs(np.mean(after) - 1.0) < 0.1
    assert np.all(np.abs(after - 1.0) < 0.5)  # a window of ~100 samples: +-14 % one sigma


def test_ekf_update_refuses_a_non_finite_or_indefinite_s_as_documented():
    """S = R + H^T P- H (12) that is not finite raises FloatingPointError, saying so, before
    any factoring; one that is finite but not positive definite raises LinAlgError."""
    w, H, e = np.zeros(1), np.eye(1), np.array([1.0])
    with pytest.raises(FloatingPointError, match="^non-finite innovation covariance S$"):
        kf.ekf_update(w, np.array([[np.inf]]), H, e, np.array([1.0]))
    with pytest.raises(FloatingPointError, match="^non-finite innovation covariance S$"):
        kf.ekf_update(w, np.eye(1), H, e, np.array([np.nan]))
    with pytest.raises(np.linalg.LinAlgError):
        kf.ekf_update(w, np.eye(1), H, e, np.array([-2.0]))  # S = -1
