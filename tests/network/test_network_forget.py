"""``EMRAN.forget``: P+ <- P+ + a I on the output weights' rows, nothing else (PAPER-NOTES 33)."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig

MODES = {
    "winner": EMRANConfig.online(),
    "winner, joint output block": EMRANConfig.trajectory(),
    "winner, tail per output": EMRANConfig.online(tail_per_output=True),
    "full": EMRANConfig.mran(linear_tail=True, max_neurons=30),
}


def trained(config, backend="c", rows=300):
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (rows, 2))
    Y = np.c_[np.sin(3 * X[:, 0]) * X[:, 1], np.cos(2 * X[:, 1])]
    return EMRAN(2, 2, config, seed=0, backend=backend).partial_fit(X, Y), X, Y


def output_rows(net):
    """Where lambda_0, A and each lambda_z sit in w (the linear part first), by hand: the
    linear part is n (1 + mt) long with the tail (mt = m, or m + m (m + 1) / 2 with the
    quadratic tail), then each neuron's block [lambda_z (n), c_z (m), beta_z]."""
    n, m = net.n_outputs, net.n_inputs
    mt = m if net.config.tail_degree == 1 else m + m * (m + 1) // 2
    nl = n * (1 + mt) if net.config.linear_tail else n
    b = n + m + 1
    return np.r_[np.arange(nl), [nl + z * b + i for z in range(net.n_neurons)
                                 for i in range(n)]]


@pytest.mark.parametrize("mode", MODES)
def test_forget_adds_the_amount_to_the_output_weights_variances_and_nothing_else(mode):
    net, _, _ = trained(MODES[mode])
    assert net.n_neurons >= 2
    before, centres, widths = net.covariance, net.centers, net.widths
    net.forget(0.25)
    added = net.covariance - before
    expected = np.zeros_like(added)
    rows = output_rows(net)
    expected[rows, rows] = 0.25
    np.testing.assert_allclose(added, expected, rtol=0, atol=1e-12)  # (P + a) - P rounds
    np.testing.assert_array_equal(added[expected == 0], 0.0)  # the rest untouched, exactly
    np.testing.assert_array_equal(net.centers, centres)
    np.testing.assert_array_equal(net.widths, widths)


@pytest.mark.parametrize("mode", MODES)
def test_after_forgetting_both_backends_learn_the_same(mode, tmp_path):
    """forget writes the shared state, so the compiled step and the numpy reference go on from
    the same numbers (one learner's file loaded by each)."""
    trained(MODES[mode], rows=150)[0].save(tmp_path / "net.npz")
    nets = [EMRAN.load(tmp_path / "net.npz", backend=b) for b in ("c", "numpy")]
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (50, 2))
    Y = np.c_[np.sin(3 * X[:, 0]) * X[:, 1] + 0.5, np.cos(2 * X[:, 1])]
    for net in nets:
        net.forget(0.1)
        net.partial_fit(X, Y)
    np.testing.assert_allclose(nets[0].covariance, nets[1].covariance, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(nets[0].predict(X), nets[1].predict(X), rtol=1e-9, atol=1e-12)


def test_forgetting_lets_the_weights_follow_a_step_that_the_prior_data_outweighs():
    """After 2000 samples of y = 0 the filter's gain is about 1 / 2000; forgetting 0.1 brings it
    back, and 50 samples of y = 1 move the bias most of the way (without: a few per cent)."""
    cfg = EMRANConfig.trajectory(error_threshold=1e12)  # the linear part alone
    x = np.zeros((2000, 1))
    bias = []
    for amount in (None, 0.1):
        net = EMRAN(1, 1, cfg).partial_fit(x, np.zeros((2000, 1)))
        if amount is not None:
            net.forget(amount)
        net.partial_fit(x[:50], np.ones((50, 1)))
        bias.append(float(net.bias[0]))
    assert bias[0] < 0.05 < 0.8 < bias[1] < 1.0


@pytest.mark.parametrize("amount", [-0.1, float("nan"), float("inf"), True, "0.1", None])
def test_forget_refuses_an_amount_that_is_not_a_finite_number_at_least_zero(amount):
    net, _, _ = trained(EMRANConfig.online(), rows=50)
    before = net.covariance
    with pytest.raises(ValueError, match="amount: expected a finite number >= 0"):
        net.forget(amount)
    np.testing.assert_array_equal(net.covariance, before)


def test_an_lms_learner_has_no_covariance_to_forget():
    net = EMRAN(1, 1, EMRANConfig.ran())
    with pytest.raises(ValueError, match="forget: the 'lms' update rule"):
        net.forget(0.1)
