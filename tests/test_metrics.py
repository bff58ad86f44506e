"""Metrics on hand-derived cases; the whiteness test (38)-(39) on white and coloured noise."""

import numpy as np
import pytest
from scipy import stats

from emran import metrics

DEG = np.pi / 180.0


def test_error_integrals_by_hand():
    e = np.array([[1.0, -2.0], [-3.0, 0.0], [2.0, 2.0]]) * DEG
    np.testing.assert_allclose(metrics.iae(e, 0.01), [0.06, 0.04])  # (1+3+2) deg * 0.01 s
    np.testing.assert_allclose(metrics.ise(e, 0.01), [0.14, 0.08])  # (1+9+4) deg^2 * 0.01 s
    np.testing.assert_allclose(metrics.rms_error(e), [np.sqrt(14 / 3), np.sqrt(8 / 3)])
    np.testing.assert_allclose(metrics.max_error(e), [3.0, 2.0])
    np.testing.assert_allclose(metrics.iae(e, 0.01, degrees=False), [0.06 * DEG, 0.04 * DEG])
    assert metrics.iae(e[:, 0], 0.5) == pytest.approx(3.0)


def test_iae_of_a_sine_approaches_the_integral():
    t = np.arange(0, 2 * np.pi, 1e-4)
    # integral of |sin| over a period is 4 (rad*s), i.e. 4 * 180 / pi deg*s
    assert metrics.iae(np.sin(t), 1e-4) == pytest.approx(4 / DEG, rel=1e-6)


def test_total_variation_and_residual_mse():
    u = np.array([[0.0, 1.0], [1.0, 1.0], [-1.0, 1.0], [0.0, 0.5]])
    np.testing.assert_allclose(metrics.control_total_variation(u), [4.0, 0.5])
    np.testing.assert_allclose(metrics.residual_mse([[1.0, 2.0], [3.0, 0.0]]), [5.0, 2.0])


def test_estimation_residuals_align_the_one_step_late_measurement():
    n_hat = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    n_measured = np.array([[0.0, 0.0], [1.5, 2.5], [2.0, 5.0]])  # row k holds n(k-1)
    np.testing.assert_array_equal(metrics.estimation_residuals(n_measured, n_hat),
                                  [[0.5, 0.5], [-1.0, 1.0]])
    with pytest.raises(ValueError, match="shape"):
        metrics.estimation_residuals(n_measured, n_hat[:, :1])


def test_autocovariance_by_hand():
    R = metrics.sample_autocovariance(np.array([1.0, 2.0, -1.0, 0.5]), lags=2)
    # K = 4: R(0) = (1+4+1+0.25)/4, R(1) = (2-2-0.5)/4, R(2) = (-1+1)/4
    np.testing.assert_allclose(R[:, 0], [6.25 / 4, -0.5 / 4, 0.0])


def test_whiteness_statistic_by_hand():
    e = np.array([1.0, 2.0, -1.0, 0.5])
    result = metrics.whiteness_test(e, lags=2, level=0.05)
    R0, R1 = 6.25 / 4, -0.5 / 4
    assert result.statistic == pytest.approx(4 * R1**2 / R0**2)  # (39)
    assert result.threshold == pytest.approx(stats.chi2.ppf(0.95, 2))
    assert result.passed is True and result.lags == 2 and result.level == 0.05


def test_white_noise_is_rejected_at_the_nominal_rate():
    rng = np.random.default_rng(12345)
    columns, level = 1000, 0.05
    result = metrics.whiteness_test(rng.standard_normal((3000, columns)), level=level)
    rejected = int(np.sum(~result.passed))
    low, high = stats.binom.ppf([0.0005, 0.9995], columns, level)  # 99.9 % band around 50
    assert low <= rejected <= high
    strict = metrics.whiteness_test(rng.standard_normal((3000, 200)))  # paper's level 0.005
    assert np.mean(strict.passed) >= 0.97


