"""Simple uncertainty estimators implementing the estimator protocol of the controllers.

The :class:`~emran.control.SlidingModeController` sees its estimator only through two methods:
``predict_one(x) -> y`` and ``learn_one(x, y)``, with ``x`` the input pattern chi(k) of (33),
``chi(k) = [q_s(k), u_n(k-1), n(k-1)]`` of length 3 n, and ``y`` the uncertainty n (length n).
An EMRAN network, a river model behind an adapter or the objects below all qualify.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from emran.control._checks import finite_array


class Estimator(Protocol):
    """What the controller needs of an uncertainty estimator h: chi -> n_hat."""

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """Estimate n_hat (n,) from the input pattern chi (3 n,)."""
        ...

    def learn_one(self, x: np.ndarray, y: np.ndarray) -> object:
        """Learn one pair (chi, n); the return value is ignored by the controller."""
        ...


def _positive_count(n_outputs) -> int:
    if isinstance(n_outputs, bool) or not isinstance(n_outputs, int | np.integer) or n_outputs < 1:
        raise ValueError(f"n_outputs must be a positive integer, got {n_outputs!r}")
    return int(n_outputs)


def _last_entries(x, n_outputs: int) -> np.ndarray:
    """n(k-1), the last ``n_outputs`` entries of chi(k) of (33), checked finite."""
    try:
        x = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"x must be a 1-D float array, got {x!r}") from exc
    if x.ndim != 1 or x.size < n_outputs:
        raise ValueError(f"x must be 1-D with at least {n_outputs} entries, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError("x must be finite")
    return x[-n_outputs:].copy()


class ZeroEstimator:
    """Predicts n_hat = 0 and learns nothing: the NN-SMC with it is the standard DT-SMC.

    Parameters
    ----------
    n_outputs : int
        Length n of the estimate.

    Examples
    --------
    >>> est = ZeroEstimator(2)
    >>> est.predict_one([0.1, 0.2, 0.0, 0.0, 0.3, 0.4])
    array([0., 0.])
    """

    def __init__(self, n_outputs: int):
        self.n_outputs = _positive_count(n_outputs)

    def predict_one(self, x) -> np.ndarray:
        """Return zeros (n_outputs,)."""
        return np.zeros(self.n_outputs)

    def learn_one(self, x, y) -> None:
        """Ignore the pair."""


class TimeDelayEstimator:
    """Time-delay estimation (TDE): n_hat(k) = n(k-1), the last measured uncertainty.

    n(k-1) is already the last block of the input pattern (33), so no learning is needed: the
    estimate assumes the uncertainty changes little over one sample.

    Parameters
    ----------
    n_outputs : int
        Length n of the estimate; the last ``n_outputs`` entries of chi are returned.

    Examples
    --------
    >>> est = TimeDelayEstimator(2)
    >>> est.predict_one([0.1, 0.2, 0.0, 0.0, 0.3, 0.4])
    array([0.3, 0.4])
    """

    def __init__(self, n_outputs: int):
        self.n_outputs = _positive_count(n_outputs)

    def predict_one(self, x) -> np.ndarray:
        """Return the last ``n_outputs`` entries of ``x`` (a copy), shape (n_outputs,)."""
        return _last_entries(x, self.n_outputs)

    def learn_one(self, x, y) -> None:
        """Ignore the pair: TDE has nothing to learn."""


class DelayResidualEstimator:
    """TDE plus a learned correction: n_hat(k) = n(k-1) + h(chi(k)).

    The wrapped estimator h learns the residual the time-delay estimate leaves, y - n(k-1) (the
    one-sample change of the uncertainty), so with h = 0 this is :class:`TimeDelayEstimator`.
    An ablation of the paper's NN-SMC, which learns n itself.

    Parameters
    ----------
    estimator : object with ``predict_one`` and ``learn_one``
        The correction h: (3 n,) -> (n,).
    n_outputs : int
        Length n of the estimate; n(k-1) is the last ``n_outputs`` entries of chi.

    Examples
    --------
    >>> est = DelayResidualEstimator(ZeroEstimator(2), 2)
    >>> est.predict_one([0.1, 0.2, 0.0, 0.0, 0.3, 0.4])
    array([0.3, 0.4])
    """

    def __init__(self, estimator: Estimator, n_outputs: int):
        if not (callable(getattr(estimator, "predict_one", None))
                and callable(getattr(estimator, "learn_one", None))):
            raise ValueError("estimator must have predict_one(x) and learn_one(x, y) methods")
        self.estimator = estimator
        self.n_outputs = _positive_count(n_outputs)

    def predict_one(self, x) -> np.ndarray:
        """Return n(k-1) + h(x), shape (n_outputs,)."""
        delayed = _last_entries(x, self.n_outputs)
        correction = finite_array("estimator.predict_one(x)", self.estimator.predict_one(x),
                                  (self.n_outputs,))
        return delayed + correction

    def learn_one(self, x, y):
        """Train h on (x, y - n(k-1)); returns what the wrapped ``learn_one`` returns."""
        delayed = _last_entries(x, self.n_outputs)
        y = finite_array("y", y, (self.n_outputs,))
        return self.estimator.learn_one(x, y - delayed)
