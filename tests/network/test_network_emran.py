"""EMRAN as a whole: input validation, save/load, backend agreement, numerical health."""

import json
import zipfile

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import legacy_learners
from emran import EMRAN, EMRANConfig
from emran.network import state_checksum
from emran.network.emran import FORMAT_VERSION
from learner_states import assert_same, state

CONFIGS = {
    "paper": EMRANConfig.paper(prune_window=5, prune_threshold=0.05),
    "ekf-winner": EMRANConfig.paper(adaptive=False, prune_window=5, prune_threshold=0.05),
    "mran": EMRANConfig.mran(prune_window=5, prune_threshold=0.05),
    "mran-aekf": EMRANConfig.mran(adaptive=True, prune_window=5, prune_threshold=0.05),
    "ran": EMRANConfig.ran(),
    "lms-winner": EMRANConfig.ran(winner_only=True, pruning=True, prune_window=5),
    "vb": EMRANConfig.paper(noise_estimator="vb", prune_window=5, prune_threshold=0.05),
    "vb-gated": EMRANConfig.paper(noise_estimator="vb", gate_probability=0.95,
                                  prune_window=5, prune_threshold=0.05),
    "mran-vb-gated": EMRANConfig.mran(adaptive=True, noise_estimator="vb",
                                      gate_probability=0.95, prune_window=5,
                                      prune_threshold=0.05),
    "paper-gated": EMRANConfig.paper(gate_probability=0.9, prune_window=5,
                                     prune_threshold=0.05),
    "paper-tail": EMRANConfig.paper(linear_tail=True, prune_window=5, prune_threshold=0.05),
    "vb-tail-gated": EMRANConfig.paper(noise_estimator="vb", linear_tail=True,
                                       gate_probability=0.95, prune_window=5,
                                       prune_threshold=0.05),
    "mran-aekf-tail": EMRANConfig.mran(adaptive=True, linear_tail=True, prune_window=5,
                                       prune_threshold=0.05),
    "ran-tail": EMRANConfig.ran(linear_tail=True),
    "online": EMRANConfig.online(prune_window=5, prune_threshold=0.05),
    "mran-relative": EMRANConfig.mran(relative_thresholds=True, scale_window=50,
                                      prune_window=5, prune_threshold=0.05),
    "joint": EMRANConfig.paper(joint_output_weights=True, prune_window=5,
                               prune_threshold=0.05),
    "joint-vb-tail-gated": EMRANConfig.paper(joint_output_weights=True, noise_estimator="vb",
                                             linear_tail=True, gate_probability=0.95,
                                             prune_window=5, prune_threshold=0.05,
                                             process_noise_ratio=1e-2),
    "online-joint": EMRANConfig.online(joint_output_weights=True, prune_window=5,
                                       prune_threshold=0.05),
    "trajectory": EMRANConfig.trajectory(prune_window=5, prune_threshold=0.05),
    "online-tail-per-output": EMRANConfig.online(tail_per_output=True, prune_window=5,
                                                 prune_threshold=0.05),
}


def stream(seed, N, m, n):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (N, m))
    Y = np.c_[[np.sin(X.sum(1) + i) for i in range(n)]].T + 0.01 * rng.normal(size=(N, n))
    return X, Y


def assert_same_state(a, b):
    assert_same(state(a), state(b))


