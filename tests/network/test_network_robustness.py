"""A learner that one bad sample cannot break: the transactional step, the innovation gate,
validated loading, refused sizes, learn_many against learn_one, and fuzzing of the entry
points with bad values (issue 12)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran import EMRAN, EMRANConfig
from emran.network import LearnerRefusal, _state
from learner_states import assert_an_indefinite_covariance_changes_nothing, assert_same, state

BACKENDS = ["c", "numpy"]
VB = EMRANConfig.paper(error_threshold=0.1, rms_threshold=0.06, distance_threshold=0.5,
                       measurement_noise0=1e-3, process_noise0=1e-4, noise_estimator="vb")


def stream(seed, N, m=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (N, m))
    return X, (np.sin(2 * X.sum(1)) + 0.1 * rng.normal(size=N))[:, None]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("cfg", [EMRANConfig.paper(), VB], ids=["paper", "vb"])
def test_a_huge_finite_target_is_refused_and_the_learner_carries_on(backend, cfg):
    X, Y = stream(0, 200)
    net = EMRAN(1, 1, cfg, backend=backend).partial_fit(X[:100], Y[:100])
    before = state(net)
    with pytest.raises(ValueError, match="y is too far"):
        net.learn_one(X[100], np.array([1e160]))
    assert_same(before, state(net))
    for x, y in zip(X[100:], Y[100:], strict=True):
        assert np.all(np.isfinite(net.learn_one(x, y).prediction))
    assert np.all(np.abs(net.predict(X)) < 10)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("cfg", [EMRANConfig.paper(), EMRANConfig.paper(adaptive=False), VB,
                                 EMRANConfig.mran(adaptive=True, max_neurons=10)],
                         ids=["paper", "ekf", "vb", "mran"])
def test_a_failed_update_leaves_the_state_exactly_as_before(backend, cfg):
    """An indefinite covariance makes S fail to factor: ArithmeticError on both backends and
    nothing changed (windows, counters, parameters)."""
    X, Y = stream(1, 120)
    net = EMRAN(1, 1, cfg, backend=backend).partial_fit(X[:100], Y[:100])
    assert_an_indefinite_covariance_changes_nothing(net)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_gated_learner_ignores_outliers_of_a_thousand_times_the_signal(backend):
    """1 % of the targets off by +-1000: every one is gated, and the gated learner's test
    error (pooled over seeds: single runs differ by which neurons grew) stays within 10 % of
    its error on the clean stream; the ungated learner's does not."""
    seeds, N = (range(4), 6000) if backend == "c" else (range(1), 200)
    Xt = np.linspace(-2, 2, 400)[:, None]
    truth = np.sin(2 * Xt[:, 0])

    def test_error(cfg, Ytrain, X):
        net = EMRAN(1, 1, cfg, backend=backend)
        batch = net.learn_many(X, Ytrain)
        return np.mean((net.predict(Xt)[:, 0] - truth) ** 2), batch

    gated = VB.replace(gate_probability=0.999)
    clean, dirty, ungated = [], [], []
    for seed in seeds:
        X, Y = stream(seed, N)
        rng = np.random.default_rng(seed + 100)
        outlier = rng.random(N) < 0.01
        Yd = Y.copy()
        Yd[outlier, 0] += 1000 * rng.choice([-1.0, 1.0], int(outlier.sum()))
        clean.append(test_error(gated, Y, X)[0])
        mse, batch = test_error(gated, Yd, X)
        dirty.append(mse)
        assert batch.gated[outlier].all()
        ungated.append(test_error(VB, Yd, X)[0])
    if backend == "c":  # the numpy reference: a short run, the gating only
        assert np.sqrt(np.mean(dirty)) <= 1.1 * np.sqrt(np.mean(clean))
        assert np.sqrt(np.mean(ungated)) > 2 * np.sqrt(np.mean(clean))


def test_gate_patience_follows_a_genuine_jump():
    X, Y = stream(4, 2000)
    Y[1000:] += 5.0
    net = EMRAN(1, 1, VB.replace(gate_probability=0.999, gate_patience=3))
    batch = net.learn_many(X, Y)
    assert batch.gated[1000:1003].all() and not batch.gated[1003]
    assert np.mean(np.abs(batch.errors[-200:, 0])) < 0.3


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("cfg", [EMRANConfig.paper(), VB.replace(gate_probability=0.99),
                                 EMRANConfig.mran(max_neurons=20), EMRANConfig.ran(),
                                 EMRANConfig.online(),
                                 EMRANConfig.mran(max_neurons=20, linear_tail=True)],
                         ids=["paper", "vb-gated", "mran", "ran", "online", "mran-tail"])