def test_ar1_residuals_fail():
    rng = np.random.default_rng(7)
    w = rng.standard_normal((3000, 3))
    e = np.zeros_like(w)
    for k in range(1, len(w)):
        e[k] = 0.9 * e[k - 1] + w[k]
    result = metrics.whiteness_test(e)
    assert not result.passed.any()
    assert np.all(result.statistic > 10 * result.threshold)


def test_fraction_inside():
    flags = np.array([False] * 10 + [True] * 30 + [False] * 10)
    assert metrics.fraction_inside(flags) == 0.6
    assert metrics.fraction_inside(flags, start=10) == 0.75


@pytest.mark.parametrize("call, name", [
    (lambda: metrics.iae([0.1, np.nan], 0.01), "error"),
    (lambda: metrics.iae(np.zeros((2, 2, 2)), 0.01), "error"),
    (lambda: metrics.iae([0.1], 0.0), "dt"),
    (lambda: metrics.rms_error([]), "error"),
    (lambda: metrics.control_total_variation([[np.inf]]), "u"),
    (lambda: metrics.whiteness_test(np.ones(10), lags=10), "residuals"),
    (lambda: metrics.whiteness_test(np.ones(10), lags=0), "lags"),
    (lambda: metrics.whiteness_test(np.ones(10), lags=2, level=1.0), "level"),
    (lambda: metrics.whiteness_test(np.zeros(10), lags=2), "residuals"),
    (lambda: metrics.fraction_inside([1, 0]), "inside"),
    (lambda: metrics.fraction_inside([True, False], start=2), "start"),
])
def test_bad_input_raises_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_paired_comparison_by_hand():
    # d = [1, -1, 2, 0]: mean 0.5, std sqrt(5/3), half-width t(0.975, 3) std / 2
    a, b = [3.0, 1.0, 4.0, 2.0], [2.0, 2.0, 2.0, 2.0]
    out = metrics.paired_comparison(a, b)
    half = stats.t.ppf(0.975, 3) * np.sqrt(5.0 / 3.0) / 2.0
    assert out.difference == pytest.approx(0.5) and out.uncertainty == pytest.approx(half)
    assert out.verdict == 0  # 0.5 < 2.05: a tie
    # the same mean difference on every seed has no uncertainty: b is lower
    assert metrics.paired_comparison([2.5, 2.5], [2.0, 2.0]) == (0.5, 0.0, 1)
    # a consistent difference is not a tie; at a lower confidence the interval shrinks
    d = [0.2, 0.25, 0.15]  # mean 0.2, half-width t(0.975, 2) 0.05 / sqrt(3) = 0.124
    assert metrics.paired_comparison(d, [0.0] * 3).verdict == 1
    assert metrics.paired_comparison([0.1, 0.3, -0.1], [0.0] * 3).verdict == 0
    assert metrics.paired_comparison([0.1, 0.3, -0.1], [0.0] * 3, level=0.5).verdict == 1


def test_paired_comparison_at_its_edges():
    # no difference at all is a tie: |mean| = half-width = 0, with one seed or two
    assert metrics.paired_comparison([1.0, 2.0], [1.0, 2.0]) == (0.0, 0.0, 0)
    assert metrics.paired_comparison([1.0], [1.0]) == (0.0, 0.0, 0)
    # one seed: no spread to estimate, a half-width of 0, the figures compared as they are
    assert metrics.paired_comparison([2.0], [1.0]) == (1.0, 0.0, 1)
    assert metrics.paired_comparison([1.0], [2.0]) == (-1.0, 0.0, -1)
    # two seeds already give an interval: d = [1, 3], std sqrt(2), t(0.975, 1) sqrt(2) / sqrt(2)
    out = metrics.paired_comparison([1.0, 3.0], [0.0, 0.0])
    assert out.uncertainty == pytest.approx(stats.t.ppf(0.975, 1), rel=1e-12)
    assert out.difference == 2.0 and out.verdict == 0