# ---------------------------------------------------------------- bad input
BAD_X = [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros((1, 2)), np.zeros(3),
         np.zeros(1), ["a", "b"], "ab", None, np.array([1j, 0])]


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("bad", BAD_X, ids=range(len(BAD_X)))
def test_bad_input_raises_and_leaves_the_learner_unchanged(backend, bad):
    net = EMRAN(2, 1, EMRANConfig.paper(), backend=backend)
    X, Y = stream(0, 50, 2, 1)
    net.partial_fit(X, Y)
    before = state(net)
    with pytest.raises(ValueError, match="x"):
        net.learn_one(bad, np.array([1.0]))
    with pytest.raises(ValueError, match="y"):
        net.learn_one(np.zeros(2), np.array([np.nan]) if bad is not None else bad)
    with pytest.raises(ValueError, match="x"):
        net.predict_one(bad)
    with pytest.raises(ValueError, match="X"):
        net.partial_fit(np.array([[0.0, 0.0], [np.nan, 0.0]]), np.zeros((2, 1)))
    after = state(net)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="n_inputs"):
        EMRAN(0, 1)
    with pytest.raises(ValueError, match="backend"):
        EMRAN(1, 1, backend="cuda")
    with pytest.raises(ValueError, match="input_scale"):
        EMRAN(2, 1, EMRANConfig.paper(input_scale=(1.0,)))
    with pytest.raises(ValueError, match=r"^config must be an EMRANConfig, got dict$"):
        EMRAN(1, 1, config={"overlap": 1})


def test_the_constructor_arguments_are_read_back():
    config = EMRANConfig.mran()
    net = EMRAN(2, 3, config, seed=5, backend="numpy")
    assert (net.n_inputs, net.n_outputs, net.config, net.seed, net.backend) == (
        2, 3, config, 5, "numpy")
    default = EMRAN(1, 1)
    assert (default.config, default.seed, default.backend) == (EMRANConfig.paper(), None, "c")
    assert EMRAN(1, 1, EMRANConfig.online()).backend == "c"  # the C implements every config


@pytest.mark.parametrize("field,value", [
    ("error_threshold", -1.0), ("distance_threshold", 0.0), ("rms_window", 0),
    ("prune_threshold", 1.5), ("prune_window", 2.5), ("overlap", float("nan")), ("p0", 0.0),
    ("measurement_noise0", -1.0), ("max_neurons", 0), ("update_rule", "sgd"),
    ("adaptive", 1), ("measurement_noise_floor", 0.0), ("width_floor", -1.0),
    ("distance_decay", 1.5), ("input_scale", (1.0, -2.0)), ("learning_rate", 0.0),
])
def test_config_rejects_out_of_range_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        EMRANConfig.paper(**{field: value})


def test_config_presets_and_json_round_trip():
    for cfg in (EMRANConfig.paper(), EMRANConfig.mran(), EMRANConfig.ran(),
                EMRANConfig.paper(input_scale=(1.0, 2.0), max_neurons=7)):
        assert EMRANConfig.from_json(cfg.to_json()) == cfg
    assert EMRANConfig.ran().update_rule == "lms" and not EMRANConfig.ran().pruning
    assert not EMRANConfig.mran().winner_only and EMRANConfig.mran().distance_decay < 1


# ---------------------------------------------------------------- save / load
@pytest.mark.parametrize("name", ["paper", "mran", "ran", "paper-tail", "mran-aekf-tail",
                                  "mran-relative", "joint", "online-joint", "trajectory"])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_save_load_continues_bit_identically(tmp_path, name, backend):
    N = 120 if backend == "numpy" else 400
    X, Y = stream(1, 2 * N, 3, 2)
    a = EMRAN(3, 2, CONFIGS[name], seed=5, backend=backend)
    a.partial_fit(X[:N], Y[:N])
    a.save(tmp_path / "net.npz")
    b = EMRAN.load(tmp_path / "net.npz", backend=backend)
    assert b.seed == 5 and b.config == a.config
    assert_same_state(a, b)
    for x, y in zip(X[N:], Y[N:], strict=True):
        sa, sb = a.learn_one(x, y), b.learn_one(x, y)
        np.testing.assert_array_equal(sa.prediction, sb.prediction)
    assert_same_state(a, b)


def test_save_load_beyond_the_initial_capacity(tmp_path):
    cfg = EMRANConfig.paper(distance_threshold=0.05, error_threshold=0.0, rms_threshold=0.0,
                            pruning=False)
    a = EMRAN(1, 1, cfg)
    for x in np.linspace(-3, 3, 40):
        a.learn_one(np.array([x]), np.array([np.sin(x)]))
    assert a.n_neurons > 16
    a.save(tmp_path / "big.npz")
    b = EMRAN.load(tmp_path / "big.npz")
    assert_same_state(a, b)


