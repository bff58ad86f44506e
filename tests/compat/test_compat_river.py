"""emran.compat.river.EMRANRegressor: river's estimator checks and the dict <-> array contract."""

import numpy as np
import pytest

pytest.importorskip("river")

from river import checks, datasets  # noqa: E402

from emran import EMRAN, EMRANConfig  # noqa: E402
from emran.compat.river import EMRANRegressor  # noqa: E402

# River's checks that a fixed-size network could contradict (emerging, disappearing and
# shuffled features, bounded memory) all pass under the documented feature rule, so none is
# skipped. A skip added here must carry its reason.
SKIPPED_CHECKS = {}

# seed left unset on purpose: river then also runs check_seeding_is_idempotent
_CHECKED = EMRANRegressor()


def _check_id(check):
    dataset = getattr(check, "keywords", {}).get("dataset")
    return check.__name__ if dataset is None else f"{check.__name__}[{type(dataset).__name__}]"


@pytest.mark.parametrize("check", list(checks.yield_checks(_CHECKED)), ids=_check_id)
def test_river_estimator_checks(check):
    if check.__name__ in SKIPPED_CHECKS:
        pytest.skip(SKIPPED_CHECKS[check.__name__])
    check(_CHECKED.clone())


def _stream(n=300, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 3))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] * X[:, 2]
    return [({"b": float(u), "a": float(v), "c": float(w)}, float(t))
            for (u, v, w), t in zip(X, y, strict=True)]


def _state(model):
    net = model.network
    return (model.features, net.n_neurons, net.bias.tobytes(), net.weights.tobytes(),
            net.centers.tobytes(), net.widths.tobytes(), net.covariance.tobytes())


def test_equals_the_array_learner_on_sorted_features():
    """The adapter is EMRAN on the values in sorted-key order, bit for bit."""
    data = _stream()
    model = EMRANRegressor(config="mran", seed=3, max_neurons=15)
    net = EMRAN(3, 1, EMRANConfig.mran(max_neurons=15), seed=3)
    for x, y in data:
        vector = np.array([x["a"], x["b"], x["c"]])
        assert model.predict_one(x) == net.predict_one(vector)[0]
        model.learn_one(x, y)
        net.learn_one(vector, np.array([y]))
    assert model.features == ("a", "b", "c")
    assert model.n_neurons == net.n_neurons > 0
    np.testing.assert_array_equal(model.network.centers, net.centers)


def test_key_order_has_no_effect_bit_for_bit():
    data = _stream()
    forward, backward = EMRANRegressor(), EMRANRegressor()
    for x, y in data:
        reversed_x = dict(reversed(list(x.items())))
        assert forward.predict_one(x) == backward.predict_one(reversed_x)
        forward.learn_one(x, y)
        backward.learn_one(reversed_x, y)
    assert _state(forward) == _state(backward)


def test_missing_features_count_as_zero_and_unseen_ones_are_ignored():
    model = EMRANRegressor()
    for x, y in _stream(100):
        model.learn_one(x, y)
    x = {"a": 0.3, "b": -0.2, "c": 1.1}
    assert model.predict_one({"a": 0.3, "c": 1.1}) == model.predict_one({**x, "b": 0.0})
    assert model.predict_one({**x, "new": 7.0}) == model.predict_one(x)
    before = _state(model)
    twin = EMRANRegressor()
    for x_, y_ in _stream(100):
        twin.learn_one(x_, y_)
    model.learn_one({"a": 0.3, "c": 1.1, "new": 7.0}, 0.5)
    twin.learn_one({"a": 0.3, "b": 0.0, "c": 1.1}, 0.5)
    assert _state(model) == _state(twin) != before


def test_prediction_before_learning_is_the_empty_networks_output():
    model = EMRANRegressor()
    assert model.predict_one({"a": 1.0}) == 0.0
    assert model.network is None and model.features is None and model.n_neurons == 0


@pytest.mark.parametrize(("x", "y", "name"), [
    ({"a": float("nan"), "b": 1.0, "c": 0.0}, 1.0, "x"),
    ({"a": 1.0, "b": float("inf"), "c": 0.0}, 1.0, "x"),
    ({"a": "one", "b": 1.0, "c": 0.0}, 1.0, "x"),
    ({"a": None, "b": 1.0, "c": 0.0}, 1.0, "x"),
    ({"a": 1.0, "b": 1.0, "c": 0.0}, float("nan"), "y"),
    ({"a": 1.0, "b": 1.0, "c": 0.0}, "big", "y"),
])
def test_bad_input_raises_and_leaves_the_model_unchanged(x, y, name):
    fresh = EMRANRegressor()
    with pytest.raises(ValueError, match=name):
        fresh.learn_one(x, y)
    assert fresh.network is None and fresh.features is None

    model = EMRANRegressor()
    for x_, y_ in _stream(50):
        model.learn_one(x_, y_)
    before = _state(model)
    with pytest.raises(ValueError, match=name):
        model.learn_one(x, y)
    assert _state(model) == before


def test_empty_first_sample_is_refused():
    model = EMRANRegressor()
    with pytest.raises(ValueError, match="at least one feature"):
        model.learn_one({}, 1.0)
    assert model.network is None


def test_parameters_validate_and_clone_keeps_config_changes():
    with pytest.raises(ValueError, match="overlap"):
        EMRANRegressor(overlap=-1.0)
    with pytest.raises(ValueError, match="unknown EMRANConfig fields"):
        EMRANRegressor(not_a_field=1)
    with pytest.raises(ValueError, match="config"):
        EMRANRegressor(config="fast")
    with pytest.raises(ValueError, match="seed"):
        EMRANRegressor(seed=1.5)
    model = EMRANRegressor(config="ran", seed=2, max_neurons=7)
    for x, y in _stream(40):
        model.learn_one(x, y)
    clone = model.clone()
    assert clone._get_params() == {"config": "ran", "seed": 2, "max_neurons": 7}
    assert clone.network is None
    clone.learn_one(*_stream(1)[0])
    assert clone.network.config == EMRANConfig.ran(max_neurons=7)
    assert model.clone({"max_neurons": 9})._get_params()["max_neurons"] == 9


def test_input_scale_of_the_wrong_length_is_refused_on_the_first_sample():
    model = EMRANRegressor(input_scale=(1.0, 2.0))
    with pytest.raises(ValueError, match="input_scale"):
        model.learn_one({"a": 1.0, "b": 2.0, "c": 3.0}, 1.0)
    assert model.network is None


def test_learns_a_river_dataset_better_than_the_mean():
    """TrumpApproval behind a scaler, capped at 20 neurons: beats the running mean.

    Measured: MAE 1.45 against 1.57 for the running mean (river's LinearRegression: 1.31).
    """
    from river import evaluate, metrics, preprocessing, stats

    model = preprocessing.StandardScaler() | EMRANRegressor(max_neurons=20)
    mae = evaluate.progressive_val_score(datasets.TrumpApproval(), model, metrics.MAE()).get()
    mean, baseline = stats.Mean(), metrics.MAE()
    for _, y in datasets.TrumpApproval():
        baseline.update(y, mean.get())
        mean.update(y)
    assert mae < 0.95 * baseline.get()


def test_a_deep_copy_continues_like_the_original():
    import copy

    model = EMRANRegressor()
    data = _stream(200)
    for x, y in data[:5]:
        model.learn_one(x, y)
    twin = copy.deepcopy(model)
    for x, y in data[5:]:
        model.learn_one(x, y)
        twin.learn_one(x, y)
    assert _state(twin) == _state(model)
