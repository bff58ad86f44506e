"""The compiled step: the C library (the one `emran export` ships) against the numpy reference
in every mode, chosen by default, and its extension checking every argument before it touches
memory."""

import copy

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig, _clib, clib
from emran.network import backends
from emran.network.backends import c_settings, default_backend, memory_bytes
from learner_states import step_both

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
def test_the_c_step_is_the_numpy_reference_after_every_step(name):
    """Both start each step from the same state: the C's result and state agree with the
    per-equation numpy to rounding in every mode, formats 2 to 5 (1e-10 relative on the
    state: the outliers' covariance updates cancel a few digits)."""
    X, Y = stream(3, 400)
    c, ref = (EMRAN(2, 2, MODES[name], backend=b) for b in ("c", "numpy"))
    events = 0
    for x, y in zip(X, Y, strict=True):
        a = step_both(c, ref, x, y, rtol_prediction=1e-12, rtol_state=1e-10)
        events += a.grew + a.gated + a.pruned
    assert events > 3
    np.testing.assert_allclose(c.predict_many(X[:50]), ref.predict_many(X[:50]), rtol=1e-12,
                               atol=1e-12)


def test_learn_many_is_learn_one_a_row_and_grows_the_buffers():
    X, Y = stream(4, 3000)
    config = FORMAT_2["paper-grows-past-16"]
    many, one = EMRAN(2, 2, config), EMRAN(2, 2, config)
    batch = many.learn_many(X, Y)
    steps = [one.learn_one(x, y) for x, y in zip(X, Y, strict=True)]
    assert many.n_neurons > 16  # the buffers doubled on the way (make_room after a full row)
    np.testing.assert_array_equal(batch.predictions, [s.prediction for s in steps])
    np.testing.assert_array_equal(batch.grew, [s.grew for s in steps])
    for key, value in many.state_arrays().items():
        np.testing.assert_array_equal(value, one.state_arrays()[key], err_msg=key)


def test_the_default_is_the_c_for_every_config():
    for config in (EMRANConfig.paper(), *LATER.values()):
        assert default_backend(config) == "c"
        assert EMRAN(2, 2, config).backend == "c"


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
    before = {k: v.copy() for k, v in net.state_arrays().items()}
    with pytest.raises(ValueError, match="y must contain only finite"):
        net.learn_one(X[0], [np.nan, 0.0])
    with pytest.raises(ValueError, match="overflows"):
        net.learn_one(X[0], [1e200, 1e200])
    for key, value in net.state_arrays().items():
        np.testing.assert_array_equal(value, before[key], err_msg=key)


def test_memory_bytes_is_the_libraries_own_count():
    # hand count for m = 6, n = 2, C = 12, winner mode (emran_net.c's sizes): b = 9, state
    # 2 + 24 + 72 + 12 + 4 + 972 + 48 + 100 + 50 + 8 + 6; scratch (nu = 11): xs 6, phi and d2
    # 24, peak, y_hat, e 6, w 11, H, P- H, V 66, P 121, five n x n 20, seven n-vectors and the
    # windows' undo 15, the per-output block's u 1 (mt + 1, no tail); ints 12 + 110
    # (NU = 2 + 12 b)
    state = 2 + 24 + 72 + 12 + 4 + 972 + 48 + 100 + 50 + 8 + 6
    work = 6 + 24 + 6 + 11 + 66 + 121 + 20 + 15 + 1
    assert memory_bytes(EMRANConfig.paper(), 6, 2, 12) == 8 * (state + work + 12 + 110)
    # the Python learner's C gets the scratch alone: its state lives in the learner's buffers
    ints, floats = backends._vectors(c_settings(EMRANConfig.paper(), 6, 2, 12))
    assert _clib.scratch_memory(ints, floats) == 8 * (work + 110)
    net = EMRAN(6, 2, EMRANConfig.paper(max_neurons=12))
    assert net._kernel._mem.nbytes < 8 * (work + 110) + 16  # not the library's whole layout
    # with the tail (l = 14), the statistics (13) and the joint block (NO = 14 + 24, bu = 7)
    config = EMRANConfig.paper(linear_tail=True, relative_thresholds=True,
                               joint_output_weights=True)
    nl, NO, bu, nu = 14, 38, 7, 45
    state = nl + 24 + 72 + 12 + NO * NO + 12 * bu * bu + 48 + 100 + 50 + 8 + 13 + 6
    work = 6 + 24 + 6 + nu + 3 * nu * 2 + nu * nu + 20 + 15 + 7
    assert memory_bytes(config, 6, 2, 12) == 8 * (state + work + 12 + nl + 12 * 9)
    # the quadratic tail (PAPER-NOTES 38): mt = 6 + 21, l = 2 (1 + 27) = 56, its u 28
    config = config.replace(tail_degree=2)
    nl, NO, nu = 56, 80, 87
    state = nl + 24 + 72 + 12 + NO * NO + 12 * bu * bu + 48 + 100 + 50 + 8 + 13 + 6
    work = 6 + 24 + 6 + nu + 3 * nu * 2 + nu * nu + 20 + 15 + 28
    assert memory_bytes(config, 6, 2, 12) == 8 * (state + work + 12 + nl + 12 * 9)


