"""emran.compat.sklearn.EMRANRegressor: scikit-learn's estimator checks and the adapter contract."""

import dataclasses
import inspect
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("sklearn")

from sklearn.base import clone  # noqa: E402
from sklearn.exceptions import NotFittedError  # noqa: E402
from sklearn.model_selection import GridSearchCV  # noqa: E402
from sklearn.utils.estimator_checks import (  # noqa: E402
    check_array_api_input,
    parametrize_with_checks,
)

from emran import EMRAN, EMRANConfig  # noqa: E402
from emran.compat.sklearn import EMRANRegressor  # noqa: E402

# Checks that contradict a fixed-size online network. None does: the checks on sample order
# only permute the rows given to predict, which is row-wise. A skip added here must carry its
# reason; sklearn itself skips the pandas checks when pandas is not installed.
EXPECTED_FAILED_CHECKS = {}


@parametrize_with_checks([EMRANRegressor()],
                         expected_failed_checks=lambda estimator: EXPECTED_FAILED_CHECKS)
def test_sklearn_estimator_checks(estimator, check):
    if getattr(check, "func", None) is check_array_api_input:
        in_array_api_process(check)
    else:
        check(estimator)


def in_array_api_process(check):
    """Run sklearn's array-API check where it runs: scipy reads SCIPY_ARRAY_API once, when it
    is imported, and without it sklearn skips the check; a process of its own keeps the mode
    out of every other test."""
    call = (f"check_array_api_input({', '.join(map(repr, check.args))}, EMRANRegressor(), "
            + ", ".join(f"{k}={v!r}" for k, v in check.keywords.items()) + ")")
    code = ("from sklearn.utils.estimator_checks import check_array_api_input\n"
            "from emran.compat.sklearn import EMRANRegressor\n" + call)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "SCIPY_ARRAY_API": "1"}, timeout=600)
    assert run.returncode == 0, run.stderr  # a skip (SkipTest) fails here too


def _data(n=200, m=2, n_outputs=1, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, m))
    Y = np.column_stack([np.sin(X[:, 0] + k) * np.cos(X[:, -1]) for k in range(n_outputs)])
    return X, Y


def test_parameters_are_the_config_fields():
    names = set(inspect.signature(EMRANRegressor).parameters)
    fields = {f.name for f in dataclasses.fields(EMRANConfig)}
    assert names == fields | {"config", "n_passes", "seed"}


def test_fit_equals_the_array_learner_fed_the_rows_in_order():
    X, Y = _data(n_outputs=2)
    model = EMRANRegressor(config="mran", max_neurons=12, n_passes=2, seed=1).fit(X, Y)
    net = EMRAN(2, 2, EMRANConfig.mran(max_neurons=12), seed=1)
    net.partial_fit(X, Y).partial_fit(X, Y)
    np.testing.assert_array_equal(model.predict(X), net.predict(X))
    assert model.n_neurons_ == net.n_neurons == model.network_.n_neurons
    assert (model.n_features_in_, model.n_outputs_) == (2, 2)


def test_partial_fit_continues_where_fit_stopped():
    X, Y = _data()
    halves = EMRANRegressor().partial_fit(X[:100], Y[:, 0][:100]).partial_fit(X[100:], Y[100:])
    whole = EMRANRegressor().fit(X, Y[:, 0])
    np.testing.assert_array_equal(halves.predict(X), whole.predict(X))
    assert halves.n_neurons_ == whole.n_neurons_


def test_refit_starts_afresh():
    X, Y = _data()
    model = EMRANRegressor()
    first = model.fit(X, Y).predict(X)
    model.partial_fit(X[::-1], Y[::-1])
    np.testing.assert_array_equal(model.fit(X, Y).predict(X), first)


def test_prediction_shape_follows_the_number_of_outputs():
    X, Y = _data(n_outputs=3)
    assert EMRANRegressor().fit(X, Y[:, 0]).predict(X[:5]).shape == (5,)
    assert EMRANRegressor().fit(X, Y[:, :1]).predict(X[:5]).shape == (5,)
    assert EMRANRegressor().fit(X, Y).predict(X[:5]).shape == (5, 3)


def test_bad_parameters_raise_in_fit_naming_them():
    X, Y = _data(n=10)
    for params, name in (({"overlap": -1.0}, "overlap"), ({"n_passes": 0}, "n_passes"),
                         ({"config": "fast"}, "config"), ({"seed": 1.5}, "seed"),
                         ({"input_scale": (1.0,)}, "input_scale")):
        model = EMRANRegressor(**params)  # sklearn's rule: __init__ only stores
        with pytest.raises(ValueError, match=name):
            model.fit(X, Y)
        assert not hasattr(model, "network_")


def test_bad_partial_fit_leaves_the_network_unchanged():
    X, Y = _data()
    model = EMRANRegressor().fit(X, Y)
    before = model.predict(X)
    bad = X[:5].copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        model.partial_fit(bad, Y[:5])
    with pytest.raises(ValueError, match="features"):
        model.partial_fit(X[:5, :1], Y[:5])
    with pytest.raises(ValueError, match="output"):
        model.partial_fit(X[:5], np.column_stack([Y[:5], Y[:5]]))
    np.testing.assert_array_equal(model.predict(X), before)


def test_unfitted_predict_raises():
    with pytest.raises(NotFittedError):
        EMRANRegressor().predict(np.zeros((2, 2)))


def test_preset_and_config_object_and_input_scale_list():
    X, Y = _data()
    cfg = EMRANConfig.ran(max_neurons=8)
    by_object = EMRANRegressor(config=cfg).fit(X, Y)
    by_name = EMRANRegressor(config="ran", max_neurons=8).fit(X, Y)
    assert by_object.network_.config == by_name.network_.config == cfg
    scaled = EMRANRegressor(input_scale=[2.0, 4.0]).fit(X, Y)
    assert scaled.network_.config.input_scale == (2.0, 4.0)


@pytest.mark.parametrize("name", ["paper", "online", "trajectory", "mran", "ran"])
def test_every_preset_is_reached_by_its_name(name):
    """The names the docstring lists are the presets of EMRANConfig, by the same name."""
    X, Y = _data(n=60)
    fitted = EMRANRegressor(config=name).fit(X, Y)
    assert fitted.network_.config == getattr(EMRANConfig, name)()


def test_clone_and_grid_search():
    X, Y = _data(n=120)
    model = EMRANRegressor(config="mran", max_neurons=10)
    assert clone(model).get_params() == model.get_params()
    search = GridSearchCV(model, {"overlap": [0.4, 0.8]}, cv=2).fit(X, Y[:, 0])
    assert search.best_params_["overlap"] in (0.4, 0.8)
    assert search.best_estimator_.network_.config.overlap == search.best_params_["overlap"]


def test_learns_the_hermite_function():
    """The docstring's setting: MRAN preset, 1500 training rows, R^2 on 500 held-out rows."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-4, 4, size=(2000, 1))
    y = 1.1 * (1 - X[:, 0] + 2 * X[:, 0] ** 2) * np.exp(-X[:, 0] ** 2 / 2)
    model = EMRANRegressor(config="mran").fit(X[:1500], y[:1500])
    assert model.score(X[1500:], y[1500:]) > 0.99
    assert model.n_neurons_ <= 40
