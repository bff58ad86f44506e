"""The compiled backends: the C library (the one `emran export` ships) and the numba kernels
step the same buffers to the same bits, the C one is chosen where it implements the config, and
its extension checks every argument before it touches memory."""

import copy

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import _core, backends
from emran.network.backends import c_settings, default_backend, memory_bytes

FORMAT_2 = {
    "paper": EMRANConfig.paper(),
    "paper-grows-past-16": EMRANConfig.paper(max_neurons=None, error_threshold=0.01,
                                             distance_threshold=0.05),
    "ekf": EMRANConfig.paper(adaptive=False),
    "full-mran": EMRANConfig.mran(max_neurons=24),
    "full-aekf": EMRANConfig.paper(winner_only=False, max_neurons=24),
    "vb-gate": EMRANConfig.paper(noise_estimator="vb", gate_probability=0.99, drift_gain=0.3),
    "lms": EMRANConfig.paper(update_rule="lms", adaptive=False),
    "scaled-no-pruning": EMRANConfig.paper(input_scale=(2.0, 0.5), pruning=False),
}
LATER = {  # the fields of formats 3-5, alone and in the presets that use them
    "online": EMRANConfig.online(),
    "trajectory": EMRANConfig.trajectory(),
    "tail-full": EMRANConfig.paper(linear_tail=True, winner_only=False, max_neurons=24),
    "tail-lms": EMRANConfig.paper(linear_tail=True, update_rule="lms", adaptive=False),
    "relative-windowed": EMRANConfig.paper(relative_thresholds=True, scale_window=50,
                                           error_threshold=0.5, rms_threshold=0.3,
                                           distance_threshold=0.4),
    "joint-vb-gate": EMRANConfig.paper(joint_output_weights=True, noise_estimator="vb",
                                       gate_probability=0.99, max_neurons=None,
                                       error_threshold=0.01, distance_threshold=0.05),
    "joint-tail-pruned": EMRANConfig.paper(joint_output_weights=True, linear_tail=True,
                                           prune_window=20, prune_threshold=0.05),
    "per-output-windowed": EMRANConfig.paper(linear_tail=True, tail_per_output=True),
    "per-output-vb-ratio": EMRANConfig.paper(linear_tail=True, tail_per_output=True,
                                             noise_estimator="vb", process_noise_ratio=1e-2,
                                             gate_probability=0.99),
}
MODES = {**FORMAT_2, **LATER}


def stream(seed, N):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-3, 3, (N, 2))
    Y = np.c_[np.sin(X[:, 0]) * np.cos(X[:, 1]), 0.3 * X[:, 0] * X[:, 1]]
    Y[rng.random(N) < 0.01] += 8.0  # outliers, for the gate and the noise estimates
    return X, Y


@pytest.mark.parametrize("name", MODES)
def test_c_and_numba_hold_the_same_bits_after_every_step(name):
    X, Y = stream(3, 2000)
    c, nb = (EMRAN(2, 2, MODES[name], backend=b) for b in ("c", "numba"))
    for x, y in zip(X, Y, strict=True):
        a, b = c.learn_one(x, y), nb.learn_one(x, y)
        assert (a.grew, a.gated, a.pruned, a.n_neurons) == (b.grew, b.gated, b.pruned,
                                                              b.n_neurons)
        np.testing.assert_array_equal(a.prediction, b.prediction)
    A, B = c._arrays(), nb._arrays()
    assert A.keys() == B.keys()
    for key in A:
        np.testing.assert_array_equal(A[key], B[key], err_msg=key)
    assert c.n_neurons > 3
    np.testing.assert_array_equal(c.predict_many(X[:50]), nb.predict_many(X[:50]))


def test_learn_many_on_c_is_the_numba_learn_many_and_grows_its_buffers():
    X, Y = stream(4, 3000)
    config = FORMAT_2["paper-grows-past-16"]
    c, nb = (EMRAN(2, 2, config, backend=b) for b in ("c", "numba"))
    bc, bn = c.learn_many(X, Y), nb.learn_many(X, Y)
    assert c.n_neurons > 16  # the buffers doubled on the way (make_room after a full row)
    for field in bc._fields:
        np.testing.assert_array_equal(getattr(bc, field), getattr(bn, field), err_msg=field)


def test_the_default_is_c_where_it_implements_the_config():
    assert default_backend(EMRANConfig.paper()) == "c"
    assert default_backend(EMRANConfig.online()) == "numba"
    assert c_supports(EMRANConfig.paper(noise_estimator="vb"))
    assert not c_supports(EMRANConfig.paper(linear_tail=True))
    with pytest.raises(ValueError, match=r"does not implement linear_tail=True"):
        EMRAN(1, 1, EMRANConfig.paper(linear_tail=True), backend="c")


