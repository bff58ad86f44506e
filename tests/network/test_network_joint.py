"""The joint output-weight filter (PAPER-NOTES 22) and the q ceiling relative to R."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import _state


def stream(seed, N, m, n):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (N, m))
    Y = np.c_[[np.sin(X.sum(1) + i) for i in range(n)]].T + 0.01 * rng.normal(size=(N, n))
    return X, Y


JOINT = EMRANConfig.paper(joint_output_weights=True, linear_tail=True, prune_window=5,
                          prune_threshold=0.05)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_joint_block_is_recursive_least_squares_on_the_hidden_outputs(backend):
    """Growth off (at the cap), constant R, q = 0 and the centre-width blocks at 0 (so the
    centres and widths stay where they are): the joint block over [lambda_0, A, lambda_z]
    is recursive least squares on the regressors [1, x, phi_z(x)], so after N samples its
    mean and covariance are the ridge solution with the block's starting prior, computed here
    by hand."""
    rng = np.random.default_rng(3)
    m, n, r = 2, 2, 0.05
    cfg = EMRANConfig.paper(joint_output_weights=True, linear_tail=True, adaptive=False,
                            process_noise0=0.0, measurement_noise0=r, p0=0.5, max_neurons=3,
                            error_threshold=0.0, rms_threshold=0.0, distance_threshold=0.1,
                            pruning=False)
    net = EMRAN(m, n, cfg, backend=backend)
    while net.n_neurons < 3:
        x = rng.uniform(-1, 1, m)
        net.learn_one(x, np.sin(x))
    v, nl = net._v, n * (1 + m)
    no = nl + 3 * n
    v["Pb"][:3] = 0.0
    theta0 = np.r_[v["linear"], v["weights"][:3].ravel()]
    prior = v["P0"][:no, :no].copy()
    centers, widths = net.centers, net.widths
    X = rng.uniform(-1, 1, (150, m))
    Y = np.c_[np.sin(X[:, 0]) + X[:, 1], X[:, 0] * X[:, 1]]
    net.partial_fit(X, Y)
    np.testing.assert_array_equal(net.centers, centers)
    np.testing.assert_array_equal(net.widths, widths)
    info = np.linalg.inv(prior)
    target = info @ theta0
    for x, y in zip(X, Y, strict=True):
        phi = np.exp(-((x - centers) ** 2).sum(1) / widths**2)
        # H (no, n): dy/dlambda_0 = I, dy_i/dA_ij = x_j, dy/dlambda_z = phi_z I
        H = np.vstack([np.eye(n), np.kron(np.eye(n), x[:, None]), np.kron(phi[:, None],
                                                                           np.eye(n))])
        info += H @ H.T / r
        target += H @ y / r
    theta = np.linalg.solve(info, target)
    np.testing.assert_allclose(np.r_[net.bias, net.tail.ravel(), net.weights.ravel()], theta,
                               rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(v["P0"][:no, :no], np.linalg.inv(info), rtol=1e-9, atol=1e-12)


def test_covariance_puts_the_joint_block_at_the_output_weights():
    """In w of (10) the joint block's entries sit at lambda_0, A and every lambda_z; a
    neuron's [c_z, beta_z] block beside its own rows; no lambda_z-c_z cross term."""
    X, Y = stream(1, 200, 2, 1)
    net = EMRAN(2, 1, JOINT.replace(overlap=1.0, distance_threshold=1.0)).partial_fit(X, Y)
    L, nl, b = net.n_neurons, 3, 4
    assert L >= 2
    P = net.covariance
    lam = [nl + z * b for z in range(L)]  # the lambda_z positions (n = 1)
    own = [np.arange(nl + z * b + 1, nl + (z + 1) * b) for z in range(L)]
    out = np.r_[np.arange(nl), lam]
    np.testing.assert_array_equal(P[np.ix_(out, out)], net._v["P0"][: out.size, : out.size])
    cross = P[np.ix_(lam, lam)] - np.diag(np.diagonal(P)[lam])
    assert cross.any()  # cross terms between the units' output weights are kept
    for z in range(L):
        np.testing.assert_array_equal(P[np.ix_(own[z], own[z])], net._v["Pb"][z])
        assert not P[np.ix_(out, own[z])].any()
    np.linalg.cholesky(P)


