"""Metrics at the edges of their arguments: the smallest inputs (38)-(39) accept, worked by hand,
the strict test of (39), the integer inputs a float conversion protects, and the bad arguments,
each refused with a message that names it (the mutation run of metrics.py left these unchecked).
"""

import numpy as np
import pytest
from scipy import stats

from emran import metrics


def test_autocovariance_at_lag_zero_is_the_mean_square():
    # (38) at tau = 0: R(0) = (1/K) sum e(k)^2 = (1 + 4 + 1) / 3
    R = metrics.sample_autocovariance([1.0, -2.0, 1.0], 0)
    np.testing.assert_allclose(R, [[2.0]])


def test_autocovariance_up_to_the_largest_lag_k_minus_one():
    # K = 4, S = 3: R(tau) = (1/4) sum_{k=1}^{4-tau} e(k) e(k+tau) of an alternating sequence
    # has 4 - tau products, each (-1)^tau
    R = metrics.sample_autocovariance([1.0, -1.0, 1.0, -1.0], 3)
    np.testing.assert_allclose(R[:, 0], [1.0, -0.75, 0.5, -0.25])


def test_whiteness_at_one_lag_and_the_fewest_samples():
    # K = 2, S = 1: R(0) = (1 + 4)/2 = 2.5, R(1) = (1 * 2)/2 = 1, zeta = 2 * 1^2 / 2.5^2 (39)
    result = metrics.whiteness_test([1.0, 2.0], lags=1, level=0.05)
    assert result.statistic == pytest.approx(2 * 1.0 / 2.5**2)
    assert result.threshold == pytest.approx(stats.chi2.ppf(0.95, 1))
    assert result.lags == 1


def test_a_residual_whose_first_lag_vanishes_is_tested_not_refused():
    # R(1) = 0 but R(0) = 2/4 != 0; R(2) = (1 * -1)/4: zeta = 4 (0 + 1/16) / (1/4) = 1 (39)
    result = metrics.whiteness_test([1.0, 0.0, -1.0, 0.0], lags=2, level=0.05)
    assert result.statistic == pytest.approx(1.0)


def test_a_statistic_equal_to_the_threshold_fails(monkeypatch):
    # (39) accepts when zeta < chi^2_rho(S), strictly: with the threshold set to the statistic
    # 2 * 1 / 2.5^2 of the K = 2, S = 1 case above, the column is not accepted
    monkeypatch.setattr(metrics.stats.chi2, "ppf", lambda q, df: 0.32)
    result = metrics.whiteness_test([1.0, 2.0], lags=1, level=0.05)
    assert result.statistic == 0.32 and result.threshold == 0.32
    assert result.passed is False


def test_two_logged_steps_give_one_residual():
    # e(k) = n_measured[k+1] - n_hat[k] needs N >= 2 steps; N = 2 gives exactly one residual
    np.testing.assert_array_equal(metrics.estimation_residuals([[0.0], [3.0]], [[1.0], [9.0]]),
                                  [[2.0]])


def test_a_single_sample_is_inside_or_not():
    assert metrics.fraction_inside(np.array([True])) == 1.0
    assert metrics.fraction_inside(np.array([False])) == 0.0


def test_integer_inputs_are_measured_as_floats():
    # as unsigned 8-bit integers, 1 - 2 would wrap to 255 and 100^2 to 16
    u = np.array([2, 1, 3], dtype=np.uint8)
    assert metrics.control_total_variation(u) == 3.0
    assert metrics.residual_mse(np.array([100], dtype=np.int8)) == 10000.0


def test_a_1d_input_gives_a_python_float():
    # the docstrings promise a float for a 1-D input (np.float64 prints differently in numpy 2)
    assert type(metrics.iae([0.1, -0.2], 0.01)) is float
    assert type(metrics.residual_mse([1.0, 2.0])) is float


@pytest.mark.parametrize("call, message", [
    (lambda: metrics.iae(["a", "b"], 0.01), "error must be a float array"),
    (lambda: metrics.iae([0.1], "x"), "dt must be a positive number"),
    (lambda: metrics.ise([np.nan], 0.01), "error must be finite"),
    (lambda: metrics.max_error([np.nan]), "error must be finite"),
    (lambda: metrics.control_total_variation([np.nan]), "u must be finite"),
    (lambda: metrics.residual_mse([np.nan]), "residuals must be finite"),
    (lambda: metrics.estimation_residuals([[np.nan], [0.0]], [[0.0], [0.0]]),
     "n_measured must be finite"),
    (lambda: metrics.estimation_residuals([[0.0], [0.0]], [[np.nan], [0.0]]),
     "n_hat must be finite"),
    (lambda: metrics.estimation_residuals([[0.0]], [[0.0]]), "n_measured must have shape .* 2"),
    # a valid n_measured and a one-step n_hat: n_hat's length is refused, not the shapes' match
    (lambda: metrics.estimation_residuals([[0.0], [0.0]], [[0.0]]), "n_hat must have shape .* 2"),
    (lambda: metrics.sample_autocovariance([np.nan, 0.0], 1), "residuals must be finite"),
    (lambda: metrics.sample_autocovariance([1.0, 2.0], 2), "residuals must have shape .* 3"),
    (lambda: metrics.whiteness_test([1.0, 2.0], lags=2), "residuals must have shape .* 3"),
    # too few samples and a bad level: the samples, checked first, are named
    (lambda: metrics.whiteness_test([1.0, 2.0], lags=2, level=2.0), "residuals must have shape"),
    (lambda: metrics.whiteness_test([1.0, 2.0], lags=1, level="x"), "level must be a number"),
    (lambda: metrics.whiteness_test([1.0, 2.0], lags=1, level=0.0), "level must lie in"),
    (lambda: metrics.fraction_inside(np.array([[True, False]])), "inside must be"),
    (lambda: metrics.fraction_inside(np.array([True, False]), start=True), "start must be"),
])
def test_bad_arguments_are_refused_naming_them(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("lags", [-1, 1.5, True, "2"])
def test_autocovariance_refuses_a_lag_count_that_is_not_a_non_negative_integer(lags):
    with pytest.raises(ValueError, match="lags must be a non-negative integer"):
        metrics.sample_autocovariance([1.0, 2.0, 3.0], lags)


@pytest.mark.parametrize("lags", [0, -1, 1.5, True])
def test_whiteness_refuses_a_lag_count_that_is_not_a_positive_integer(lags):
    with pytest.raises(ValueError, match="lags must be a positive integer"):
        metrics.whiteness_test([1.0, 2.0, 3.0], lags)