def test_a_copy_of_a_c_learner_steps_its_own_buffers():
    X, Y = stream(5, 400)
    a = EMRAN(2, 2, backend="c").partial_fit(X[:200], Y[:200])
    b = copy.deepcopy(a)
    a.partial_fit(X[200:], Y[200:])
    assert not np.array_equal(a.predict(X[:5]), b.predict(X[:5]))  # b was not stepped
    b.partial_fit(X[200:], Y[200:])
    np.testing.assert_array_equal(a.predict(X), b.predict(X))


def test_a_refused_sample_leaves_the_c_learner_unchanged():
    X, Y = stream(6, 100)
    net = EMRAN(2, 2, backend="c").partial_fit(X, Y)
    before = {k: v.copy() for k, v in net._arrays().items()}
    with pytest.raises(ValueError, match="y must contain only finite"):
        net.learn_one(X[0], [np.nan, 0.0])
    with pytest.raises(ValueError, match="overflows"):
        net.learn_one(X[0], [1e200, 1e200])
    for key, value in net._arrays().items():
        np.testing.assert_array_equal(value, before[key], err_msg=key)


def test_memory_bytes_is_the_libraries_own_count():
    # hand count for m = 6, n = 2, C = 12, winner mode (emran_net.c's sizes): b = 9, state
    # 2 + 24 + 72 + 12 + 4 + 972 + 48 + 100 + 50 + 8 + 6, scratch 6 + 24 + 2 + 11 + 66 + 17
    # + 20 + 121 (nu = 11), ints 12 + 110 (NU = 2 + 12 b)
    state = 2 + 24 + 72 + 12 + 4 + 972 + 48 + 100 + 50 + 8 + 6
    work = 6 + 24 + 2 + 11 + 66 + 16 + 1 + 20 + 121
    assert memory_bytes(EMRANConfig.paper(), 6, 2, 12) == 8 * (state + work + 12 + 110)


def _bound():
    net = EMRAN(2, 2, backend="c")
    return net, net._kernel


@pytest.mark.parametrize("argument, bad, error", [
    ("x", np.zeros(2, dtype=np.float32), r"x must be a C-contiguous float64 array"),
    ("x", np.zeros(1), r"x must have at least 2 entries, got 1"),
    ("x", [0.0, 0.0], r"x must be a numpy array"),
    ("out", np.zeros(3), r"out must have at least 4 entries, got 3"),
    ("out", np.zeros((2, 4))[:, ::2], r"out must be a C-contiguous writeable float64"),
    ("ist", np.zeros(3, dtype=np.int64), r"ist is shorter than the handle's slots"),
])
def test_the_extension_checks_each_argument_before_it_steps(argument, bad, error):
    net, kernel = _bound()
    args = {"handle": kernel.handle, "ist": net._is, "x": np.zeros(2), "y": np.zeros(2),
            "out": np.zeros((2, 2))}
    args[argument] = bad
    before = net._is.copy()
    with pytest.raises((TypeError, ValueError), match=error):
        _core.learn(*args.values())
    np.testing.assert_array_equal(net._is, before)


def test_bind_refuses_segments_that_run_past_the_buffer():
    net, kernel = _bound()
    settings = backends._vectors(c_settings(net.config, 2, 2, 16))
    segments = np.full(11, -1, dtype=np.int64)
    segments[0] = net._fs.size - 1  # lambda_0's two floats would end past fs
    with pytest.raises(ValueError, match="segment 0 runs past fs"):
        _core.bind(kernel.handle, *settings, np.ones(2), np.zeros(20000), net._fs, segments,
                   np.zeros(16, dtype=np.int64), backends._WHERE)


def test_only_a_c_learner_hands_out_a_handle():
    net = EMRAN(1, 1)
    handle, ist = net.kernel_handle()
    assert handle is net.kernel_handle()[0] and ist is net.kernel_buffers()[1]
    with pytest.raises(ValueError, match="on the 'c' backend has one, this one runs on 'numba'"):
        EMRAN(1, 1, backend="numba").kernel_handle()


def test_without_the_extension_the_learner_runs_on_numba(monkeypatch):
    # an install on a machine without a C compiler (setup.py builds the extension optionally)
    monkeypatch.setattr(backends, "_core", lambda: None)
    assert default_backend(EMRANConfig.paper()) == "numba"
    assert EMRAN(1, 1).backend == "numba"
    with pytest.raises(ValueError, match="backend='c' needs the compiled extension"):
        EMRAN(1, 1, backend="c")