@pytest.mark.parametrize("level", [0.0, 1.0, 1.5, -0.1, "0.9", None])
def test_paired_comparison_refuses_a_level_outside_0_1(level):
    with pytest.raises(ValueError, match=r"^level must be in \(0, 1\), got "):
        metrics.paired_comparison([1.0, 2.0], [0.0, 0.0], level=level)
    for inside in (1e-9, 1.0 - 1e-9):
        assert metrics.paired_comparison([1.0, 2.0], [0.0, 0.0], level=inside).difference == 1.5


def test_paired_comparison_cancels_the_seeds_luck():
    rng = np.random.default_rng(3)
    luck = rng.normal(0.0, 1.0, 8)  # per-seed noise shared by both controllers
    a = 2.0 + luck + rng.normal(0.0, 1e-3, 8)
    b = 2.01 + luck + rng.normal(0.0, 1e-3, 8)
    # unpaired, a 0.01 difference is lost in the seeds' spread of 1; paired it is clear
    assert metrics.paired_comparison(a, b).verdict == -1
    assert metrics.paired_comparison(b, a).verdict == 1
    shifted = metrics.paired_comparison(a + 5.0 * luck, b + 5.0 * luck)
    assert shifted.verdict == -1 and shifted.difference == pytest.approx(
        metrics.paired_comparison(a, b).difference)


@pytest.mark.parametrize("a, b, name", [([1.0, 2.0], [1.0], "a and b"),
                                        ([[1.0, 2.0]], [[1.0, 2.0]], "a and b"),
                                        ([1.0, np.nan], [1.0, 2.0], "^a must be finite"),
                                        ([1.0, 2.0], [np.inf, 2.0], "^b must be finite")])
def test_paired_comparison_refuses_unpaired_figures(a, b, name):
    with pytest.raises(ValueError, match=name):
        metrics.paired_comparison(a, b)


def test_ratio_interval_by_hand():
    """The geometric mean of the paired ratios and its t interval on the log scale; b = 0 or
    a = 0 refused (a ratio of IAE-like figures)."""
    ratio, low, high = metrics.ratio_interval([2.0, 8.0], [1.0, 2.0])  # ratios 2 and 4
    assert ratio == pytest.approx(np.sqrt(8.0))  # their geometric mean
    half = 12.706204736174707 * np.std(np.log([2.0, 4.0]), ddof=1) / np.sqrt(2)  # t_0.975(1)
    assert (low, high) == pytest.approx((np.sqrt(8) * np.exp(-half), np.sqrt(8) * np.exp(half)))
    with pytest.raises(ValueError, match="positive"):
        metrics.ratio_interval([1.0, 0.0], [1.0, 1.0])


    with pytest.raises(ValueError, match="positive"):
        metrics.ratio_interval([1.0, 1.0], [1.0, -1.0])
    ratio, low, high = metrics.ratio_interval([2.0, 8.0], [1.0, 2.0], level=0.5)
    half = stats.t.ppf(0.75, 1) * np.std(np.log([2.0, 4.0]), ddof=1) / np.sqrt(2)
    assert (low, high) == pytest.approx((np.sqrt(8) * np.exp(-half), np.sqrt(8) * np.exp(half)))


def test_ratio_interval_takes_any_positive_figures_and_names_a_bad_one():
    ratio, low, high = metrics.ratio_interval([0.5, 0.25], [1.0, 0.5])  # ratios 1/2, 1/2
    assert (ratio, low, high) == pytest.approx((0.5, 0.5, 0.5))
    with pytest.raises(ValueError, match="positive"):
        metrics.ratio_interval([1.0, 1.0], [1.0, 0.0])
    for name, args in (("a", ([1.0, np.nan], [1.0, 1.0])), ("b", ([1.0, 1.0], [np.inf, 1.0]))):
        with pytest.raises(ValueError, match=f"^{name} "):
            metrics.ratio_interval(*args)
