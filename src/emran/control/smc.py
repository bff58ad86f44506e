"""Discrete-time sliding mode control of section III-B, (27)-(32), with an optional estimator.

The arm is seen through its nominal Euler model (25),

    q_s(k+1)    = q_s(k) + T qdot_s(k)
    qdot_s(k+1) = qdot_s(k) + T f(k) + T g(k) u(k) + n(k),

with f, g from a model object (any object with ``f(q, qd) -> (n,)`` and ``g(q) -> (n, n)``, so that
qddot = f + g u) and n(k) = T (Delta f + Delta g u) the uncertainty (26). Without an estimator this
is the paper's standard DT-SMC; with one (an EMRAN network, TDE, ...) it is the NN-SMC.

The law itself, one function per formula and its one compiled form (the C library's, which the
exported controller runs too), is :mod:`emran.control.law`; this module is the controller: the
order of a step, the estimator and the fallbacks. The formulas are importable from here too.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import numpy as np

from emran.control import _fast, law
from emran.control._checks import per_joint, positive, scalar
from emran.control._fallback import fallback_step
from emran.control.estimators import Estimator
from emran.control.law import (  # noqa: F401 - the formulas, re-exported where they were
    cancelling_term,
    equivalent_control,
    in_sector,
    measured_uncertainty,
    normalised_surface,
    reaching_term,
    sliding_surface,
    sliding_variable,
)
from emran.network import LearnerRefusal

#: Table II's sector width rho_s, sized for the ERICC arm of the paper (not for ours; see
#: PAPER-NOTES 9 and :meth:`SlidingModeController.from_bounds`).
PAPER_RHO_S = 0.0859
PAPER_TABLE2 = {"lambda_": (0.92, 0.91), "alpha": 0.95, "theta": (0.1624, 0.5019)}
"""Table II's Lambda (eigenvalues of a diagonal Lambda of (27)), alpha of (29) and Theta of
(31) for joints 2 and 3: the law's defaults (its sector rho_s is :data:`PAPER_RHO_S`)."""

OUTSIDE_RULES = ("paper", "zero")

FAULTS = ("measurement", "model", "estimate", "learning", "law")
"""What a step can fall back from (``SMCStep.fault``): a non-finite q or qd, or one so large that
the law overflows (hold); f or g not finite or g singular at the measured state (hold); an
estimate that is not finite, overflows (31) or whose estimator raised (the law with n_hat = 0);
a ``learn_one`` that raised (the pair is dropped, the step goes on); (31) failing even with
n_hat = 0 (hold)."""

ESTIMATOR_FAILURES = (ArithmeticError, np.linalg.LinAlgError, LearnerRefusal)
"""What an estimator may raise on a sample it cannot take (overflow, a filter that fails to
factor, an EMRAN's refusal of a sample, such as a target so far from its prediction that the
squared error overflows); the step falls back instead of stopping the controller. Other errors,
a plain ValueError among them (a wrong shape is a bug of the caller), propagate."""


