"""The learner's step at the edges its conditions draw, by hand, on both backends.

Each case sits exactly on a boundary of the step: a strict inequality met with equality (the
novelty tests (4)-(6), the pruning ratio (15)), a tie between two winners (6), a lone neuron
whose output underflows to 0, a whitened innovation of 0 in the "vb" drift test, and a noise
window that overflows. They were written for the mutants of the compiled step (then numba, now
the C of ``export/c/emran_net.c``) that survived the branch-by-branch comparison with the numpy
reference (docs/mutation.md), whose streams never land on a boundary; ``tools/mutation.sh
c-learner`` runs them.
"""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig

BACKENDS = ["c", "numpy"]


def arrays(net):
    """The whole state as named copies (the saved format's arrays)."""
    return {k: v.copy() for k, v in net.state_arrays().items()}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("error_threshold, grows", [(1.0, False), (0.999, True)])
def test_growth_needs_an_error_strictly_above_e1(backend, error_threshold, grows):
    # from an empty network e = y and ||y|| = sqrt(0.36 + 0.64) = 1 exactly in doubles
    config = EMRANConfig.paper(error_threshold=error_threshold, rms_threshold=0.01)
    net = EMRAN(1, 2, config, backend=backend)
    assert net.learn_one([0.0], [0.6, 0.8]).grew is grows


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("x, grows", [(0.5, False), (0.5000000000000001, True)])
def test_growth_needs_a_distance_strictly_above_e3(backend, x, grows):
    # a neuron at 0 (8); d = |x - 0| against E3 = 0.5, the error far above E1 and E2
    config = EMRANConfig.paper(error_threshold=1e-3, rms_threshold=1e-3,
                               distance_threshold=0.5)
    net = EMRAN(1, 1, config, backend=backend)
    assert net.learn_one([0.0], [1.0]).grew
    assert net.learn_one([x], [50.0]).grew is grows


@pytest.mark.parametrize("backend", BACKENDS)
def test_relative_thresholds_grow_nothing_before_the_inputs_spread(backend):
    # the same input again and again: its running spread, hence E3 = k s, is 0 (PAPER-NOTES
    # 20), and no distance is "far enough" - not even the empty network's infinite one
    config = EMRANConfig.online()
    net = EMRAN(2, 1, config, backend=backend)
    for _ in range(4):
        assert not net.learn_one([0.3, -0.2], [5.0]).grew
    assert net.n_neurons == 0
    # the thresholds come from the statistics before the sample: the first other input
    # gives the spread, the one after it can grow
    assert not net.learn_one([0.9, 0.4], [5.0]).grew
    assert net.learn_one([0.9, 0.4], [5.0]).grew


