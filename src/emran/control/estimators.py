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


class SecondOrderDelayEstimator:
    """Second-order time-delay estimation: n_hat(k) = 2 n(k-1) - n(k-2), the uncertainty
    extrapolated linearly from its last two measurements (PAPER-NOTES 28).

    Exact on an uncertainty that changes at a constant rate (a ramp), where the first-order
    estimate n(k-1) lags by one sample's change; the price is the noise: with white noise of
    variance s^2 on n, the estimate's is 5 s^2 against TDE's s^2. The older measurement n(k-2)
    is the last block of the pattern chi(k-1) of the pair the controller offers at sample k
    (:meth:`learn_one`), n(k-1) that of chi(k); before any pair the estimate is n(k-1).

    Parameters
    ----------
    n_outputs : int
        Length n of the estimate.

    Examples
    --------
    >>> est = SecondOrderDelayEstimator(1)
    >>> chi = lambda q, u, n: np.array([q, u, n])   # chi(k) = [q(k), u_n(k-1), n(k-1)]
    >>> est.learn_one(chi(0.0, 0.0, 0.1), [0.2])    # the pair (chi(k-1), n(k-1)): n(k-2) = 0.1
    >>> est.predict_one(chi(0.0, 0.0, 0.2))         # 2 * 0.2 - 0.1
    array([0.3])
    """

    def __init__(self, n_outputs: int):
        self.n_outputs = _positive_count(n_outputs)
        self._older: np.ndarray | None = None

    def predict_one(self, x) -> np.ndarray:
        """Return 2 n(k-1) - n(k-2), n(k-1) the last ``n_outputs`` entries of ``x``."""
        delayed = _last_entries(x, self.n_outputs)
        if self._older is None:
            return delayed
        return 2.0 * delayed - self._older

    def learn_one(self, x, y) -> None:
        """Keep n(k-2), the last block of the pair's pattern ``x`` = chi(k-1); ``y`` = n(k-1)
        is checked, and read again from chi(k) when predicting."""
        older = _last_entries(x, self.n_outputs)
        finite_array("y", y, (self.n_outputs,))
        self._older = older


class DisturbanceObserver:
    """A discrete disturbance observer of n: the measured uncertainty through a first-order
    low-pass Q-filter, n_hat(k) = a n_hat(k-1) + (1 - a) n(k-1), a = exp(-2 pi f_c T)
    (PAPER-NOTES 28).

    The disturbance observer of Ohnishi, Shibata and Murakami (IEEE/ASME Trans. Mechatronics
    1(1), 1996), whose disturbance estimate is the measured one through a low-pass Q, in the
    discrete form of a first-order Q held over each sample (the zero-order-hold equivalent of
    2 pi f_c / (s + 2 pi f_c)); on the Euler model (25) the measured disturbance is n(k-1), so
    the time-delay estimate (Youcef-Toumi and Ito, ASME J. Dyn. Syst. Meas. Control 112(1),
    1990) is the observer with Q = 1 (a = 0, f_c -> infinity). A lower cut-off trades lag for
    noise: in steady state its variance is (1 - a) / (1 + a) of the noise's.

    Parameters
    ----------
    n_outputs : int
        Length n of the estimate.
    cutoff : float
        f_c, Hz (> 0); ``math.inf`` gives a = 0, the time-delay estimate.
    dt : float
        Sampling time T, s (> 0).

    Examples
    --------
    >>> dob = DisturbanceObserver(1, cutoff=np.log(2.0) / (2 * np.pi), dt=1.0)  # a = 1/2
    >>> for _ in range(3):
    ...     dob.learn_one(np.zeros(3), [1.0])      # a unit step of n
    ...     print(dob.predict_one(np.zeros(3)))
    [0.5]
    [0.75]
    [0.875]
    """

    def __init__(self, n_outputs: int, cutoff: float, dt: float):
        self.n_outputs = _positive_count(n_outputs)
        for name, value in (("cutoff", cutoff), ("dt", dt)):
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating) or (
                    np.isnan(value) or value <= 0.0 or (name == "dt" and np.isinf(value))):
                raise ValueError(f"{name} must be a number > 0 (cutoff may be inf, dt must be "
                                 f"finite), got {value!r}")
        self.cutoff, self.dt = float(cutoff), float(dt)
        self.pole = float(np.exp(-2.0 * np.pi * self.cutoff * self.dt))  # inf -> 0.0
        self.state = np.zeros(self.n_outputs)

    @classmethod
    def from_pole(cls, n_outputs: int, pole: float, dt: float) -> DisturbanceObserver:
        """The observer of filter pole ``pole`` = a in [0, 1) at sampling time ``dt``
        (f_c = -ln(a) / (2 pi T); a = 0 is the time-delay estimate).

        >>> DisturbanceObserver.from_pole(2, 0.0, 0.01).pole, DisturbanceObserver.from_pole(
        ...     2, 0.5, 0.01).pole
        (0.0, 0.5)
        """
        if isinstance(pole, bool) or not isinstance(pole, int | float | np.floating) or not (
                0.0 <= pole < 1.0):
            raise ValueError(f"pole must be a number in [0, 1), got {pole!r}")
        cutoff = np.inf if pole == 0.0 else -np.log(pole) / (2.0 * np.pi * dt)
        observer = cls(n_outputs, float(cutoff), dt)
        observer.pole = float(pole)  # exactly, not through exp(log(.))
        return observer

    def predict_one(self, x) -> np.ndarray:
        """Return the filtered estimate (a copy), shape (n_outputs,); ``x`` is only checked."""
        _last_entries(x, self.n_outputs)
        return self.state.copy()

    def learn_one(self, x, y) -> None:
        """Filter the measured n(k-1) = ``y``: state <- a state + (1 - a) y."""
        _last_entries(x, self.n_outputs)
        y = finite_array("y", y, (self.n_outputs,))
        # Q(z) = (1 - a) / (1 - a z^-1) on the measured uncertainty
        self.state = self.pole * self.state + (1.0 - self.pole) * y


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
        self.estimator = _estimator(estimator)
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


