"""The simple estimators of emran.control.estimators."""

import numpy as np
import pytest

from emran.control import DelayResidualEstimator, TimeDelayEstimator, ZeroEstimator


class Recorder:
    def __init__(self, output):
        self.output, self.learned = np.asarray(output), []

    def predict_one(self, x):
        return self.output

    def learn_one(self, x, y):
        self.learned.append((np.array(x), np.array(y)))
        return "step"


CHI = np.array([0.1, 0.2, 1.0, -1.0, 0.003, -0.004])  # [q, u_n(k-1), n(k-1)]


def test_time_delay_returns_a_copy_of_the_last_uncertainty():
    est = TimeDelayEstimator(2)
    out = est.predict_one(CHI)
    np.testing.assert_array_equal(out, [0.003, -0.004])
    out[0] = 99.0
    assert CHI[4] == 0.003
    assert est.learn_one(CHI, [1.0, 2.0]) is None


def test_delay_residual_adds_the_correction_and_learns_the_change():
    inner = Recorder([0.001, 0.002])
    est = DelayResidualEstimator(inner, 2)
    np.testing.assert_allclose(est.predict_one(CHI), [0.004, -0.002])
    assert est.learn_one(CHI, [0.005, -0.001]) == "step"
    x, y = inner.learned[0]
    np.testing.assert_array_equal(x, CHI)
    np.testing.assert_allclose(y, [0.002, 0.003])


def test_zero_estimator():
    np.testing.assert_array_equal(ZeroEstimator(3).predict_one(np.ones(9)), np.zeros(3))


@pytest.mark.parametrize("factory", [TimeDelayEstimator, ZeroEstimator])
@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_bad_n_outputs(factory, n):
    with pytest.raises(ValueError, match="n_outputs"):
        factory(n)


def test_bad_inputs():
    with pytest.raises(ValueError, match="x"):
        TimeDelayEstimator(4).predict_one(np.ones(3))
    with pytest.raises(ValueError, match="estimator"):
        DelayResidualEstimator(object(), 2)
    with pytest.raises(ValueError, match="estimator"):
        DelayResidualEstimator(Recorder([np.nan, 0.0]), 2).predict_one(CHI)
    inner = Recorder([0.0, 0.0])
    with pytest.raises(ValueError, match="y"):
        DelayResidualEstimator(inner, 2).learn_one(CHI, [np.nan, 0.0])
    assert inner.learned == []