def test_learn_many_is_bit_identical_to_the_learn_one_loop(backend, cfg):
    X, Y = stream(5, 1500 if backend != "numpy" else 150, m=2)
    one, many = EMRAN(2, 1, cfg, backend=backend), EMRAN(2, 1, cfg, backend=backend)
    steps = [one.learn_one(x, y) for x, y in zip(X, Y, strict=True)]
    batch = many.learn_many(X, Y)
    assert_same(state(one), state(many))
    np.testing.assert_array_equal(batch.predictions, [s.prediction for s in steps])
    assert batch.grew.tolist() == [s.grew for s in steps]
    assert batch.gated.tolist() == [s.gated for s in steps]
    assert batch.n_neurons.tolist() == [s.n_neurons for s in steps]
    np.testing.assert_array_equal(many.predict_many(X), [one.predict_one(x) for x in X])


def test_learn_many_grows_beyond_the_initial_capacity_and_names_a_failing_row():
    X, Y = stream(6, 600)
    cfg = EMRANConfig.paper(distance_threshold=0.02)
    net = EMRAN(1, 1, cfg)
    net.learn_many(X, Y)
    assert net.n_neurons > 16
    Y2 = Y[:10].copy()
    Y2[7] = 1e160
    with pytest.raises(ValueError, match="row 7"):
        net.learn_many(X[:10], Y2)


def test_max_neurons_needing_absurd_memory_is_refused_before_allocating():
    with pytest.raises(ValueError, match="GiB"):
        EMRAN(10, 1, EMRANConfig.mran(max_neurons=10**5))


@pytest.mark.parametrize("config", [
    EMRANConfig.paper(max_neurons=8),
    EMRANConfig.paper(max_neurons=8, linear_tail=True),
    EMRANConfig.paper(max_neurons=8, relative_thresholds=True),
    EMRANConfig.paper(max_neurons=8, joint_output_weights=True),
    EMRANConfig.mran(max_neurons=8, distance_decay=None),  # the full covariance
], ids=["winner", "tail", "relative", "joint", "full"])
def test_the_memory_check_counts_the_state_the_learner_allocates(monkeypatch, config):
    """The check before allocating uses the size of the float state as allocated (8 bytes a
    double, every mode's buffers): a limit at exactly that size lets the learner be built,
    one byte less refuses it, with both sizes in GiB and the way out for the mode."""
    import emran.network.emran as module

    allocated = EMRAN(3, 2, config).kernel_buffers()[0].nbytes
    monkeypatch.setattr(module, "MAX_STATE_BYTES", allocated)
    assert EMRAN(3, 2, config).kernel_buffers()[0].nbytes == allocated
    monkeypatch.setattr(module, "MAX_STATE_BYTES", allocated - 1)
    full = not config.winner_only
    expected = (f"config.max_neurons=8 would need {allocated / 2**30:.3g} GiB of state for "
                f"n_inputs=3, n_outputs=2{' with the full covariance' if full else ''} "
                f"(limit {(allocated - 1) / 2**30:.3g} GiB): lower max_neurons"
                f"{' or set winner_only=True' if full else ''}")
    with pytest.raises(ValueError) as refused:
        EMRAN(3, 2, config)
    assert str(refused.value) == expected


def rewrite(src, dst, **changes):
    """A copy of a saved learner with some arrays replaced and the checksum recomputed."""
    from emran.network import state_checksum

    with np.load(src) as f:
        arrays = {k: f[k] for k in f.files if k != "checksum"}
    arrays.update(changes)
    arrays["checksum"] = np.array(state_checksum(arrays))
    np.savez(dst, **arrays)


@pytest.mark.parametrize("key, bad", [("weights", "nan"), ("widths", "negative"),
                                      ("P_blocks", "shape"), ("error_window", "inf"),
                                      ("vb_state", "shape"), ("counters", "negative")])
def test_load_validates_every_array_against_the_header(tmp_path, key, bad):
    net = EMRAN(1, 1, VB).partial_fit(*stream(7, 200))
    good = tmp_path / "good.npz"
    net.save(good)
    with np.load(good) as f:
        a = f[key].copy()
    if bad == "nan":
        a.flat[0] = np.nan
    elif bad == "inf":
        a.flat[0] = np.inf
    elif bad == "negative":
        a.flat[0] = -1
    else:
        a = a[:-1]
    rewrite(good, tmp_path / "bad.npz", **{key: a})
    with pytest.raises(ValueError, match=key.split("_")[0]):
        EMRAN.load(tmp_path / "bad.npz")
    assert EMRAN.load(good).n_neurons == net.n_neurons


# ---------------------------------------------------------------- fuzzing
BAD_VALUES = st.one_of(st.just(float("nan")), st.just(float("inf")), st.just(-1.0),
                       st.just(-(10**9)), st.just(2.5), st.just("x"), st.just(None),
                       st.just([1.0]), st.just(True), st.just(1e300))