def rewrite(src, dst, **changes):
    with np.load(src, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    arrays.update(changes)
    with open(dst, "wb") as fh:
        np.savez(fh, **arrays)


def test_altered_corrupt_and_other_version_files_are_refused(tmp_path):
    net = EMRAN(2, 1)
    net.partial_fit(*stream(2, 30, 2, 1))
    good = tmp_path / "good.npz"
    net.save(good)
    with np.load(good) as f:
        widths = f["widths"].copy()
    widths[0] *= 1.0001
    rewrite(good, tmp_path / "altered.npz", widths=widths)
    with pytest.raises(ValueError, match="checksum"):
        EMRAN.load(tmp_path / "altered.npz")
    rewrite(good, tmp_path / "v2.npz", format_version=np.array(99))
    with pytest.raises(ValueError, match="format_version 99"):
        EMRAN.load(tmp_path / "v2.npz")
    data = good.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a readable"):
        EMRAN.load(tmp_path / "cut.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip file at all")
    with pytest.raises(ValueError):
        EMRAN.load(tmp_path / "junk.npz")
    with zipfile.ZipFile(good) as z, np.load(good) as f:
        assert json.loads(str(f["meta"]))["n_inputs"] == 2
        assert "checksum.npy" in z.namelist()


# ---------------------------------------------------------------- the C vs numpy
@pytest.mark.parametrize("name", list(CONFIGS))
def test_c_and_numpy_backends_agree_step_by_step(name):
    """Each step starts both backends from the same state: results agree within 1e-12."""
    cfg = CONFIGS[name].replace(max_neurons=30)
    fast, ref = EMRAN(3, 2, cfg, backend="c"), EMRAN(3, 2, cfg, backend="numpy")
    X, Y = stream(3, 150, 3, 2)
    X[40:60] = X[40]  # a run of constant inputs
    events = 0
    end = ref._fs.size
    for x, y in zip(X, Y, strict=True):
        fast._fs[:] = ref._fs
        fast._is[:] = ref._is
        s_ref, s_fast = ref.learn_one(x, y), fast.learn_one(x, y)
        assert (s_ref.grew, s_ref.pruned, s_ref.n_neurons) == (s_fast.grew, s_fast.pruned,
                                                               s_fast.n_neurons)
        events += s_ref.grew + s_ref.pruned
        np.testing.assert_allclose(s_fast.prediction, s_ref.prediction, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(fast._is, ref._is)
        np.testing.assert_allclose(fast._fs[:end], ref._fs[:end], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fast.predict_one(x), ref.predict_one(x), rtol=1e-12,
                                   atol=1e-12)
    assert events > 3


def test_backends_agree_over_a_short_free_run():
    X, Y = stream(4, 100, 2, 1)
    a = EMRAN(2, 1, backend="c").partial_fit(X, Y)
    b = EMRAN(2, 1, backend="numpy").partial_fit(X, Y)
    assert a.n_neurons == b.n_neurons
    np.testing.assert_allclose(a.predict(X), b.predict(X), rtol=1e-10, atol=1e-12)


# ---------------------------------------------------------------- numerical health
def assert_healthy(net):
    P = net.covariance  # block-diagonal in winner mode: semi-definite iff every block is
    assert np.all(np.isfinite(P))
    np.testing.assert_array_equal(P, P.T)
    # positive semi-definite to rounding: an update whose H P H^T dwarfs R collapses a
    # direction to a few 1e-17 below zero (COVARIANCE_ROUNDING); the variances stay positive
    values = np.linalg.eigvalsh(P)
    assert values[0] >= -1e-12 * values[-1] and np.all(np.diag(P) > 0)
    for a in (net.bias, net.weights, net.centers, net.widths, net.measurement_noise):
        assert np.all(np.isfinite(a))
    assert np.all(net.widths > 0)


@settings(deadline=None, max_examples=40)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 3), n=st.integers(1, 2),
    log_scale=st.floats(-6, 6),
    constant=st.booleans(),
    name=st.sampled_from(["paper", "ekf-winner", "mran", "mran-aekf", "paper-tail",
                          "mran-aekf-tail", "joint", "joint-vb-tail-gated"]),
    cap=st.integers(1, 8),
)
@example(seed=143, m=1, n=1, log_scale=6.0, constant=False, name="mran", cap=5)  # a collapse
def test_invariants_over_random_streams(seed, m, n, log_scale, constant, name, cap):
    rng = np.random.default_rng(seed)
    net = EMRAN(m, n, CONFIGS[name].replace(max_neurons=cap))
    X = rng.uniform(-3, 3, (60, m))
    if constant:
        X[:] = X[0]
    Y = 10.0**log_scale * rng.normal(size=(60, n))
    for x, y in zip(X, Y, strict=True):
        step = net.learn_one(x, y)
        assert step.n_neurons <= cap
        assert np.all(np.isfinite(step.prediction))
        assert_healthy(net)