def _estimator(estimator):
    """``estimator`` as it is, once it is checked to have the protocol's two methods."""
    if not (callable(getattr(estimator, "predict_one", None))
            and callable(getattr(estimator, "learn_one", None))):
        raise ValueError("estimator must have predict_one(x) and learn_one(x, y) methods")
    return estimator


GUARD_WINDOW = 50
"""Samples of the running mean squares :class:`GuardedEstimator` compares (an exponential
weight 1 / 50, 0.5 s at T = 0.01 s: the default length of the AEKF's noise windows)."""


class GuardedEstimator:
    """An estimate kept to what the wrapped learner knows: its output h(chi) only where the
    learner has earned it, else 0 (the prior).

    Three rules, each from what the learner has shown on the data (PAPER-NOTES 25):

    - **range**: the output is clipped to +-m, m_i the largest |y_i| among the targets h has
      learned. Beyond that range an RBF network's output is an artefact of its units, not
      something it was taught: where chi leaves the region the network was fitted on, units of
      large, cancelling weights can put out several times any n ever measured, and the
      cancelling term (31) turns that into a voltage kick (PAPER-NOTES 21);
    - **gate**: after a pair the learner gated (``LearnStep.gated``: its innovation beyond the
      gate's chi-square bound, PAPER-NOTES 16), data it does not explain by its own test, the
      estimate is 0 until it learns a pair again (and the gated target does not widen m);
    - **record**: the output is used only while its running mean square error on the pairs
      learned (prediction before learning, weight 1 / :data:`GUARD_WINDOW`) is below that of
      the estimate 0 (the mean square of the targets): the learner has to beat its prior on
      the latest data to be used, and at the start it has not.

    Under the time-delay prior (:class:`DelayResidualEstimator`) the estimate 0 is the
    time-delay estimate. A departure from the paper.

    Parameters
    ----------
    estimator : object with ``predict_one`` and ``learn_one``
        The estimator h: (3 n,) -> (n,); its ``learn_one`` may return an object with a
        ``gated`` attribute (an EMRAN's ``LearnStep``).
    n_outputs : int
        Length n of the estimate.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> class Constant:
    ...     gate = False
    ...     def predict_one(self, x):
    ...         return np.array([0.5, -0.3])
    ...     def learn_one(self, x, y):
    ...         return SimpleNamespace(gated=self.gate)
    >>> est = GuardedEstimator(Constant(), 2)
    >>> est.predict_one(np.zeros(6))  # no record yet: the prior
    array([0., 0.])
    >>> for _ in range(3):
    ...     _ = est.learn_one(np.zeros(6), [0.6, -0.2])  # closer than 0 to these targets
    >>> est.predict_one(np.zeros(6))  # used, clipped to the targets' range
    array([ 0.5, -0.2])
    >>> est.estimator.gate = True
    >>> _ = est.learn_one(np.zeros(6), [3.0, 3.0])
    >>> est.predict_one(np.zeros(6)), est.bound
    (array([0., 0.]), array([0.6, 0.2]))
    """

    def __init__(self, estimator: Estimator, n_outputs: int):
        self.estimator = _estimator(estimator)
        self.n_outputs = _positive_count(n_outputs)
        # [m_1 .. m_n, 1 after a gated pair, mean square error of h, of 0]: one array, which
        # the compiled loop (emran.study.compiled) shares and updates in place
        self.state = np.zeros(self.n_outputs + 3)
        # whether the wrapped learn_one reports the pair's error y - h(x) before its update
        # (an EMRAN's LearnStep.error): unknown (None) until the first pair has shown it
        self._reports_error = None

    @property
    def bound(self) -> np.ndarray:
        """m (n_outputs,): the largest |target| learned per output (a copy)."""
        return self.state[: self.n_outputs].copy()

    @property
    def trusted(self) -> bool:
        """Whether the output is used: the last pair was not gated and the learner's running
        mean square error is below the prior's."""
        n = self.n_outputs
        return not self.state[n] and self.state[n + 1] < self.state[n + 2]

    def predict_one(self, x) -> np.ndarray:
        """h(x) clipped to +-``bound`` while ``trusted``, else zeros; shape (n_outputs,)."""
        raw = finite_array("estimator.predict_one(x)", self.estimator.predict_one(x),
                           (self.n_outputs,))
        if not self.trusted:
            return np.zeros(self.n_outputs)
        m = self.state[: self.n_outputs]
        return np.clip(raw, -m, m)

    def learn_one(self, x, y):
        """Train h on (x, y) and update the three rules' state from the pair (module
        docstring); returns what the wrapped ``learn_one`` returns (a pair it raised on leaves
        the state as it was).

        The record rule needs the error of h before it learns the pair. A wrapped
        ``learn_one`` that returns it (an ``error`` of shape (n_outputs,), as an EMRAN's
        ``LearnStep``) is asked once: the first pair checks it against y - h(x) predicted
        before learning, and while it agrees later pairs take it from the step instead of a
        second prediction (the compiled loop takes the kernel's too). Any other estimator is
        asked for h(x) before every pair.
        """
        n = self.n_outputs
        y = finite_array("y", y, (n,), copy=False)
        before = None
        if not self._reports_error:
            before = finite_array("estimator.predict_one(x)", self.estimator.predict_one(x),
                                  (n,))
        out = self.estimator.learn_one(x, y)
        error = _reported_error(out, n)
        if before is not None:
            # the step's error is used only if it is the one predicted before learning
            predicted = y - before
            self._reports_error = error is not None and np.array_equal(error, predicted)
            error = predicted
        elif error is None:  # it stopped reporting one: its error after learning, this once
            self._reports_error = False
            error = y - finite_array("estimator.predict_one(x)",
                                     self.estimator.predict_one(x), (n,))
        gated = bool(getattr(out, "gated", False))
        self.state[n] = float(gated)
        if not gated:
            m = self.state[:n]
            np.maximum(m, np.abs(y), out=m)
        weight = 1.0 / GUARD_WINDOW
        self.state[n + 1] += weight * (_square_sum(error) - self.state[n + 1])
        self.state[n + 2] += weight * (_square_sum(y) - self.state[n + 2])
        return out


def _reported_error(step, n: int):
    """``step.error`` as a float array of shape (n,), or None if the step carries none."""
    error = getattr(step, "error", None)
    if not isinstance(error, np.ndarray) or error.shape != (n,) or error.dtype != np.float64:
        return None
    return error


def _square_sum(v) -> float:
    """sum_i v_i^2 added in index order (as the compiled loop adds it)."""
    total = 0.0
    for a in v.tolist():  # Python floats: the same double arithmetic, without numpy scalars
        total += a * a
    return total