def _bound():
    net = EMRAN(2, 2, backend="c")
    return net, net._kernel


def _misaligned(size):
    raw = np.zeros(8 * size + 1, dtype=np.uint8)
    return raw[1:].view(np.float64)


@pytest.mark.parametrize("argument, bad", [
    ("x", np.zeros(2, dtype=np.float32)), ("x", np.zeros(1)), ("x", np.zeros(3)),
    ("x", [0.0, 0.0]), ("x", np.zeros((1, 2))), ("x", np.zeros(4)[::2]),
    ("x", np.ma.zeros(2)), ("x", _misaligned(2)), ("y", np.zeros(1)), ("y", (0.0, 0.0)),
])
def test_the_extension_steps_only_on_the_exact_vectors_and_leaves_the_rest_to_python(argument,
                                                                                     bad):
    net, kernel = _bound()
    assert not _misaligned(2).flags.aligned
    args = {"x": np.zeros(2), "y": np.zeros(2), argument: bad}
    before, state = net._is.copy(), net._fs.copy()
    assert _clib.learn_one(kernel.handle, net._is, args["x"], args["y"]) is None
    np.testing.assert_array_equal(net._is, before)
    np.testing.assert_array_equal(net._fs, state)
    fields = _clib.learn_one(kernel.handle, net._is, np.zeros(2), np.ones(2))
    assert len(fields) == 6 and fields[4] == net._is[0] == 1  # grew its first neuron
    assert fields[2] is True and fields[5] is False and fields[3] == 0
    np.testing.assert_array_equal(fields[0] + fields[1], np.ones(2))  # y_hat + e = y


@pytest.mark.parametrize("args, error", [
    ((np.zeros(3, dtype=np.int64),), r"ist is shorter than the handle's slots"),
    ((), r"learn_one\(handle, ist, x, y\)"),
])
def test_the_extension_checks_the_handle_and_buffers_before_it_steps(args, error):
    net, kernel = _bound()
    before = net._is.copy()
    with pytest.raises((TypeError, ValueError), match=error):
        _clib.learn_one(kernel.handle, *args, *((np.zeros(2), np.zeros(2)) if args else ()))
    np.testing.assert_array_equal(net._is, before)


def test_learn_one_converts_what_the_extension_leaves_and_learns_the_same():
    data = np.random.default_rng(3).normal(size=(40, 4))
    exact, converted = EMRAN(2, 2, backend="c"), EMRAN(2, 2, backend="c")
    for row in data:
        a = exact.learn_one(row[:2].copy(), row[2:].copy())
        b = converted.learn_one(list(row[:2]), _misaligned_copy(row[2:]))
        np.testing.assert_array_equal(a.prediction, b.prediction)
        assert a[2:] == b[2:]
    np.testing.assert_array_equal(exact.state_arrays()["weights"],
                                  converted.state_arrays()["weights"])
    with pytest.raises(ValueError, match=r"x must have shape \(2,\), got \(3,\)"):
        exact.learn_one(np.zeros(3), np.zeros(2))