def test_long_winner_run_stays_positive_definite_and_converges():
    """10^5 samples of a smooth map R^2 -> R^2 in winner mode with the AEKF."""
    rng = np.random.default_rng(7)
    N = 100_000
    X = rng.uniform(-2, 2, (N, 2))
    Y = np.c_[np.sin(X[:, 0]) * np.cos(X[:, 1]), 0.5 * X[:, 0] * X[:, 1]]
    net = EMRAN(2, 2, EMRANConfig.paper())
    sq = np.empty(N)
    for k in range(N):
        L = net.n_neurons
        r = int(np.argmin(np.sum((net._v["centers"][:L] - X[k]) ** 2, axis=1))) if L else -1
        step = net.learn_one(X[k], Y[k])
        sq[k] = step.error @ step.error
        if not step.grew and not step.pruned:  # this update's P*: lambda_0's and r's blocks
            for P in (net._v["P0"], net._v["Pb"][r]) if r >= 0 else (net._v["P0"],):
                if not np.linalg.eigvalsh(P)[0] > 0:
                    raise AssertionError(f"P* not positive definite at step {k}")
        if k % 10_000 == 0:
            assert_healthy(net)
    assert_healthy(net)
    assert net.n_neurons < 200
    assert np.sqrt(sq[-5000:].mean()) < 0.05


# ---------------------------------------------------------------- options
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_input_scale_divides_the_inputs(backend):
    X, Y = stream(5, 80, 2, 1)
    scaled = EMRAN(2, 1, EMRANConfig.paper(input_scale=(2.0, 0.5)), backend=backend)
    plain = EMRAN(2, 1, EMRANConfig.paper(), backend=backend)
    for x, y in zip(X, Y, strict=True):
        a, b = scaled.learn_one(x, y), plain.learn_one(x / np.array([2.0, 0.5]), y)
        np.testing.assert_array_equal(a.prediction, b.prediction)
    np.testing.assert_array_equal(scaled.centers, plain.centers)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_lms_keeps_widths_and_moves_weights(backend):
    net = EMRAN(1, 1, EMRANConfig.ran(), backend=backend)
    net.learn_one(np.array([0.0]), np.array([1.0]))
    widths, weights = net.widths, net.weights
    net.learn_one(np.array([0.01]), np.array([1.01]))  # close: an LMS update, no growth
    np.testing.assert_array_equal(net.widths, widths)
    assert not np.array_equal(net.weights, weights)


