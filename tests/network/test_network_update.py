"""Parameter updates: winner-only EKF, full EKF vs a plain dense EKF, the AEKF, pruning."""

from fractions import Fraction

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network._state import N_Q, N_R

BACKENDS = ["c", "numpy"]


def build(cfg, bias, W, C, S, backend):
    """A learner holding the given neurons, each with covariance p0 I (as after growth)."""
    net = EMRAN(C.shape[1], W.shape[1], cfg, backend=backend)
    L = S.shape[0]
    v = net._v
    v["bias"][:], v["weights"][:L], v["centers"][:L], v["widths"][:L] = bias, W, C, S
    net._is[0] = L
    b = W.shape[1] + C.shape[1] + 1
    if cfg.winner_only:
        v["Pb"][:L] = cfg.p0 * np.eye(b)
    else:
        nu = W.shape[1] + L * b
        v["Pf"][:nu, :nu] = cfg.p0 * np.eye(nu)
    return net


def no_growth(**changes):
    return EMRANConfig.paper(error_threshold=1e9, pruning=False, **changes)


def three_neurons(rng, m=2, n=2):
    return (rng.normal(size=n), rng.normal(size=(3, n)),
            np.array([[0.0] * m, [1.0] * m, [-1.0] * m]), np.array([0.8, 0.9, 1.1]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_winner_update_changes_only_lambda0_and_the_winner(backend):
    rng = np.random.default_rng(0)
    net = build(no_growth(), *three_neurons(rng), backend)
    before = {k: v.copy() for k, v in net.state_arrays().items()}
    net.learn_one(np.array([0.9, 1.2]), np.array([0.3, -0.2]))  # nearest: neuron 1
    after = net.state_arrays()
    assert not np.array_equal(after["bias"], before["bias"])
    for key in ("weights", "centers", "widths", "P_blocks"):
        for z in (0, 2):
            np.testing.assert_array_equal(after[key][z], before[key][z])
        assert not np.array_equal(after[key][1], before[key][1])


def dense_gradient(x, bias, W, C, S):
    """d y_i / d w_j written out independently of emran.network.rbf."""
    n, m, L = bias.shape[0], x.shape[0], S.shape[0]
    rows = [np.eye(n)]
    for z in range(L):
        diff = x - C[z]
        phi = np.exp(-diff @ diff / S[z] ** 2)
        block = np.zeros((n + m + 1, n))
        for i in range(n):
            block[i, i] = phi
            block[n : n + m, i] = W[z, i] * phi * 2 * diff / S[z] ** 2
            block[n + m, i] = W[z, i] * phi * 2 * (diff @ diff) / S[z] ** 3
        rows.append(block)
    return np.vstack(rows)


@pytest.mark.parametrize("backend", BACKENDS)
def test_full_update_equals_a_plain_dense_ekf(backend):
    rng = np.random.default_rng(1)
    bias, W, C, S = three_neurons(rng)
    cfg = no_growth(winner_only=False, adaptive=False, measurement_noise0=0.05,
                    process_noise0=1e-3)
    net = build(cfg, bias, W, C, S, backend)
    w = np.concatenate([bias, np.hstack([W, C, S[:, None]]).ravel()])
    P = cfg.p0 * np.eye(w.shape[0])
    R = 0.05 * np.eye(2)
    for _ in range(5):
        x, y = rng.normal(size=2), rng.normal(size=2)
        b, blocks = w[:2], w[2:].reshape(3, 5)
        Wk, Ck, Sk = blocks[:, :2], blocks[:, 2:4], blocks[:, 4]
        y_hat = b + sum(Wk[z] * np.exp(-np.sum((x - Ck[z]) ** 2) / Sk[z] ** 2) for z in range(3))
        H = dense_gradient(x, b, Wk, Ck, Sk)
        Pm = P + 1e-3 * np.eye(w.shape[0])
        K = Pm @ H @ np.linalg.inv(R + H.T @ Pm @ H)
        w = w + K @ (y - y_hat)
        P = (np.eye(w.shape[0]) - K @ H.T) @ Pm
        step = net.learn_one(x, y)
        np.testing.assert_allclose(step.prediction, y_hat, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(net.bias, w[:2], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.hstack([net.weights, net.centers, net.widths[:, None]]),
                               w[2:].reshape(3, 5), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(net.covariance, P, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_aekf_two_steps_by_hand(backend):
    """No neurons: w = lambda_0, H = 1; l_v = l_eta = 3 windows seeded with r0, q0."""
    p0, r0, q0 = Fraction(1), Fraction(1, 2), Fraction(1, 4)
    cfg = no_growth(p0=1.0, measurement_noise0=0.5, process_noise0=0.25,
                    measurement_noise_window=3, process_noise_window=3,
                    measurement_noise_floor=1e-8, process_noise_floor=0.0)
    net = EMRAN(1, 1, cfg, backend=backend)
    w, P = Fraction(0), p0
    r_win, q_win = [r0, r0, r0], [q0, q0, q0]
    for k, y in enumerate((Fraction(2), Fraction(-1))):
        e = y - w
        q = sum(q_win) / 3  # this step's q
        Pm = P + q  # P- = P+ + q
        r_win[k] = max(e * e - Pm, Fraction(0))  # one-stage r_hat, then the window mean
        r = sum(r_win) / 3
        q_win[k] = max((e * e - P - r) / 1, Fraction(0))  # one-stage q_hat, H^T H = 1
        K = Pm / (r + Pm)
        w, P = w + K * e, (1 - K) * Pm
        net.learn_one(np.array([0.0]), np.array([float(y)]))
        assert net.bias[0] == pytest.approx(float(w), rel=1e-12)
        assert net.covariance[0, 0] == pytest.approx(float(P), rel=1e-12)
        assert net.measurement_noise[0] == pytest.approx(float(r), rel=1e-12)
        assert net.process_noise == pytest.approx(float(sum(q_win) / 3), rel=1e-12)
    # step 1: e = 2, P- = 5/4, r_hat = 11/4, r = 5/4, q_hat = 7/4: written out once
    assert r_win[0] == Fraction(11, 4) and q_win[0] == Fraction(7, 4)


@pytest.mark.parametrize("backend", BACKENDS)
def test_growth_pushes_nothing_into_the_noise_windows(backend):
    """PAPER-NOTES 5: only a non-growth step feeds the AEKF windows."""
    net = EMRAN(1, 1, EMRANConfig.paper(), backend=backend)
    step = net.learn_one(np.array([0.0]), np.array([1.0]))
    assert step.grew
    assert net._is[N_R] == 0 and net._is[N_Q] == 0  # window counters
    assert net.process_noise == 8e-3
    step = net.learn_one(np.array([0.0]), np.array([1.0]))  # no novelty: an update
    assert not step.grew
    assert net._is[N_R] == 1 and net._is[N_Q] == 1


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("winner_only", [True, False])
def test_pruning_after_xi_consecutive_low_observations(backend, winner_only):
    xi = 5
    cfg = EMRANConfig.paper(error_threshold=1e9, prune_window=xi, prune_threshold=0.01,
                            winner_only=winner_only, adaptive=False)
    bias = np.array([0.1])
    W = np.array([[1.0], [1.0], [0.5]])
    C = np.array([[0.0], [10.0], [0.5]])  # neuron 1 is far: |o_1| / max |o| ~ e^-100
    S = np.array([1.0, 1.0, 1.0])
    net = build(cfg, bias, W, C, S, backend)
    twin = build(cfg.replace(pruning=False), bias, W, C, S, backend)
    x = np.array([0.0])
    for _ in range(xi - 1):
        y = net.predict_one(x) + 0.01
        assert net.learn_one(x, y).pruned == 0
        twin.learn_one(x, y)
    assert net.n_neurons == 3  # low for xi - 1 observations: survives
    y = net.predict_one(x) + 0.01
    step = net.learn_one(x, y)
    twin.learn_one(x, y)
    assert step.pruned == 1 and step.n_neurons == 2
    np.testing.assert_array_equal(net.centers, twin.centers[[0, 2]])
    np.testing.assert_array_equal(net.weights, twin.weights[[0, 2]])
    keep = np.r_[0, 1 + np.arange(3), 1 + 2 * 3 + np.arange(3)]  # lambda_0, neurons 0 and 2
    np.testing.assert_array_equal(net.covariance, twin.covariance[np.ix_(keep, keep)])


def test_a_rising_output_resets_the_low_counter():
    from emran.network import pruning

    counts = np.array([4, 4])
    counts = pruning.update_low_counts(counts, np.array([[0.001], [0.5]]), 0.01)
    np.testing.assert_array_equal(counts, [5, 0])
    np.testing.assert_array_equal(pruning.neurons_to_prune(counts, 5), [0])
