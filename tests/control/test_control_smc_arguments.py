"""The sliding mode controller's argument checks at the edges the mutation run left unchecked
(docs/mutation/smc.txt: `_lambda_matrix` and `__init__`): each bad argument is refused naming
it, and each accepted form of Lambda gives the matrix (27) means."""

from types import SimpleNamespace

import numpy as np
import pytest

from emran.control import SlidingModeController
from stand_ins import IdentityModel


def smc(model=None, **changes):
    args = dict(dt=0.01, voltage_limit=10.0, rho_s=0.1, g_norm=10.0) | changes
    return SlidingModeController(IdentityModel() if model is None else model, **args)


def test_lambda_as_eigenvalues_as_a_scalar_and_as_a_matrix():
    np.testing.assert_array_equal(smc(lambda_=(0.9, 0.8)).Lambda, np.diag([0.9, 0.8]))
    full = np.array([[0.5, 0.1], [0.0, 0.6]])
    np.testing.assert_array_equal(smc(lambda_=full).Lambda, full)
    # numbers given as text are numbers (float64), as every other argument reads them
    assert smc(lambda_=("0.5", "0.25")).Lambda.dtype == np.float64
    np.testing.assert_array_equal(smc(lambda_=[["0.5", "0"], ["0", "0.5"]]).Lambda,
                                  np.diag([0.5, 0.5]))


@pytest.mark.parametrize("lambda_, message", [
    (np.zeros((2, 3)), r"lambda_ must be a finite square matrix, got shape \(2, 3\)"),
    (np.zeros((3, 2)) + 0.1, r"lambda_ must be a finite square matrix, got shape \(3, 2\)"),
    ("abc", "lambda_ must be the eigenvalues"),
    (0.7, "lambda_ must be the eigenvalues"),  # a scalar is neither form
    ((), "lambda_ must be a number or a non-empty"),
    (np.zeros((2, 2, 2)), "lambda_ must be the eigenvalues"),
])
def test_a_bad_lambda_is_refused_naming_it(lambda_, message):
    with pytest.raises(ValueError, match=message):
        smc(lambda_=lambda_)


def test_a_bad_alpha_is_refused_naming_it():
    with pytest.raises(ValueError, match="alpha"):
        smc(alpha=float("nan"))


@pytest.mark.parametrize("model", [
    SimpleNamespace(f=lambda q, qd: np.zeros(2)),       # no g
    SimpleNamespace(g=lambda q: np.eye(2)),             # no f
    SimpleNamespace(f=lambda q, qd: np.zeros(2), g=1.0),  # g not callable
])
def test_a_model_without_both_f_and_g_is_refused(model):
    with pytest.raises(ValueError, match="model must have methods f"):
        smc(model=model)


@pytest.mark.parametrize("estimator", [
    SimpleNamespace(predict_one=lambda x: np.zeros(2)),  # cannot learn
    SimpleNamespace(learn_one=lambda x, y: None),        # cannot predict
    SimpleNamespace(predict_one=lambda x: np.zeros(2), learn_one=1.0),
])
def test_an_estimator_without_both_methods_is_refused(estimator):
    with pytest.raises(ValueError, match="estimator"):
        smc(estimator=estimator)


@pytest.mark.parametrize("bad", ["f", "g"])
def test_a_model_that_fails_at_a_state_is_a_model_fault_not_a_measurement_one(bad):
    class Failing(IdentityModel):
        def f(self, q, qd):
            return np.full(2, np.nan) if bad == "f" else super().f(q, qd)

        def g(self, q):
            return np.full((2, 2), np.nan) if bad == "g" else super().g(q)

    controller = smc(model=Failing())
    u = controller.step(np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    assert np.isfinite(u).all() and controller.last.fault == "model"