def test_partial_fit_rejects_mismatched_rows():
    net = EMRAN(2, 1)
    with pytest.raises(ValueError, match="same number of rows"):
        net.partial_fit(np.zeros((3, 2)), np.zeros((2, 1)))
    assert net.n_neurons == 0


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_widths_never_go_below_the_floor(backend):
    cfg = EMRANConfig.paper(width_floor=0.3, overlap=0.1, pruning=False)
    net = EMRAN(1, 1, cfg, backend=backend)
    X, Y = stream(6, 200, 1, 1)
    for x, y in zip(X, Y, strict=True):
        net.learn_one(x, 5 * y)
        assert np.all(net.widths >= 0.3)
    assert np.any(net.widths == 0.3)  # allocation hit the floor (gamma d < 0.3)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_copies_continue_bit_identically(backend):
    """copy.deepcopy and in-memory pickling (multiprocessing, river's clone) give learners that
    continue exactly like the original, past a reallocation of the state buffers."""
    import copy
    import pickle

    rng = np.random.default_rng(3)
    X = rng.uniform(-4, 4, (300, 1))
    Y = np.sin(X)
    a = EMRAN(1, 1, seed=0, backend=backend)
    a.partial_fit(X[:5], Y[:5])
    twins = [copy.deepcopy(a), pickle.loads(pickle.dumps(a))]
    for net in (a, *twins):
        net.partial_fit(X[5:], Y[5:])
    assert a.n_neurons > 16  # grew past the initial capacity, so the buffers were reallocated
    for twin in twins:
        assert np.array_equal(twin.predict(X), a.predict(X))
        assert np.array_equal(twin.covariance, a.covariance)


# ---------------------------------------------------------------- linear tail (PAPER-NOTES 19)
@pytest.mark.parametrize("winner_only", [True, False])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_tail_alone_is_recursive_least_squares_on_a_linear_target(backend, winner_only):
    """Growth off, constant R, q = 0: the EKF on [lambda_0, A] is recursive least squares, so
    after N samples its estimate is the ridge solution with prior p0 I, computed here by
    hand."""
    rng = np.random.default_rng(11)
    X = rng.uniform(-1, 1, (200, 3))
    A_true, b_true = np.array([[0.5, -1.0, 2.0], [1.5, 0.0, -0.5]]), np.array([0.3, -0.2])
    Y = b_true + X @ A_true.T + 0.01 * rng.normal(size=(200, 2))
    cfg = EMRANConfig.paper(linear_tail=True, adaptive=False, error_threshold=1e9,
                            process_noise0=0.0, measurement_noise0=1e-2, p0=0.5,
                            winner_only=winner_only)
    net = EMRAN(3, 2, cfg, backend=backend).partial_fit(X, Y)
    assert net.n_neurons == 0
    Z = np.c_[np.ones(200), X]  # each output: y_i = [1, x] theta_i, theta_i = [b_i, A_i]
    theta = np.linalg.solve(Z.T @ Z / 1e-2 + np.eye(4) / 0.5, Z.T @ Y / 1e-2)
    np.testing.assert_allclose(net.bias, theta[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(net.tail, theta[1:].T, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(net.predict_one(X[0]), theta[0] + X[0] @ theta[1:],
                               rtol=1e-10)


def test_tail_off_is_the_paper_network():
    net = EMRAN(2, 1, EMRANConfig.paper())
    assert net.tail is None and net._v["P0"].shape == (1, 1)


def test_a_tail_file_holds_the_tail_and_a_tail_off_file_does_not(tmp_path):
    X, Y = stream(6, 80, 2, 1)
    for tail in (False, True):
        net = EMRAN(2, 1, EMRANConfig.paper(linear_tail=tail)).partial_fit(X, Y)
        net.save(tmp_path / "net.npz")
        with np.load(tmp_path / "net.npz") as f:
            assert int(f["format_version"]) == FORMAT_VERSION
            assert ("tail" in f.files) == tail
            recorded = json.loads(str(f["meta"]))["parts"]["tail"]
            assert recorded == ({"kind": "linear", "per_output": False, "degree": 1} if tail
                                else None)
        assert_same_state(net, EMRAN.load(tmp_path / "net.npz"))


def test_an_older_file_whose_config_its_format_cannot_hold_is_refused(tmp_path):
    with np.load(legacy_learners.FOLDER / "tail-relative.npz") as f:
        arrays = {k: f[k] for k in f.files if k != "checksum"}
    arrays["format_version"] = np.array(2)  # a tail learner declared as format 2
    arrays["checksum"] = np.array(state_checksum(arrays))
    with open(tmp_path / "bad.npz", "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(ValueError, match="does not match its config"):
        EMRAN.load(tmp_path / "bad.npz")
