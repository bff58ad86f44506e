"""Steps the learner refuses after it began to change its state: with several outputs the
windowed noise estimates' pushed slots are put back (in the C as in the numpy reference),
and a new neuron whose width (9) would overflow is refused, both leaving the state byte for
byte as it was."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import _state
from learner_states import assert_an_indefinite_covariance_changes_nothing, assert_same, state

BACKENDS = ["c", "numpy"]


def stream(seed, N, m, n):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (N, m))
    return X, np.sin(X @ rng.normal(size=(m, n))) + 0.05 * rng.normal(size=(N, n))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("cfg", [EMRANConfig.paper(),
                                 EMRANConfig.mran(adaptive=True, max_neurons=10),
                                 EMRANConfig.online(tail_per_output=True,
                                                    noise_estimator="windowed")],
                         ids=["paper", "mran", "per-output"])
@pytest.mark.parametrize("n", [2, 3])
def test_a_failed_windowed_update_puts_back_every_outputs_window_slot(backend, cfg, n):
    """The windowed estimates push one slot of R's window per output (row slot of the (lv, n)
    ring) before the update fails on an indefinite covariance: every output's old value of
    that row comes back, at a slot past the first row."""
    X, Y = stream(n, 140, 2, n)
    lv = cfg.measurement_noise_window
    net = EMRAN(2, n, cfg, backend=backend)
    for x, y in zip(X, Y, strict=True):
        net.learn_one(x, y)
        if net.n_neurons and net._is[_state.N_R] % lv not in (0, 1):  # a later row's slot
            break
    assert net._is[_state.N_R] % lv > 1 and net.n_neurons > 0
    ring, slot = net._v["r_ring"], net._is[_state.N_R] % lv
    assert not np.isin(ring[slot], ring[:slot]).any()  # the rows pushed before differ from it
    assert_an_indefinite_covariance_changes_nothing(net)


@pytest.mark.parametrize("n", [1, 3])
def test_a_new_neuron_whose_width_overflows_is_refused(n):
    """(9) beta = gamma d: with gamma = 1e300 a sample 1e10 from the first neuron would get an
    infinite width; the C refuses it as beyond the learner's range, and a sample 10 from it
    (beta = 1e301) grows. (The C only: the numpy reference squares such widths with a
    RuntimeWarning, an error under the suite's filterwarnings.)"""
    cfg = EMRANConfig.paper(overlap=1e300, max_neurons=4)
    net = EMRAN(2, n, cfg, backend="c")
    assert net.learn_one(np.zeros(2), np.ones(n)).grew  # the first neuron, at the origin
    before = state(net)
    with pytest.raises(ValueError, match="beyond the learner's range"):
        net.learn_one(np.array([1e10, 0.0]), np.full(n, 50.0))
    assert_same(before, state(net))
    step = net.learn_one(np.array([10.0, 0.0]), np.full(n, 50.0))
    assert step.grew and net.widths[1] == 1e300 * 10.0


@pytest.mark.parametrize("n", [1, 3])
def test_a_zero_whiteness_mean_is_no_correlation_not_a_refusal(n):
    """The "vb" drift test's rho_1 = c1 / c0 is taken as 0 when c0 = 0 (kalman.drift_test): a
    state whose c0 and c1 are 0 (a loaded one, say) and a sample predicted exactly (u = 0, so
    c0 stays 0) is a step like any other, q unchanged, in the C as in the numpy reference."""
    cfg = EMRANConfig.paper(noise_estimator="vb")
    X, Y = stream(20 + n, 60, 2, n)
    c, ref = EMRAN(2, n, cfg, backend="c"), EMRAN(2, n, cfg, backend="numpy")
    ref.partial_fit(X, Y)
    c._reallocate(ref._capacity)
    ref._v["vb"][1 + 2 * n : 3 + 2 * n] = 0.0  # c0 = c1 = 0
    c._fs[: ref._fs.size] = ref._fs
    c._is[:] = ref._is
    q = ref._v["vb"][3 + 2 * n]
    x = ref.centers[0]  # an update, not a growth
    for net in (c, ref):
        step = net.learn_one(x, net.predict_one(x))
        assert not step.grew and not step.gated
        assert net._v["vb"][1 + 2 * n] == 0.0 and net._v["vb"][3 + 2 * n] == q
    np.testing.assert_allclose(c._fs[: ref._fs.size], ref._fs, rtol=1e-10, atol=1e-14)