@pytest.mark.parametrize("backend", BACKENDS)
def test_of_two_equidistant_centres_the_first_is_the_winner(backend):
    # centres at exactly -1 and +1 (8); x = 0 is at d^2 = 1 from both: the winner of the
    # update (16)-(19) is the first, as numpy's argmin picks it
    config = EMRANConfig.paper(error_threshold=1e-3, rms_threshold=1e-3, distance_threshold=0.9,
                               overlap=1.0, max_neurons=2, pruning=False)
    net = EMRAN(1, 1, config, backend=backend)
    assert net.learn_one([-1.0], [1.0]).grew and net.learn_one([1.0], [1.0]).grew
    centers, widths = net.centers, net.widths
    step = net.learn_one([0.0], [3.0])
    assert not step.grew
    assert net.centers[1, 0] == centers[1, 0] and net.widths[1] == widths[1]
    assert net.centers[0, 0] != centers[0, 0] and net.widths[0] != widths[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_lone_neuron_whose_output_underflows_is_pruned(backend):
    # one neuron, then inputs so far that exp(-d^2 / beta^2) is 0: every output of (2) is 0,
    # the peak is 0 and (15) counts the neuron low; after xi = 3 such samples it goes
    config = EMRANConfig.paper(max_neurons=1, prune_window=3)
    net = EMRAN(1, 1, config, backend=backend)
    assert net.learn_one([0.0], [1.0]).grew
    pruned = [net.learn_one([1e3], [0.1]).pruned for _ in range(3)]
    assert pruned == [0, 0, 1] and net.n_neurons == 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_pruning_ratio_must_be_strictly_below_delta(backend):
    # a lone neuron is its own peak: its ratio (15) is 1, and with delta = 1 it is never low
    config = EMRANConfig.paper(max_neurons=1, prune_window=2, prune_threshold=1.0)
    net = EMRAN(1, 1, config, backend=backend)
    assert net.learn_one([0.0], [1.0]).grew
    for x in np.linspace(-0.1, 0.1, 6):
        assert net.learn_one([x], [1.0]).pruned == 0
    assert net.n_neurons == 1


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_first_innovation_of_zero_leaves_the_drift_test_at_rest(backend):
    """y = 0 to an empty network: e = 0, so the whitened innovation u is 0, the running lag-one
    moment c1 = lambda u_k^T u_k-1 / n stays 0 and c0 decays from its start, 1, to 1 - lambda:
    rho_1 = c1 / c0 = 0, no evidence of drift, and q keeps its value; the learner goes on."""
    config = EMRANConfig.paper(noise_estimator="vb")
    net = EMRAN(1, 2, config, backend=backend)
    q0 = net.process_noise
    step = net.learn_one([0.0], [0.0, 0.0])
    assert not step.grew and np.all(step.error == 0.0)
    assert net.process_noise == q0
    rng = np.random.default_rng(0)
    for x in rng.uniform(-1, 1, 30):
        net.learn_one([x], [np.sin(3 * x), np.cos(3 * x)])
    assert np.isfinite(net.process_noise) and net.n_neurons > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_noise_window_that_overflows_is_refused_whole(backend):
    """Two targets 1e154 off: each error squared, 1e308, is finite, and the first enters the
    measurement-noise window (21); the second would make the window's sum overflow, R = inf.
    That step is refused, ArithmeticError, with every window, counter and parameter as before
    (a filter fed R = inf would otherwise take a zero gain and keep the overflowed window)."""
    config = EMRANConfig.paper(max_neurons=3)
    net = EMRAN(1, 1, config, backend=backend)
    rng = np.random.default_rng(1)
    for x in rng.uniform(-1, 1, 40):
        net.learn_one([x], [np.sin(3 * x)])
    x = net.centers[0]
    net.learn_one(x, net.predict_one(x) + 1e154)  # accepted: the window's sum is finite
    before, ist = arrays(net), net.kernel_buffers()[1].copy()
    with pytest.raises(ArithmeticError, match="state is unchanged"):
        net.learn_one(x, net.predict_one(x) + 1e154)
    after = arrays(net)
    for key in before:
        np.testing.assert_array_equal(after[key], before[key], err_msg=key)
    np.testing.assert_array_equal(net.kernel_buffers()[1], ist)


def _exact_square_root(value):
    """A double e with e * e == value exactly, searched near sqrt(value); None if none."""
    e = np.sqrt(value)
    for _ in range(64):
        e = np.nextafter(e, 0.0)
    for _ in range(128):
        if e * e == value:
            return float(e)
        e = np.nextafter(e, np.inf)
    return None


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_gate_rejects_only_a_statistic_strictly_above_its_bound(backend):
    """An empty network with one output: the gate's subproblem is lambda_0 alone, H = 1, and
    S = r + p0 + q = 0.5 + 0.25 + 0.25 = 1 exactly, so e^T S^-1 e = e * e. A target whose
    square is the chi-square bound exactly passes; the next double above it is gated."""
    from scipy.stats import chi2

    for probability in (0.9, 0.95, 0.99, 0.8, 0.75, 0.6):
        e = _exact_square_root(chi2.ppf(probability, 1))
        if e is not None:
            break
    assert e is not None
    config = EMRANConfig.paper(gate_probability=probability, measurement_noise0=0.5, p0=0.25,
                               process_noise0=0.25, error_threshold=1e9, rms_threshold=1e9)

    def first_step(y):
        return EMRAN(1, 1, config, backend=backend).learn_one([0.0], [y])

    assert not first_step(e).gated
    assert first_step(float(np.nextafter(e, np.inf))).gated


def _one_neuron(n_outputs, backend, **changes):
    """A learner with one neuron at x = 0 (grown by the first sample) and max_neurons = 1,
    so every later sample is an update of it (16)-(19), wherever x is."""
    config = EMRANConfig.paper(max_neurons=1, pruning=False, **changes)
    net = EMRAN(1, n_outputs, config, backend=backend)
    assert net.learn_one([0.0], np.full(n_outputs, 0.5)).grew
    return net


def _assert_refused_whole(net, x, y):
    before, ist = arrays(net), net.kernel_buffers()[1].copy()
    with pytest.raises(ArithmeticError, match="state is unchanged"):
        net.learn_one(x, y)
    after = arrays(net)
    for key in before:
        np.testing.assert_array_equal(after[key], before[key], err_msg=key)
    np.testing.assert_array_equal(net.kernel_buffers()[1], ist)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n_outputs", [1, 3])
@pytest.mark.parametrize("adaptive", [True, False], ids=["aekf", "ekf"])
def test_a_covariance_entry_that_overflows_in_13_is_refused_whole(backend, n_outputs, adaptive):
    """P+ = P- - P- H S^-1 H^T P- of (13) with P- = P + q I: the first output weight's
    variance at the largest double and q = 1e306 held in the process-noise window make that
    one entry overflow, every other entry and the parameters staying finite (x is so far from
    the centre that phi ~ 1e-204, so S ~ q I factors). The step is refused, ArithmeticError,
    after S was factored, and the windows the AEKF pushed before it, with three outputs too,
    are restored slot by slot."""
    net = _one_neuron(n_outputs, backend, adaptive=adaptive)
    net._v["q_ring"][:] = 1e306  # this step's q: the window's mean (20), finite
    net._v["Pb"][0, 0, 0] = np.finfo(float).max  # lambda_1 of the block [lambda, c, beta]
    x = np.array([2.6])
    assert 0.0 < np.exp(-(x[0] / net.widths[0]) ** 2) < 1e-200
    _assert_refused_whole(net, x, net.predict_one(x) + 0.1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_output_weight_that_overflows_in_11_is_refused_whole(backend):
    """w += K e of (11) overflowing in one output weight, the covariance staying finite:
    R = 1e-300 (no adaptation), the bias's variance 1e-300 and lambda_1's 1e300, at an input
    where phi^2 * 1e300 ~ R. Then lambda_1's gain is about 3e299, and an error of 1e10 on
    the first output (of two: lambda_2, H = 0 for it, stays put) makes lambda_1 inf while P+
    stays near 1e300. Refused, ArithmeticError, nothing changed."""
    net = _one_neuron(2, backend, adaptive=False, measurement_noise0=1e-300, process_noise0=0.0)
    net._v["P0"][:2, :2] = 1e-300 * np.eye(2)
    net._v["Pb"][0, 0, 0] = 1e300
    x = np.array([net.widths[0] * np.sqrt(300 * np.log(10))])  # phi = 1e-300
    _assert_refused_whole(net, x, net.predict_one(x) + np.array([1e10, 0.0]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_process_noise_estimate_that_overflows_in_20_is_refused_whole(backend):
    """The one-stage q of (20) is the mean over outputs of max(q_hat_i, floor): with a floor
    of 1e308 and two outputs the sum overflows, while R, S and the update stay finite.
    Refused, ArithmeticError, every window slot and counter as before."""
    net = _one_neuron(2, backend, process_noise_floor=1e308)
    x = np.array([0.05])
    _assert_refused_whole(net, x, net.predict_one(x) + 0.1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_vb_process_noise_stops_at_its_floor_and_at_its_ceiling(backend):
    """The "vb" estimator keeps q in [max(q_floor, 1e-12 p0), p0] (docs/adaptive-filter.md):
    targets alternating +-1 at one input give innovations of alternating sign, a lag-one
    correlation near -1, and q falls by exp(-eta) a step until it sits on 1e-12 p0 exactly;
    a target that climbs steadily gives correlated innovations, and q rises to p0 exactly."""
    config = EMRANConfig.paper(noise_estimator="vb", drift_gain=0.5, max_neurons=1)
    falling = EMRAN(1, 1, config, backend=backend)
    for k in range(400):
        falling.learn_one([0.0], [(-1.0) ** k])
    assert falling.process_noise == 1e-12 * config.p0
    floored = EMRAN(1, 1, config.replace(process_noise_floor=1e-6), backend=backend)
    for k in range(400):
        floored.learn_one([0.0], [(-1.0) ** k])
    assert floored.process_noise == 1e-6
    rising = EMRAN(1, 1, config, backend=backend)
    for k in range(400):
        rising.learn_one([0.0], [0.05 * k])
    assert rising.process_noise == config.p0


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [1, 2])
def test_the_vb_process_noise_ratio_caps_q_at_kappa2_times_the_mean_r(backend, n):
    """With ``process_noise_ratio`` kappa^2 the ceiling of q is min(p0, kappa^2 mean_i R_i),
    R this step's estimate (PAPER-NOTES 23): the climbing target that takes q to p0 above
    takes it to kappa^2 mean(R) exactly, well below p0."""
    config = EMRANConfig.paper(noise_estimator="vb", drift_gain=0.5, max_neurons=1,
                               process_noise_ratio=1e-3)
    net = EMRAN(1, n, config, backend=backend)
    for k in range(400):
        net.learn_one([0.0], 0.05 * k * np.arange(1, n + 1))
    ceiling = 1e-3 * float(np.sum(net.measurement_noise)) / n
    assert ceiling < config.p0 / 50
    assert net.process_noise == pytest.approx(ceiling, rel=1e-14)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_input_statistics_are_plain_then_weighted_by_one_over_scale_window(backend,
                                                                              tmp_path):
    """PAPER-NOTES 20's running spread: with scale_window = 4, the first four inputs give
    their plain mean and population variance; from the fifth on, mean += d / 4 and
    var = (3 / 4) (var + d^2 / 4), d = x - mean."""
    config = EMRANConfig.paper(relative_thresholds=True, scale_window=4)
    net = EMRAN(2, 1, config, backend=backend)
    X = np.array([[0.5, -1.0], [1.5, 2.0], [-0.5, 0.0], [2.5, 1.0], [4.0, -3.0], [0.0, 0.5]])

    def stats():
        net.save(tmp_path / "net.npz")
        with np.load(tmp_path / "net.npz") as f:
            return f["input_stats"]

    for x in X[:4]:
        net.learn_one(x, [0.0])
    np.testing.assert_allclose(stats(), np.r_[4, X[:4].mean(0), X[:4].var(0)], rtol=1e-15)
    mean, var = X[:4].mean(0), X[:4].var(0)
    for x in X[4:]:
        net.learn_one(x, [0.0])
        d = x - mean
        mean, var = mean + d / 4, 0.75 * (var + d * d / 4)
    np.testing.assert_allclose(stats(), np.r_[6, mean, var], rtol=1e-14)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_decaying_distance_threshold_and_the_widths_by_hand(backend):
    """MRAN's E3(k) = max(distance_max * decay^k, distance_min) of the k-th sample (from 0):
    1, 0.5, 0.25, 0.125, then 0.1 with decay 0.5 and distance_min 0.1. A sample grows a
    neuron only if its nearest centre is farther than E3(k); the first neuron's width is
    gamma E3(0) (PAPER-NOTES 7), every later one's gamma times that distance (9)."""
    config = EMRANConfig.paper(error_threshold=0.0, rms_threshold=0.0, distance_decay=0.5,
                               distance_max=1.0, distance_min=0.1, overlap=0.5, pruning=False)
    net = EMRAN(1, 1, config, backend=backend)
    # (x, grows); E3(k) beside each, and the distance to the nearest centre
    plan = [(0.0, True),     # k = 0, E3 = 1: the first neuron
            (0.6, True),     # k = 1, E3 = 0.5, d = 0.6
            (-0.3, True),    # k = 2, E3 = 0.25, d = 0.3
            (0.1, False),    # k = 3, E3 = 0.125, d = 0.1
            (0.75, True),    # k = 4, E3 = max(0.0625, 0.1), d = 0.15
            (-0.39, False),  # k = 5, E3 = 0.1, d = 0.09
            (-0.41, True)]   # k = 6, E3 = 0.1, d = 0.11 (less the update's move of -0.3)
    for x, grows in plan:
        centers = net.centers[:, 0]
        assert net.learn_one([x], [1.0 + x]).grew == grows, x
        if grows:  # the new neuron, before any update moves it
            reach = np.min(np.abs(centers - x)) if centers.size else 1.0
            assert net.centers[-1, 0] == x
            assert net.widths[-1] == pytest.approx(0.5 * reach, rel=1e-12, abs=0)
    assert net.n_neurons == 5


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_lms_step_of_ran_by_hand(backend):
    """Platt's LMS step w += alpha H e on the winner's subproblem (RAN): with one neuron
    (lambda, c, beta) and the bias, H = [1, phi, 2 lambda phi (x - c) / beta^2, 0] (the width
    held), so the bias moves by alpha e, lambda by alpha phi e, c by alpha H_c e."""
    config = EMRANConfig.ran(learning_rate=0.1, max_neurons=1)
    net = EMRAN(1, 1, config, backend=backend)
    assert net.learn_one([0.0], [1.0]).grew
    bias, lam, c, beta = net.bias[0], net.weights[0, 0], net.centers[0, 0], net.widths[0]
    x = 0.05
    step = net.learn_one([x], [0.3])
    e = step.error[0]
    phi = np.exp(-((x - c) ** 2) / beta**2)
    assert e == pytest.approx(0.3 - bias - lam * phi, rel=1e-12, abs=0)
    assert net.bias[0] == pytest.approx(bias + 0.1 * e, rel=1e-12, abs=0)
    assert net.weights[0, 0] == pytest.approx(lam + 0.1 * phi * e, rel=1e-12, abs=0)
    assert net.centers[0, 0] == pytest.approx(
        c + 0.1 * 2 * lam * phi * (x - c) / beta**2 * e, rel=1e-12, abs=0)
    assert net.widths[0] == beta


def _per_output_tails(backend, **changes):
    """One neuron at x = 0 with two outputs and a tail block per output (PAPER-NOTES 31):
    l = [lambda_00, lambda_01, A_0, A_1] for one input, output 1's block over (1, 3)."""
    config = EMRANConfig.paper(max_neurons=1, pruning=False, linear_tail=True,
                               tail_per_output=True, **changes)
    net = EMRAN(1, 2, config, backend=backend)
    assert net.learn_one([0.0], [0.5, 0.5]).grew
    return net


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("estimator", ["vb", "windowed"])
def test_a_tail_block_entry_that_overflows_in_13_is_refused_whole(backend, estimator):
    """Output 1's block at chi = 1, h = (1, 1), made indefinite: P h = (1e300, -1e300)
    while h^T P h = 0, so S_11 is about R and (S^-1)_11 u u^T overflows. Output 0's block is
    updated before output 1's is reached (the C updates each block where it is stored): the
    refusal puts it back, and the state is as before, on both backends."""
    net = _per_output_tails(backend, noise_estimator=estimator)
    P0 = net._v["P0"]
    P0[1, 1], P0[1, 3], P0[3, 1], P0[3, 3] = 2e300, -1e300, -1e300, 0.0
    x = np.array([1.0])
    _assert_refused_whole(net, x, net.predict_one(x) + 0.1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_tail_variance_that_q_overflows_is_refused_whole(backend):
    """P- = P+ + q I on a tail block: at x = 0 output 1's A entry has no gradient, so (13)
    leaves its variance, the largest double, as it is, and q = 1e300 makes it inf. Refused,
    nothing changed (the C once committed that inf)."""
    net = _per_output_tails(backend, adaptive=False, process_noise0=1e300)
    net._v["P0"][3, 3] = np.finfo(float).max
    x = np.array([0.0])
    _assert_refused_whole(net, x, net.predict_one(x) + 0.1)
