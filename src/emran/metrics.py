"""Performance measures of the experiments: tracking error integrals, chattering, residual tests.

Errors are given in rad, sampled every ``dt`` seconds, as arrays of shape (N,) or (N, n) (one
column per joint); error measures are reported in degrees (PAPER-NOTES 11: the paper's IAE (40)
has no unit; we use deg*s and compare ratios between controllers).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import stats

#: Default number S of lags of the whiteness test (38)-(39). The paper does not give S; 20 lags
#: (0.2 s at T = 0.01 s) cover the correlation times of an estimator error that follows the
#: arm's motion, while K >> S keeps the chi-square approximation of (39) good.
DEFAULT_LAGS = 20


class WhitenessResult(NamedTuple):
    """Result of :func:`whiteness_test`, one entry per residual column.

    Attributes
    ----------
    statistic : (m,) zeta_i^{K,S} of (39) (a float for a 1-D input).
    threshold : chi^2_rho(S), the upper ``level`` quantile of chi^2(S).
    passed : (m,) bool, statistic < threshold (the column is accepted as white; a bool for a
        1-D input).
    lags : S.
    level : rho.
    """

    statistic: np.ndarray
    threshold: float
    passed: np.ndarray
    lags: int
    level: float


def _samples(name: str, values, min_samples: int = 1) -> np.ndarray:
    """Return ``values`` as a finite float64 array (N,) or (N, n) with N >= ``min_samples``."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a float array of shape (N,) or (N, n)") from exc
    if array.ndim not in (1, 2) or array.shape[0] < min_samples or array.size == 0:
        raise ValueError(f"{name} must have shape (N,) or (N, n) with N >= {min_samples}, "
                         f"got {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite")
    return array


def _positive_dt(dt) -> float:
    try:
        dt = float(dt)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"dt must be a positive number, got {dt!r}") from exc
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive number, got {dt}")
    return dt


def _unit(degrees: bool) -> float:
    return np.rad2deg(1.0) if degrees else 1.0


def iae(error, dt: float, *, degrees: bool = True):
    """Integral of the absolute error (40), per joint, deg*s (rad*s with ``degrees=False``).

    The integral is the rectangle sum over the N samples, IAE = T sum_k |pi(k)|, i.e. the error
    held over each sample period (duration N T).

    Parameters
    ----------
    error : (N,) or (N, n)
        Tracking error pi(k) in rad.
    dt : float
        Sampling time T, s.

    Returns
    -------
    float or (n,)

    Examples
    --------
    >>> iae(np.deg2rad([1.0, -2.0, 3.0]), dt=0.5)
    3.0
    """
    error = _samples("error", error)
    # (40) IAE = integral_0^Tt |pi_i(t)| dt
    return _per_column(np.abs(error).sum(axis=0) * _positive_dt(dt) * _unit(degrees))


def ise(error, dt: float, *, degrees: bool = True):
    """Integral of the squared error, T sum_k pi(k)^2, per joint, deg^2*s (rad^2*s).

    Examples
    --------
    >>> ise(np.deg2rad([1.0, -2.0]), dt=0.1)
    0.5
    """
    error = _samples("error", error)
    return _per_column(((error * _unit(degrees)) ** 2).sum(axis=0) * _positive_dt(dt))


def rms_error(error, *, degrees: bool = True):
    """Root mean square error per joint, deg (rad).

    Examples
    --------
    >>> round(rms_error(np.deg2rad([3.0, -4.0])), 4)
    3.5355
    """
    error = _samples("error", error)
    return _per_column(np.sqrt(np.mean(error**2, axis=0)) * _unit(degrees))


def max_error(error, *, degrees: bool = True):
    """Largest absolute error per joint, deg (rad).

    Examples
    --------
    >>> max_error(np.deg2rad([[1.0, -5.0], [-2.0, 4.0]]))
    array([2., 5.])
    """
    error = _samples("error", error)
    return _per_column(np.abs(error).max(axis=0) * _unit(degrees))


def control_total_variation(u):
    """Chattering measure: total variation sum_k |u(k+1) - u(k)| per joint, in the unit of u.

    Examples
    --------
    >>> control_total_variation([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0]])
    array([3., 0.])
    """
    u = _samples("u", u)
    return _per_column(np.abs(np.diff(u, axis=0)).sum(axis=0))


def residual_mse(residuals):
    """Mean square of the estimation residuals e = n - n_hat, per output.

    Examples
    --------
    >>> residual_mse([[1.0, 0.0], [-3.0, 2.0]])
    array([5., 2.])
    """
    residuals = _samples("residuals", residuals)
    return _per_column(np.mean(residuals**2, axis=0))