FIELDS = [f for f in EMRANConfig.__dataclass_fields__]


@settings(deadline=None, max_examples=150)
@given(field=st.sampled_from(FIELDS), value=BAD_VALUES)
def test_config_fuzz_raises_naming_the_field_or_accepts(field, value):
    try:
        cfg = EMRANConfig(**{field: value})
    except (ValueError, TypeError) as err:
        assert field in str(err)
    else:  # an accepted value is a valid one: a learner can be built and fed
        net = EMRAN(1, 1, cfg.replace(max_neurons=cfg.max_neurons and min(cfg.max_neurons, 50))
                    if cfg.input_scale is None else cfg)
        X, Y = stream(8, 20)
        net.learn_many(X, Y)


@settings(deadline=None, max_examples=60)
@given(arg=st.sampled_from(["n_inputs", "n_outputs", "config", "seed", "backend"]),
       value=BAD_VALUES)
def test_constructor_fuzz_raises_naming_the_argument(arg, value):
    kwargs = {"n_inputs": 1, "n_outputs": 1, "config": None, "seed": 0, "backend": "c"}
    kwargs[arg] = value
    try:
        EMRAN(**kwargs)
    except (ValueError, TypeError) as err:
        assert arg in str(err)
    else:
        assert arg in ("seed", "config", "backend") and value is None


@settings(deadline=None, max_examples=60)
@given(which=st.sampled_from(["x", "y"]),
       value=st.one_of(BAD_VALUES, st.lists(st.floats(allow_nan=True), max_size=3)))
def test_learn_one_fuzz_raises_naming_the_argument_and_changes_nothing(which, value):
    net = EMRAN(2, 1, VB).partial_fit(*stream(9, 50, m=2))
    before, ist = state(net), net._is.copy()
    args = {"x": np.zeros(2), "y": np.zeros(1)}
    args[which] = value
    try:
        net.learn_one(args["x"], args["y"])
    except (ValueError, TypeError) as err:
        assert which in str(err)
        assert_same(before, state(net))
        np.testing.assert_array_equal(ist, net._is)


@settings(deadline=None, max_examples=40)
@given(key=st.sampled_from(["bias", "weights", "centers", "widths", "P_lambda0", "P_blocks",
                            "error_window", "measurement_noise_window",
                            "process_noise_window", "low_counts", "vb_state", "counters"]),
       value=st.sampled_from([np.nan, np.inf, -1.0, "shape", "dtype"]))
def test_load_fuzz_raises_value_error(tmp_path_factory, key, value):
    tmp = tmp_path_factory.mktemp("load")
    # the "vb" state is the vb estimator's, the windows the AEKF's (20)-(21): each is in the
    # file of a learner that has that part
    windowed = key in ("measurement_noise_window", "process_noise_window")
    net = EMRAN(1, 1, VB.replace(noise_estimator="windowed") if windowed else VB)
    net.partial_fit(*stream(10, 100))
    net.save(tmp / "good.npz")
    with np.load(tmp / "good.npz") as f:
        a = f[key].copy()
    if value == "shape":
        a = np.concatenate([a.ravel(), a.ravel()[:1]])
    elif value == "dtype":
        a = a.astype(str)
    elif a.size:
        a = a.astype(float)
        a.flat[-1] = value
    rewrite(tmp / "good.npz", tmp / "bad.npz", **{key: a})
    try:
        loaded = EMRAN.load(tmp / "bad.npz")
    except ValueError:
        return
    # accepted only when the change is a valid value: a negative entry where that is allowed
    assert value == -1.0 and key in ("bias", "weights", "centers", "P_lambda0", "P_blocks",
                                     "vb_state")  # a mean, off-diagonal or correlation entry
    assert np.all(np.isfinite(loaded.predict(np.zeros((1, 1)))))
    assert int(loaded._is[_state.N_NEURONS]) == net.n_neurons


# ---------------------------------------------------------------- the entry points by hand
@pytest.mark.parametrize("backend", BACKENDS)
def test_learn_many_with_scaled_inputs_and_quiet_rows_is_the_learn_one_loop(backend):
    """Scaled inputs, and first rows whose target is 0: an empty network that grows nothing
    (||e|| = 0 <= E1) gives the result code 0, a step like any other. The batch's flags are
    booleans, its rows are the loop's."""
    cfg = EMRANConfig.paper(input_scale=(2.0, 0.5), error_threshold=0.05, rms_threshold=0.02)
    X, Y = stream(11, 60, m=2)
    Y[:5] = 0.0
    one, many = EMRAN(2, 1, cfg, backend=backend), EMRAN(2, 1, cfg, backend=backend)
    steps = [one.learn_one(x, y) for x, y in zip(X, Y, strict=True)]
    batch = many.learn_many(X, Y)
    assert batch.n_neurons[:5].tolist() == [0] * 5 and batch.n_neurons[-1] > 0
    assert batch.grew.dtype == bool and batch.gated.dtype == bool
    assert batch.grew.tolist() == [s.grew for s in steps]
    assert batch.pruned.tolist() == [s.pruned for s in steps]
    np.testing.assert_array_equal(batch.predictions, [s.prediction for s in steps])
    np.testing.assert_array_equal(batch.errors, [s.error for s in steps])
    assert_same(state(one), state(many))