@pytest.mark.parametrize("cap", [None, 6])
def test_learn_many_is_bit_identical_to_the_learn_one_loop(cap):
    """With growth past the initial capacity (cap None: the buffers are enlarged) and with
    pruning; the state and the per-row results are the same bits."""
    cfg = EMRANConfig.paper(joint_output_weights=True, linear_tail=True, noise_estimator="vb",
                            max_neurons=cap, prune_window=20, prune_threshold=0.05)
    X, Y = stream(2, 1500, 2, 2)
    a, b = EMRAN(2, 2, cfg), EMRAN(2, 2, cfg)
    batch = a.learn_many(X, Y)
    steps = [b.learn_one(x, y) for x, y in zip(X, Y, strict=True)]
    assert batch.n_neurons.max() > (16 if cap is None else cap - 1)
    assert batch.pruned.sum() > 0
    np.testing.assert_array_equal(a._fs, b._fs)
    np.testing.assert_array_equal(a._is, b._is)
    np.testing.assert_array_equal(batch.predictions, [s.prediction for s in steps])
    np.testing.assert_array_equal(batch.n_neurons, [s.n_neurons for s in steps])
    np.testing.assert_array_equal(a.predict_many(X[:50]), [b.predict_one(x) for x in X[:50]])


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_joint_files_continue_bit_identically(tmp_path, backend):
    X, Y = stream(4, 400, 2, 1)
    a = EMRAN(2, 1, JOINT, seed=2, backend=backend).partial_fit(X[:200], Y[:200])
    a.save(tmp_path / "net.npz")
    with np.load(tmp_path / "net.npz") as f:
        L = a.n_neurons
        assert f["P_lambda0"].shape == (3 + L, 3 + L) and f["P_blocks"].shape == (L, 3, 3)
    b = EMRAN.load(tmp_path / "net.npz", backend=backend)
    assert b.config == a.config
    pa, pb = a.learn_many(X[200:], Y[200:]), b.learn_many(X[200:], Y[200:])
    np.testing.assert_array_equal(pa.predictions, pb.predictions)
    sa, sb = a.state_arrays(), b.state_arrays()  # the state (capacity slots beyond L are not)
    assert sa.keys() == sb.keys()
    for key in sa:
        np.testing.assert_array_equal(sa[key], sb[key], err_msg=key)


@pytest.mark.parametrize("changes", [dict(winner_only=False), dict(update_rule="lms",
                                                                    adaptive=False)])
def test_joint_block_needs_the_winner_strategy_filter(changes):
    with pytest.raises(ValueError, match="joint_output_weights"):
        EMRANConfig.paper(joint_output_weights=True, **changes)


@pytest.mark.parametrize("field,value", [("joint_output_weights", 1),
                                         ("process_noise_ratio", 0.0),
                                         ("process_noise_ratio", -1e-3),
                                         ("process_noise_ratio", float("nan")),
                                         ("process_noise_ratio", "0.1")])
def test_new_fields_reject_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        EMRANConfig.online(**{field: value})


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_q_stays_below_its_ratio_to_r_and_reaches_it(backend):
    """A drifting target with a fast drift test drives q up: it stops at kappa^2 times the
    mean R the filter holds after the step (and below p0), never above."""
    kappa2 = 1e-3
    cfg = EMRANConfig.online(process_noise_ratio=kappa2, drift_gain=1.0)
    rng = np.random.default_rng(7)
    N = 800 if backend == "numpy" else 3000
    X = rng.uniform(-2, 2, (N, 1))
    Y = np.sin(2 * X) + np.sin(2 * np.pi * np.arange(N) / 500)[:, None] \
        + 0.1 * rng.normal(size=(N, 1))
    net = EMRAN(1, 1, cfg, backend=backend)
    at_ceiling = 0
    for x, y in zip(X, Y, strict=True):
        net.learn_one(x, y)
        ceiling = min(kappa2 * float(np.mean(net.measurement_noise)), cfg.p0)
        assert net.process_noise <= ceiling * (1 + 1e-12)
        at_ceiling += net.process_noise >= ceiling * (1 - 1e-12)
    assert at_ceiling > N // 4


def test_process_noise_ratio_off_keeps_the_previous_filter():
    """None (the default) is the estimator without the ceiling: the same bits as before it
    existed, here checked against a ratio too large to bind."""
    X, Y = stream(8, 600, 2, 1)
    base = EMRANConfig.paper(noise_estimator="vb", drift_gain=1.0)
    a = EMRAN(2, 1, base).partial_fit(X, Y)
    b = EMRAN(2, 1, base.replace(process_noise_ratio=1e300)).partial_fit(X, Y)
    end = int(a._is[_state.OFF_CFGF])
    np.testing.assert_array_equal(a._fs[:end], b._fs[:end])
    assert a.process_noise == b.process_noise