def estimation_residuals(n_measured, n_hat) -> np.ndarray:
    """Residuals e(k) = n(k) - n_hat(k) from the per-step logs of the controller, (N - 1, n).

    At step k the controller reports the estimate n_hat(k) but the measurement n(k-1) (n(k) is
    known only at k+1, PAPER-NOTES 6), so the logs are shifted by one sample:
    e(k) = n_measured[k+1] - n_hat[k]. This is the a-priori error of the estimator (its
    prediction before it learned the pair), as in section IV-B.

    Parameters
    ----------
    n_measured, n_hat : (N, n)
        ``SMCStep.n`` and ``SMCStep.n_hat`` stacked over the N steps.

    Examples
    --------
    >>> estimation_residuals([[0.0], [1.0], [2.0]], [[0.5], [1.5], [9.0]])
    array([[0.5],
           [0.5]])
    """
    n_measured = _samples("n_measured", n_measured, min_samples=2)
    n_hat = _samples("n_hat", n_hat, min_samples=2)
    if n_measured.shape != n_hat.shape:
        raise ValueError(f"n_measured and n_hat must have the same shape, got {n_measured.shape} "
                         f"and {n_hat.shape}")
    return n_measured[1:] - n_hat[:-1]


def sample_autocovariance(residuals, lags: int) -> np.ndarray:
    """R_hat(tau) of (38) for tau = 0..S, shape (S + 1, m) (one column per residual).

    R_hat(tau) = (1/K) sum_{k=1}^{K-tau} e(k) e(k+tau): the paper's normalisation 1/K for every
    lag, the sum over the products available in K samples, no mean removed (a biased
    estimator is not white). ``lags`` is S, 0 <= S < K.

    >>> sample_autocovariance([1.0, -1.0, 1.0, -1.0], 1)[:, 0]
    array([ 1.  , -0.75])
    """
    if isinstance(lags, bool) or not isinstance(lags, int | np.integer) or lags < 0:
        raise ValueError(f"lags must be a non-negative integer, got {lags!r}")
    residuals = _samples("residuals", residuals, min_samples=int(lags) + 1)
    e = residuals.reshape(len(residuals), -1)
    K = e.shape[0]
    # (38) R(tau) = 1/K sum_k e(k) e(k + tau)
    return np.stack([np.einsum("ij,ij->j", e[: K - tau], e[tau:]) / K
                     for tau in range(lags + 1)])


def whiteness_test(residuals, lags: int = DEFAULT_LAGS, level: float = 0.005) -> WhitenessResult:
    """Whiteness test (38)-(39) of each residual column against the chi-square threshold.

    zeta = K / R(0)^2 sum_{tau=1}^{S} R(tau)^2 (39) is asymptotically chi^2(S) for white
    residuals; a column passes when zeta < chi^2_rho(S), the quantile with upper tail ``level``.

    Parameters
    ----------
    residuals : (K,) or (K, m)
        Residual sequences e_i, one per column.
    lags : int
        S, default :data:`DEFAULT_LAGS`; 1 <= S < K.
    level : float
        rho in (0, 1), the probability of rejecting a white sequence (paper: 0.005).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> result = whiteness_test(rng.standard_normal((2000, 2)))
    >>> result.passed
    array([ True,  True])
    >>> round(result.threshold, 2)
    40.0
    """
    if isinstance(lags, bool) or not isinstance(lags, int | np.integer) or lags < 1:
        raise ValueError(f"lags must be a positive integer, got {lags!r}")
    residuals = _samples("residuals", residuals, min_samples=int(lags) + 1)
    try:
        level = float(level)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"level must be a number in (0, 1), got {level!r}") from exc
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    R = sample_autocovariance(residuals, int(lags))
    if np.any(R[0] == 0.0):
        raise ValueError("residuals must not contain an identically zero column (R(0) = 0)")
    K = residuals.shape[0]
    # (39) zeta = K / R(0)^2 sum_{tau=1}^{S} R(tau)^2
    statistic = K * (R[1:] ** 2).sum(axis=0) / R[0] ** 2
    threshold = float(stats.chi2.ppf(1.0 - level, int(lags)))
    passed = statistic < threshold
    if residuals.ndim == 1:
        statistic, passed = float(statistic[0]), bool(passed[0])
    return WhitenessResult(statistic=statistic, threshold=threshold, passed=passed,
                           lags=int(lags), level=level)


