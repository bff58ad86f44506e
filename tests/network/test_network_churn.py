"""The recommended preset on stationary streams (issue 9, item 4) and the relative thresholds
behind it (PAPER-NOTES 20): the size settles, widths stay clear of the floor, the bias stays
within the target's range; the running input statistics are the plain mean and variance."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig

BLOCK = 1000


def stationary(seed, N):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (N, 2))
    Y = np.sin(2 * X[:, :1]) + 0.5 * X[:, 1:] + 0.05 * rng.normal(size=(N, 1))
    return X, Y


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_online_preset_settles_on_a_stationary_stream(seed):
    X, Y = stationary(seed, 20 * BLOCK)
    net = EMRAN(2, 1, EMRANConfig.online())
    events, biases = [], []
    for s in range(0, X.shape[0], BLOCK):
        batch = net.learn_many(X[s : s + BLOCK], Y[s : s + BLOCK])
        events.append(int(batch.grew.sum() + batch.pruned.sum()))
        biases.append(float(net.bias[0]))
    assert sum(events[:3]) > 0  # it did grow during the burn-in
    assert events[10:] == [0] * 10, events  # grow and prune events per 1000 samples
    assert net.widths.min() > 1e4 * net.config.width_floor
    assert Y.min() <= min(biases) and max(biases) <= Y.max()


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_running_input_statistics_are_the_plain_mean_and_variance(backend):
    X, Y = stationary(3, 300)
    cfg = EMRANConfig.online(scale_window=1000)
    net = EMRAN(2, 1, cfg, backend=backend).partial_fit(X, Y)
    stats = net._v["stats"]
    assert stats[0] == 300
    np.testing.assert_allclose(stats[1:3], X.mean(axis=0), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(stats[3:], X.var(axis=0), rtol=1e-10)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_relative_thresholds_grow_nothing_before_the_inputs_spread(backend):
    """E3 is measured against the spread of the inputs seen *before* a sample: while they are
    all the same point (s = 0) nothing grows and the linear part learns; the first sample after
    a second distinct input grows."""
    x, y = np.array([0.3, -0.2]), np.array([1.0])
    relative = EMRAN(2, 1, EMRANConfig.online(), backend=backend)
    assert not relative.learn_one(x, y).grew
    assert not relative.learn_one(x, y).grew  # the same input again: s = 0
    assert not relative.learn_one(np.array([0.9, 0.5]), np.array([-1.0])).grew  # s = 0 before
    assert relative.learn_one(np.array([-0.9, 0.8]), np.array([2.0])).grew
    absolute = EMRAN(2, 1, EMRANConfig.online(relative_thresholds=False, error_threshold=0.02,
                                              rms_threshold=0.012), backend=backend)
    assert absolute.learn_one(x, y).grew


def test_relative_e3_follows_the_input_scale():
    """Inputs in [-0.01, 0.01]: E3 = 0.35 s still tiles them; the same numbers read as absolute
    (E3 = 0.35 input units) see every sample as next to the first neuron (one left, or a
    second after it is pruned)."""
    X, Y = stationary(4, 500)
    relative = EMRAN(2, 1, EMRANConfig.online()).partial_fit(0.01 * X, Y)
    absolute = EMRAN(2, 1, EMRANConfig.online(relative_thresholds=False, error_threshold=0.02,
                                              rms_threshold=0.012)).partial_fit(0.01 * X, Y)
    assert relative.n_neurons > 5 and absolute.n_neurons <= 2


@pytest.mark.parametrize("field,value", [
    ("scale_window", 1), ("scale_window", 2.5), ("relative_thresholds", "yes"),
    ("linear_tail", 1), ("error_threshold", -1.0), ("distance_threshold", 0.0),
])
def test_online_preset_rejects_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        EMRANConfig.online(**{field: value})