class Model(Protocol):
    """The nominal model the controller needs: qddot = f(q, qd) + g(q) u.

    A model may also offer ``f_and_g(q, qd) -> (f, g)``, both at one state (a compiled fast
    path such as :meth:`emran.robots.NominalModel.f_and_g`); the controller then calls it
    instead of ``f`` and ``g``.
    """

    def f(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Drift f (n,) in rad/s^2."""
        ...

    def g(self, q: np.ndarray) -> np.ndarray:
        """Input matrix g (n, n) in (rad/s^2)/V."""
        ...


class SMCStep(NamedTuple):
    """Diagnostics of one :meth:`SlidingModeController.step` at sample k (arrays of shape (n,)).

    Attributes
    ----------
    s : s(k) of (28), rad.
    sigma : sigma(k) of (29), rad.
    sigma_tilde : sigma~(k) of (32), V.
    sigma_tilde_norm : ||sigma~(k)||, compared with rho_s.
    inside : ||sigma~(k)|| <= rho_s (the estimate is used only then).
    u_eq : equivalent control (30), V.
    u_n : the switching/cancelling term (31), V.
    u : applied voltage u_eq + u_n saturated at +-voltage_limit, V.
    saturated : whether any joint was clipped.
    n : measured uncertainty n(k-1) of (25), rad/s per sample (zeros at the first step).
    n_hat : estimate n_hat(k) (zeros without an estimator), rad/s per sample.
    chi : input pattern chi(k) = [q_s(k), u_n(k-1), n(k-1)] of (33), shape (3 n,).
    fault : "" for a normal step, else one of :data:`FAULTS` (what the step fell back from).
    """

    s: np.ndarray
    sigma: np.ndarray
    sigma_tilde: np.ndarray
    sigma_tilde_norm: float
    inside: bool
    u_eq: np.ndarray
    u_n: np.ndarray
    u: np.ndarray
    saturated: bool
    n: np.ndarray
    n_hat: np.ndarray
    chi: np.ndarray
    fault: str = ""


def _lambda_matrix(lambda_) -> np.ndarray:
    expected = "lambda_ must be the eigenvalues (n,) of a diagonal Lambda or an (n, n) matrix"
    try:
        array = np.array(lambda_, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{expected}, got {lambda_!r}") from exc
    if array.ndim not in (1, 2):
        raise ValueError(f"{expected}, got {lambda_!r}")
    if array.ndim == 1:
        array = np.diag(per_joint("lambda_", array))
    if array.shape[0] != array.shape[1] or array.shape[0] == 0 or not np.isfinite(array).all():
        raise ValueError(f"lambda_ must be a finite square matrix, got shape {array.shape}")
    eigenvalues = np.linalg.eigvals(array)
    if np.any(np.abs(eigenvalues) >= 1.0):
        raise ValueError(f"lambda_ must have eigenvalues |lambda_i| < 1 (27), got {eigenvalues}")
    return array


class SlidingModeController:
    """Discrete-time sliding mode controller (27)-(32); with an estimator, the NN-SMC.

    At each sample k the law is u = sat(u_eq + u_n): u_eq of (30) makes sigma(k+1) = 0 for the
    nominal model, and u_n of (31) either drives sigma towards the sector ||sigma~|| <= rho_s
    (outside) or cancels the estimated uncertainty n_hat (inside).

    Parameters
    ----------
    model : object with ``f(q, qd) -> (n,)`` and ``g(q) -> (n, n)``
        Nominal model, qddot = f + g u.
    dt : float
        Sampling time T, s.
    voltage_limit : float or (n,)
        U_M per joint, V; the output is clipped to +-voltage_limit.
    rho_s : float
        Sector width of (32) (compare ||sigma~||), V. For our arm compute it from the model's
        bounds (:meth:`from_bounds`); Table II's value is :data:`PAPER_RHO_S`.
    g_norm : float
        g_M + rho_g of (32), the bound on ||g + Delta g||, (rad/s^2)/V.
    lambda_ : (n,) or (n, n)
        Lambda of (27): its eigenvalues (a diagonal Lambda) or the matrix; |eig| < 1.
        Default Table II.
    alpha : float
        alpha of (29), 0 < |alpha| < 1. Default Table II.
    theta : float or (n,)
        Per-joint Theta = diag(theta) of (31), each in (0, 1) (PAPER-NOTES 2). Default Table II.
    estimator : object with ``predict_one`` and ``learn_one``, optional
        Estimate n_hat(k) = h(chi(k)) of the uncertainty; None gives the standard DT-SMC
        (n_hat = 0 inside the sector).
    outside : {"paper", "zero"}
        u_n outside the sector: "paper" is (31)'s fixed direction
        Theta (||sigma~|| - rho_s) [1/sqrt(n), ...]^T; "zero" is u_n = 0, which satisfies the
        same decreasing condition (37) (PAPER-NOTES 2).

    Notes
    -----
    Order of a step with an estimator (PAPER-NOTES 6): n(k-1) is computed from the measured
    velocities, the previous sample's f(k-1), g(k-1) and the voltage u(k-1) actually applied
    (after saturation); the estimator learns (chi(k-1), n(k-1)); then it predicts
    n_hat(k) = h(chi(k)) with chi(k) = [q_s(k), u_n(k-1), n(k-1)] (33), u_n(k-1) being the
    computed term (31), before saturation. The estimate is always computed (it is in the
    diagnostics), but used only inside the sector.

    Start-up (the first step after construction or :meth:`reset`): there is no history, so
    s(k-1) := s(k) (sigma(0) = (1 - alpha) s(0)), u_n(k-1) := 0 and n(k-1) := 0 in chi(0),
    the reported n is 0, and nothing is learned; the first ``learn_one`` happens at the
    second step, with (chi(0), n(0)).

    Bad data never reaches the output or the history: a wrong shape, a non-number or a
    non-finite reference raises ValueError before any state changes (a caller's error), but a
    bad *sample* makes the step fall back (``last.fault``, :data:`FAULTS`): a non-finite
    measurement, one that overflows the law, or a model that fails at it holds the last good
    voltage and restarts the history (the next good sample is treated as a first step); a bad
    estimate gives the law with n_hat = 0. The output is always finite and within
    +-voltage_limit.

    Examples
    --------
    >>> class Model:
    ...     def f(self, q, qd):
    ...         return -qd
    ...     def g(self, q):
    ...         return np.array([[10.0, 0.0], [0.0, 12.0]])
    >>> smc = SlidingModeController(Model(), dt=0.01, voltage_limit=10.0, rho_s=1.0, g_norm=12.5)
    >>> q_ref = np.array([[0.0, 0.0], [0.001, 0.001], [0.002, 0.002]])
    >>> u = smc.step(np.zeros(2), np.zeros(2), q_ref, np.zeros((3, 2)))
    >>> u.round(6)
    array([0.13    , 0.116667])
    >>> bool(smc.last.inside)
    True
    """

    def __init__(self, model: Model, dt: float, voltage_limit, rho_s: float, g_norm: float,
                 lambda_=PAPER_TABLE2["lambda_"], alpha: float = PAPER_TABLE2["alpha"],
                 theta=PAPER_TABLE2["theta"],
                 estimator: Estimator | None = None, outside: str = "paper"):
        if not (callable(getattr(model, "f", None)) and callable(getattr(model, "g", None))):
            raise ValueError("model must have methods f(q, qd) -> (n,) and g(q) -> (n, n)")
        self.model = model
        self.dt = positive("dt", dt)
        self.Lambda = _lambda_matrix(lambda_)
        n = self.Lambda.shape[0]
        self.theta = per_joint("theta", theta, n)
        if np.any((self.theta <= 0.0) | (self.theta >= 1.0)):
            raise ValueError(f"theta must lie in (0, 1) for every joint (31), got {self.theta}")
        self.alpha = scalar("alpha", alpha)
        if not 0.0 < abs(self.alpha) < 1.0:
            raise ValueError(f"alpha must satisfy 0 < |alpha| < 1 (29), got {self.alpha}")
        self.voltage_limit = per_joint("voltage_limit", voltage_limit, n)
        if np.any(self.voltage_limit <= 0.0):
            raise ValueError(f"voltage_limit must be > 0, got {self.voltage_limit}")
        self.rho_s = positive("rho_s", rho_s)
        self.g_norm = positive("g_norm", g_norm)
        if estimator is not None and not (callable(getattr(estimator, "predict_one", None))
                                          and callable(getattr(estimator, "learn_one", None))):
            raise ValueError("estimator must be None or have predict_one(x) and learn_one(x, y)")
        self.estimator = estimator
        if outside not in OUTSIDE_RULES:
            raise ValueError(f"outside must be one of {OUTSIDE_RULES}, got {outside!r}")
        self.outside = outside
        self.reset()

    @classmethod
    def from_bounds(cls, model: Model, bounds, dt: float, **kw) -> SlidingModeController:
        """Build the controller with the sector and limits of a ModelBounds-like object.

        ``rho_s = bounds.rho_s``, ``g_norm = bounds.g_M + bounds.rho_g`` and
        ``voltage_limit = bounds.voltage_limit``, unless given in ``kw`` (e.g.
        ``rho_s=PAPER_RHO_S`` for Table II's sector); other keywords go to the constructor.

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> class Model:
        ...     def f(self, q, qd):
        ...         return np.zeros(2)
        ...     def g(self, q):
        ...         return 10.0 * np.eye(2)
        >>> b = SimpleNamespace(rho_s=0.5, g_M=10.0, rho_g=1.0, voltage_limit=10.0)
        >>> smc = SlidingModeController.from_bounds(Model(), b, 0.01, outside="zero")
        >>> smc.rho_s, smc.g_norm
        (0.5, 11.0)
        """
        for name in ("rho_s", "g_M", "rho_g", "voltage_limit"):
            if not hasattr(bounds, name):
                raise ValueError(f"bounds must have the attribute {name}")
        kw.setdefault("rho_s", bounds.rho_s)
        kw.setdefault("g_norm", float(bounds.g_M) + float(bounds.rho_g))
        kw.setdefault("voltage_limit", bounds.voltage_limit)
        return cls(model, dt, **kw)

    @property
    def n_joints(self) -> int:
        """Number n of controlled joints."""
        return self.Lambda.shape[0]

    def reset(self) -> None:
        """Forget the history (s(k-1), the previous sample, u_n(k-1), n(k-1)) and ``last``.

        The estimator is not reset: a trained network is meant to be reused.
        """
        n = self.n_joints
        self._started = False
        # qd, f, u (applied), s, u_n at k-1 (the rows law.HIST_*), g(k-1), chi(k-1)
        self._history = np.zeros((law.HIST_ROWS, n))
        self._scratch = law.scratch(n)
        self._g_prev = np.zeros((n, n))
        self._chi_prev: np.ndarray | None = None
        self._no_estimate = np.zeros(n)
        self.last: SMCStep | None = None

    def step(self, q, qd, q_ref, qd_ref) -> np.ndarray:
        """Compute the voltage u(k) from the measurements and the reference at k, k+1, k+2.

        Parameters
        ----------
        q, qd : (n,)
            Measured positions (rad) and velocities (rad/s) at sample k.
        q_ref, qd_ref : (3, n)
            Reference positions and velocities at k, k+1, k+2 (``qd_ref`` is checked but not
            used: (30) needs only positions).

        Returns
        -------
        u : (n,)
            Applied voltage, saturated at +-voltage_limit. Diagnostics are in ``last``.
        """
        n = self.n_joints
        q = _fast.float_array("q", q, (n,))
        qd = _fast.float_array("qd", qd, (n,))
        q_ref = _fast.float_array("q_ref", q_ref, (3, n))
        qd_ref = _fast.float_array("qd_ref", qd_ref, (3, n))
        if not _fast.all_finite(q_ref, qd_ref):
            raise ValueError(f"{'q_ref' if not np.isfinite(q_ref).all() else 'qd_ref'} "
                             "must be finite")
        if not _fast.all_finite(q, qd):
            return self._hold("measurement")
        dt, history, g_prev = self.dt, self._history, self._g_prev
        f, g = self._model_terms(q, qd)
        # every row of this step's diagnostics, the rows law.ROW_* (views below)
        out = np.empty((law.LAW_ROWS, n))
        # (28), (29), (32), (25), (33), (30)
        code, sigma_tilde_norm = law.surface(q, qd, q_ref, f, g, history, g_prev, self._started,
                                             self.Lambda, self.alpha, dt, self.g_norm, out,
                                             self._scratch)
        if code:
            # f or g not finite or g singular at this state, or the law overflowed
            return self._hold("model" if code in law.MODEL_CODES else "measurement")
        s, sigma, sigma_tilde, n_meas, n_hat, u_eq, u_n, u, u_out = out[: law.ROW_CHI]
        chi = out[law.ROW_CHI :].reshape(-1)
        inside = in_sector(sigma_tilde_norm, self.rho_s)

        fault = ""
        if self.estimator is None:
            estimate = self._no_estimate
        else:
            estimate, fault = self._estimate(chi, n_meas)
        # (31) and the saturation; the history is written only here, after every check
        code, saturated = law.switching(qd, f, g, estimate, inside, sigma_tilde_norm,
                                        self.rho_s, self.theta, self.outside == "paper", dt,
                                        self.voltage_limit, out, history, g_prev, self._scratch)
        if code:
            # a non-finite estimate, or one so large that (31) overflows: the law with n_hat = 0
            estimate, fault = self._no_estimate, "estimate"
            code, saturated = law.switching(qd, f, g, estimate, inside, sigma_tilde_norm,
                                            self.rho_s, self.theta, self.outside == "paper", dt,
                                            self.voltage_limit, out, history, g_prev,
                                            self._scratch)
            if code:  # not even the law without an estimate: hold, as for a bad sample
                return self._hold("law")

        self._started = True
        self._chi_prev = chi
        self.last = SMCStep(s=s, sigma=sigma, sigma_tilde=sigma_tilde,
                            sigma_tilde_norm=sigma_tilde_norm, inside=inside, u_eq=u_eq,
                            u_n=u_n, u=u, saturated=saturated, n=n_meas, n_hat=n_hat, chi=chi,
                            fault=fault)
        return u_out

    def _estimate(self, chi, n_meas) -> tuple[np.ndarray, str]:
        """Learn (chi(k-1), n(k-1)), then predict n_hat(k); returns (estimate, fault).

        An estimator that raises one of :data:`ESTIMATOR_FAILURES` is skipped for this step
        (fault "learning" or "estimate"); the finiteness of the estimate is checked by the law.
        """
        fault = ""
        if self._chi_prev is not None:
            try:
                self.estimator.learn_one(self._chi_prev, n_meas)
            except ESTIMATOR_FAILURES:
                fault = "learning"
            # the pair is offered once, whatever the estimator did with it
            self._chi_prev = None
        try:
            raw = self.estimator.predict_one(chi)
        except ESTIMATOR_FAILURES:
            return self._no_estimate, "estimate"
        return _fast.float_array("estimator.predict_one(chi)", raw, (self.n_joints,)), fault

    def _hold(self, fault: str) -> np.ndarray:
        """The step's fallback when the law cannot be computed from this sample's data.

        The output is the last voltage computed from good data (0 V after a reset); nothing is
        learned and the history is not written, but it is marked as interrupted, so the next
        good sample starts as after :meth:`reset` (s(k-1) := s(k), no pair learned) and the
        controller recovers by itself. ``last`` holds NaN diagnostics and the ``fault``.
        """
        n = self.n_joints
        u = self._history[law.HIST_U].copy()
        self._started = False
        self._chi_prev = None
        self.last = fallback_step(SMCStep, u, fault, sigma_tilde_norm=math.nan, inside=False,
                                  chi=np.full(3 * n, np.nan))
        return u

    def _model_terms(self, q, qd):
        """f(q, qd) (n,) and g(q) (n, n) from the model, through ``f_and_g`` when it has one.

        Called with finite q, qd only; a non-finite result is a "model" fault of the step.
        """
        n = self.n_joints
        f_and_g = getattr(self.model, "f_and_g", None)
        if f_and_g is not None:
            f, g = f_and_g(q, qd)
        else:
            f, g = self.model.f(q, qd), self.model.g(q)
        return (_fast.float_array("model.f(q, qd)", f, (n,)),
                _fast.float_array("model.g(q)", g, (n, n)))