def fraction_inside(inside, start: int = 0) -> float:
    """Fraction of the samples from index ``start`` on with the surface inside the sector.

    Parameters
    ----------
    inside : (N,) bool
        ||sigma~(k)|| <= rho_s per sample.
    start : int
        First sample counted (e.g. ``round(2.0 / dt)`` to skip the first 2 s); 0 <= start < N.

    Examples
    --------
    >>> fraction_inside([False, True, True, False, True], start=1)
    0.75
    """
    flags = np.asarray(inside)
    if flags.ndim != 1 or flags.size == 0 or flags.dtype != np.bool_:
        raise ValueError(f"inside must be a non-empty 1-D bool array, got {flags.dtype} "
                         f"{flags.shape}")
    if isinstance(start, bool) or not isinstance(start, int | np.integer) \
            or not 0 <= start < flags.size:
        raise ValueError(f"start must be an integer index in [0, {flags.size}), got {start!r}")
    return float(np.mean(flags[start:]))


def _per_column(values: np.ndarray):
    """A reduction of a 1-D input as a float, of an (N, n) input as an array (n,)."""
    return float(values) if np.ndim(values) == 0 else values


TIE_LEVEL = 0.95
"""Confidence of :func:`paired_comparison`: a mean paired difference inside its two-sided
95 % interval of zero is a tie (a paired t-test at the 5 % level)."""


class PairedComparison(NamedTuple):
    """Result of :func:`paired_comparison` of two controllers' figures on the same seeds.

    Attributes
    ----------
    difference : mean over the seeds of a - b (negative: ``a`` is lower).
    uncertainty : half-width of the :data:`TIE_LEVEL` confidence interval of that mean, from
        Student's t with (seeds - 1) degrees of freedom; 0 with one seed (nothing to estimate
        it from, so any difference counts).
    verdict : -1 where ``a`` is lower beyond the uncertainty, 1 where ``b`` is, 0 a tie.
    """

    difference: float
    uncertainty: float
    verdict: int


def paired_comparison(a, b, level: float = TIE_LEVEL) -> PairedComparison:
    """Compare two controllers' figures (e.g. IAE) paired over the seeds they share.

    ``a[s]`` and ``b[s]`` come from the same seed s (the same sensor noise), so the seed's own
    luck cancels in d_s = a_s - b_s. A difference no larger than the confidence half-width
    t_{(1 + level)/2, S-1} std(d) / sqrt(S) is a tie: the seeds do not tell the two apart.
    With a single seed the half-width is 0 and the figures are compared as they are.

    >>> paired_comparison([1.0, 2.0, 3.0], [1.1, 2.1, 3.1]).verdict
    -1
    >>> paired_comparison([1.0, 2.0, 3.0], [1.2, 1.9, 3.0]).verdict
    0
    >>> paired_comparison([2.0], [1.0])
    PairedComparison(difference=1.0, uncertainty=0.0, verdict=1)
    """
    a = _samples("a", a)
    b = _samples("b", b)
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(f"a and b must be 1-D of the same length (one figure per seed), got "
                         f"shapes {a.shape} and {b.shape}")
    if not (isinstance(level, float | int) and 0.0 < level < 1.0):
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    d = a - b
    mean = float(d.mean())
    half = 0.0
    if d.size > 1:
        half = float(stats.t.ppf(0.5 + level / 2.0, d.size - 1) * d.std(ddof=1)
                     / np.sqrt(d.size))
    verdict = 0 if abs(mean) <= half else (-1 if mean < 0.0 else 1)
    return PairedComparison(mean, half, verdict)


def ratio_interval(a, b, level: float = TIE_LEVEL) -> tuple[float, float, float]:
    """(ratio, low, high): the geometric mean over the seeds of a_s / b_s and its ``level``
    confidence interval, from :func:`paired_comparison` of log a against log b (a ratio of
    positive figures, e.g. IAE, is compared on the log scale, where a / b and b / a are
    symmetric).

    >>> ratio_interval([2.0, 4.0], [1.0, 2.0])
    (2.0, 2.0, 2.0)
    >>> r, low, high = ratio_interval([1.0, 1.2, 0.9], [1.0, 1.0, 1.0])
    >>> low < r < high and round(r, 4)
    1.0260
    """
    a, b = _samples("a", a), _samples("b", b)
    if np.any(a <= 0.0) or np.any(b <= 0.0):
        raise ValueError("a and b must be positive (a ratio of IAE-like figures)")
    diff, half, _ = paired_comparison(np.log(a), np.log(b), level)
    return float(np.exp(diff)), float(np.exp(diff - half)), float(np.exp(diff + half))