def _misaligned_copy(values):
    out = _misaligned(values.size)
    out[:] = values
    return out


def test_bind_refuses_segments_that_run_past_the_buffer():
    net, kernel = _bound()
    settings = backends._vectors(c_settings(net.config, 2, 2, 16))
    segments = np.full(12, -1, dtype=np.int64)
    segments[0] = net._fs.size - 1  # lambda_0's two floats would end past fs
    with pytest.raises(ValueError, match="segment 0 runs past fs"):
        _clib.bind(kernel.handle, *settings, np.ones(2), np.zeros(20000), net._fs, segments,
                   np.zeros(16, dtype=np.int64), backends._WHERE)


def test_only_a_c_learner_hands_out_a_handle():
    net = EMRAN(1, 1)
    handle, ist = net.kernel_handle()
    assert handle is net.kernel_handle()[0] and ist is net.kernel_buffers()[1]
    with pytest.raises(ValueError, match="on the 'c' backend has one, this one runs on 'numpy'"):
        EMRAN(1, 1, backend="numpy").kernel_handle()


def test_without_the_extension_the_learner_runs_on_the_reference(monkeypatch):
    # an install on a machine without a C compiler (setup.py builds the extension optionally)
    monkeypatch.setattr(clib, "extension", lambda: None)
    assert default_backend(EMRANConfig.paper()) == "numpy"
    assert EMRAN(1, 1).backend == "numpy"
    with pytest.raises(ValueError, match="backend='c' needs the compiled extension"):
        EMRAN(1, 1, backend="c")


def test_the_public_entry_points_step_as_learn_one():
    """emran.network.kernels: a compiled caller's learn and predict, through the handle."""
    from emran.network import kernels

    X, Y = stream(8, 300)
    a, b = EMRAN(2, 2), EMRAN(2, 2)
    out = np.empty((2, 2))
    for x, y in zip(X, Y, strict=True):
        step = a.learn_one(x, y)
        handle, ist = b.kernel_handle()
        code = kernels.learn(handle.ctypes.data, ist.ctypes.data, x.ctypes.data, y.ctypes.data,
                             out.ctypes.data)
        assert code >= 0 and (code >> 32) == step.n_neurons
        np.testing.assert_array_equal(out[0], step.prediction)
        b.make_room()  # after a step that filled the buffers, as the contract asks
    prediction = np.empty(2)
    handle, ist = b.kernel_handle()
    assert kernels.predict(handle.ctypes.data, ist.ctypes.data, X[0].ctypes.data,
                           prediction.ctypes.data)
    np.testing.assert_array_equal(prediction, a.predict_one(X[0]))


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("relative, trained, x", [(False, True, 1e160), (True, True, 1e160),
                                                  (True, False, 2e154)],
                         ids=["distances", "distances-relative", "statistics"])
def test_an_input_whose_distances_or_statistics_overflow_is_refused(backend, relative, trained,
                                                                     x):
    """Each squared distance of (6) overflows (x = 1e160 against trained neurons), or, with
    relative thresholds, the running variance would (x = 2e154 into a learner with no neuron
    yet: (2e154)^2 overflows): refused with nothing changed, and the learner grows on after."""
    X, Y = stream(9, 200)
    net = EMRAN(2, 2, EMRANConfig.paper(relative_thresholds=relative), backend=backend)
    if trained:
        net.partial_fit(X, Y)
        assert net.n_neurons > 0
    before = {k: v.copy() for k, v in net.state_arrays().items()}
    with pytest.raises(ValueError, match="x is beyond the learner's range"):
        net.learn_one(np.array([x, 0.0]), np.array([0.1, 0.1]))
    for key, value in net.state_arrays().items():
        np.testing.assert_array_equal(value, before[key], err_msg=key)
    grown = sum(net.learn_one(x, y + 3.0).grew for x, y in zip(*stream(10, 200), strict=True))
    assert grown > 0 and all(np.isfinite(v).all() for v in net.state_arrays().values())