@pytest.mark.parametrize("backend", BACKENDS)
def test_learn_many_stops_at_a_failing_row_with_the_rows_before_it_learned(backend):
    X, Y = stream(12, 12)
    Y[7] = 1e160
    net, ref = EMRAN(1, 1, VB, backend=backend), EMRAN(1, 1, VB, backend=backend)
    with pytest.raises(ValueError, match="^row 7: y is too far"):
        net.learn_many(X, Y)
    ref.learn_many(X[:7], Y[:7])
    assert_same(state(ref), state(net))


def test_the_batch_arguments_are_named_with_their_shapes():
    net = EMRAN(2, 1)
    with pytest.raises(ValueError, match=r"^Y must have shape \(N, 1\)"):
        net.learn_many(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="X and Y must have the same number of rows, got 3 and 4"):
        net.learn_many(np.zeros((3, 2)), np.zeros((4, 1)))
    with pytest.raises(ValueError, match=r"^X must have shape \(N, 2\)"):
        net.predict_many(np.zeros((3, 3)))


@pytest.mark.parametrize("backend", BACKENDS)
def test_every_form_of_an_input_predicts_the_same(backend):
    """A list, a float32 array, a non-contiguous view and an integer array are converted to
    the float64 vector the step reads; a wrong length is refused naming x."""
    net = EMRAN(2, 1, VB, backend=backend).partial_fit(*stream(13, 80, m=2))
    x = np.array([0.25, -0.5])
    expected = net.predict_one(x)
    strided = np.array([0.25, 9.0, -0.5, 9.0])[::2]
    assert not strided.flags.c_contiguous
    for form in ([0.25, -0.5], x.astype(np.float32), strided, (0.25, -0.5)):
        np.testing.assert_array_equal(net.predict_one(form), expected)
        np.testing.assert_array_equal(net.predict_many(np.asarray(form)[None, :]), [expected])
    np.testing.assert_array_equal(net.predict_one(np.array([1, 0])), net.predict_one([1.0, 0.0]))
    for bad in ([0.25, -0.5, 1.0], [0.25]):
        with pytest.raises(ValueError, match=r"^x must have shape \(2,\)"):
            net.predict_one(bad)
        with pytest.raises(ValueError, match=r"^x must have shape \(2,\)"):
            net.learn_one(bad, [0.0])


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_float64_target_of_the_wrong_shape_is_refused_naming_y(backend):
    """A float64, C-contiguous y skips the conversion only when its shape is (n,); any other
    shape is refused before the step reads it."""
    net = EMRAN(1, 1, VB, backend=backend).partial_fit(*stream(14, 30))
    before = state(net)
    for bad in (np.zeros(2), np.zeros((1, 1)), np.zeros(0)):
        with pytest.raises(ValueError, match=r"^y must have shape \(1,\)"):
            net.learn_one(np.zeros(1), bad)
    assert_same(before, state(net))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the numpy learner's overflow notes
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("x, y, message, batch_message", [
    ([np.nan], [0.0], "^x must contain only finite", "^X must contain only finite"),
    ([0.0], [np.inf], "^y must contain only finite", "^Y must contain only finite"),
    ([0.0], [1e200], "^y is too far", "^row 0: y is too far"),
])
def test_every_refusal_of_a_sample_is_a_learner_refusal_and_changes_nothing(
        backend, x, y, message, batch_message):
    """Issue 26 (2): the refusals have a type of their own (a ValueError), on both backends,
    for learn_one, learn_many and predict_one; a caller's wrong shape stays a plain
    ValueError, which a controller must not absorb."""
    net = EMRAN(1, 1, VB, backend=backend).partial_fit(*stream(15, 40))
    before = state(net)
    with pytest.raises(LearnerRefusal, match=message):
        net.learn_one(np.array(x), np.array(y))
    with pytest.raises(LearnerRefusal, match=batch_message):
        net.learn_many(np.array([x]), np.array([y]))
    assert_same(before, state(net))
    if not np.isfinite(x).all():
        with pytest.raises(LearnerRefusal, match=message):
            net.predict_one(np.array(x))
        with pytest.raises(LearnerRefusal):
            net.predict_many(np.array([x]))
    with pytest.raises(ValueError) as wrong_shape:
        net.learn_one(np.zeros(2), np.zeros(1))
    assert not isinstance(wrong_shape.value, LearnerRefusal)
