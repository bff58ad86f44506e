"""Computed-torque (inverse dynamics) PD control on the nominal model, in voltage form.

The textbook law for a robot arm B(q) qdd + C(q, qd) qd + F qd + G(q) = tau is

    tau = B(q) (qdd_d + Kd edot + Kp e) + C(q, qd) qd + F qd + G(q),   e = q_d - q,

which makes the nominal closed loop the decoupled linear error dynamics
edd + Kd edot + Kp e = 0. Our arm is driven by voltages and its nominal model is written
qdd = f(q, qd) + g(q) u (24), with the motor constants and the back-EMF inside f and g
(PAPER-NOTES 12). Since f = -B^-1 (C qd + F qd + G) and g = B^-1 K_u there, the same law is

    u = g(q)^-1 (qdd_des - f(q, qd)),   qdd_des = qdd_d + Kd edot + Kp e,

which asks the nominal model for exactly the acceleration qdd_des. The controller sees the model
only through ``f`` and ``g`` (the protocol :class:`emran.control.Model`), like the sliding mode
controller, so this package imports nothing of ``emran.robots``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from emran.control._checks import finite_array, per_joint, positive
from emran.control._fallback import fallback_step, held_voltage
from emran.control._fast import all_finite, float_array
from emran.control.smc import Model


class ComputedTorqueStep(NamedTuple):
    """Diagnostics of one :meth:`ComputedTorqueController.step` (arrays of shape (n,)).

    Attributes
    ----------
    error : e(k) = q_d(k) - q(k), rad.
    error_rate : edot(k) = qdot_d(k) - qdot(k), rad/s.
    qdd_ref : the reference acceleration held from k to k+1, rad/s^2.
    qdd_desired : qdd_d + Kd edot + Kp e, rad/s^2.
    u_unsaturated : g^-1 (qdd_desired - f), V.
    u : applied voltage, clipped at +-voltage_limit, V.
    saturated : whether any joint was clipped.
    fault : "" for a normal step, else one of :data:`FAULTS` (the voltage was held).
    """

    error: np.ndarray
    error_rate: np.ndarray
    qdd_ref: np.ndarray
    qdd_desired: np.ndarray
    u_unsaturated: np.ndarray
    u: np.ndarray
    saturated: bool
    fault: str = ""


FAULTS = ("measurement", "model")
"""Why a step held the last good voltage (:func:`model_at`, :func:`solved_voltage`): a
non-finite q or qd, or one so large that the law overflows; f or g not finite or g singular at
the measured state."""


def reference_acceleration(qd_ref, dt):
    """qdd_d(k) = (qdot_d(k+1) - qdot_d(k)) / T from a (3, n) velocity window, shape (n,).

    The reference generator holds qdd_d(k) over the sample, qdot_d(k+1) = qdot_d(k) + T qdd_d(k),
    so this difference is its acceleration exactly.
    """
    return (qd_ref[1] - qd_ref[0]) / dt


def voltage_for_acceleration(qdd_desired, f, g):
    """u = g^-1 (qdd_desired - f): the voltage the nominal model qdd = f + g u needs, shape (n,).

    Solved with g, never inverted: by Cramer's rule for n = 2 (LAPACK's call overhead would
    dominate the control step), by LAPACK otherwise. A singular g raises LinAlgError.
    """
    b = qdd_desired - f
    if b.shape != (2,):
        return np.linalg.solve(g, b)
    (g11, g12), (g21, g22) = g.tolist()
    det = g11 * g22 - g12 * g21
    if det == 0.0:
        raise np.linalg.LinAlgError("Singular matrix: model.g(q) cannot be solved with")
    b1, b2 = b.tolist()
    return np.array([(g22 * b1 - g12 * b2) / det, (g11 * b2 - g21 * b1) / det])


def step_inputs(n: int, q, qd, q_ref, qd_ref) -> tuple[np.ndarray, ...]:
    """The measurements (n,) and reference windows (3, n) of a step: shapes checked, the
    reference checked finite (ValueError naming the argument); the measurements' finiteness is
    :func:`model_at`'s business."""
    return (float_array("q", q, (n,)), float_array("qd", qd, (n,)),
            finite_array("q_ref", q_ref, (3, n), copy=False),
            finite_array("qd_ref", qd_ref, (3, n), copy=False))


def model_at(model, q, qd, n: int) -> tuple[np.ndarray | None, np.ndarray | None, str]:
    """(f, g, fault) at the measured state; fault "measurement" (q or qd not finite, the model
    is not called) or "model" (f or g not finite), else ""."""
    if not all_finite(q, qd):
        return None, None, "measurement"
    f, g = model_terms(model, q, qd, n)
    return f, g, "" if all_finite(f, g) else "model"


def solved_voltage(qdd_desired, f, g) -> tuple[np.ndarray | None, str]:
    """(:func:`voltage_for_acceleration`, "") or (None, fault): "model" for a singular g,
    "measurement" when the law overflowed (a finite but absurd measurement)."""
    try:
        u_raw = voltage_for_acceleration(qdd_desired, f, g)
    except np.linalg.LinAlgError:
        return None, "model"
    return (u_raw, "") if all_finite(u_raw, qdd_desired) else (None, "measurement")


def clipped(u, limit):
    """u clipped to [-limit, limit] per joint (cheaper than np.clip on tiny arrays)."""
    return np.minimum(np.maximum(u, -limit), limit)


def pd_acceleration(qdd_ref, error, error_rate, kp, kd):
    """qdd_des = qdd_d + Kd edot + Kp e, diagonal gains, shape (n,)."""
    return qdd_ref + kd * error_rate + kp * error


def model_terms(model, q, qd, n: int) -> tuple[np.ndarray, np.ndarray]:
    """f(q, qd) (n,) and g(q) (n, n), shapes checked, through the model's ``f_and_g`` when it
    has one (the one-state fast path of :class:`emran.control.Model`)."""
    f_and_g = getattr(model, "f_and_g", None)
    f, g = f_and_g(q, qd) if f_and_g is not None else (model.f(q, qd), model.g(q))
    return float_array("model.f(q, qd)", f, (n,)), float_array("model.g(q)", g, (n, n))


def checked_model(model) -> Model:
    """``model`` itself if it has ``f`` and ``g`` (the :class:`Model` protocol), else ValueError."""
    if not (callable(getattr(model, "f", None)) and callable(getattr(model, "g", None))):
        raise ValueError("model must have methods f(q, qd) -> (n,) and g(q) -> (n, n)")
    return model


def joint_count(model, **per_joint_values) -> int:
    """n: ``model.n_joints`` if the model has it, else the longest per-joint argument's length."""
    n = getattr(model, "n_joints", None)
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"model.n_joints must be a positive integer, got {n!r}")
        return int(n)
    sizes = [per_joint(name, value).size for name, value in per_joint_values.items()]
    if max(sizes) == 1:
        # scalar gains alone cannot say how many joints the model has
        raise ValueError("model must have n_joints when every per-joint argument is a scalar")
    return max(sizes)


def positive_per_joint(name: str, value, n: int, allow_zero: bool = False) -> np.ndarray:
    """A per-joint argument as an (n,) vector of values > 0 (>= 0 with ``allow_zero``)."""
    array = per_joint(name, value, n)
    if np.any(array < 0.0) or (not allow_zero and np.any(array == 0.0)):
        raise ValueError(f"{name} must be {'>=' if allow_zero else '>'} 0 for every joint, "
                         f"got {array}")
    return array


class ComputedTorqueController:
    """Computed-torque PD control: u = sat(g^-1 (qdd_d + Kd edot + Kp e - f)).

    On the nominal model the tracking error obeys edd + Kd edot + Kp e = 0 per joint (in
    continuous time; sampled every T the poles move a little); every model error, the Coulomb
    friction, a payload or a disturbance enters as an acceleration the PD part must reject, with
    a steady-state error Delta / Kp for a constant one (there is no integral action).

    Parameters
    ----------
    model : object with ``f(q, qd) -> (n,)`` and ``g(q) -> (n, n)``
        Nominal model, qddot = f + g u.
    dt : float
        Sampling time T, s (for the reference acceleration).
    voltage_limit : float or (n,)
        U_M per joint, V; the output is clipped to +-voltage_limit.
    kp : float or (n,)
        Kp >= 0, 1/s^2 (acceleration per rad of error).
    kd : float or (n,)
        Kd >= 0, 1/s (acceleration per rad/s of error).

    Notes
    -----
    The number of joints n is ``model.n_joints`` when the model has that attribute (as
    :class:`emran.robots.NominalModel` does), otherwise the length of the longest per-joint
    argument.

    See Also
    --------
    from_bandwidth : Kp = omega^2, Kd = 2 zeta omega.

    Examples
    --------
    >>> class Model:
    ...     n_joints = 2
    ...     def f(self, q, qd):
    ...         return -qd
    ...     def g(self, q):
    ...         return np.array([[10.0, 0.0], [0.0, 20.0]])
    >>> ct = ComputedTorqueController(Model(), dt=0.01, voltage_limit=10.0, kp=100.0, kd=20.0)
    >>> q_ref = np.array([[0.01, 0.0]] * 3)
    >>> qd_ref = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])
    >>> ct.step(np.zeros(2), np.zeros(2), q_ref, qd_ref)   # qdd_des = (10 + 1, 0)
    array([1.1, 0. ])
    >>> ct.last.qdd_desired
    array([11.,  0.])
    """

    def __init__(self, model: Model, dt: float, voltage_limit, kp, kd):
        self.model = checked_model(model)
        self.dt = positive("dt", dt)
        n = joint_count(model, kp=kp, kd=kd, voltage_limit=voltage_limit)
        self.kp = positive_per_joint("kp", kp, n, allow_zero=True)
        self.kd = positive_per_joint("kd", kd, n, allow_zero=True)
        self.voltage_limit = positive_per_joint("voltage_limit", voltage_limit, n)
        self.reset()

    @classmethod
    def from_bandwidth(cls, model: Model, dt: float, voltage_limit, bandwidth,
                       damping=1.0) -> ComputedTorqueController:
        """Gains placing each joint's nominal error poles at s^2 + 2 zeta omega s + omega^2.

        Parameters
        ----------
        bandwidth : float or (n,)
            omega > 0, rad/s.
        damping : float or (n,)
            zeta > 0 (1 = critically damped, two poles at -omega).

        Examples
        --------
        >>> class Model:
        ...     n_joints = 2
        ...     def f(self, q, qd):
        ...         return np.zeros(2)
        ...     def g(self, q):
        ...         return np.eye(2)
        >>> ct = ComputedTorqueController.from_bandwidth(Model(), 0.01, 10.0, bandwidth=5.0)
        >>> ct.kp, ct.kd
        (array([25., 25.]), array([10., 10.]))
        """
        n = joint_count(model, bandwidth=bandwidth, damping=damping)
        omega = positive_per_joint("bandwidth", bandwidth, n)
        zeta = positive_per_joint("damping", damping, n)
        return cls(model, dt, voltage_limit, kp=omega * omega, kd=2.0 * zeta * omega)

    @property
    def n_joints(self) -> int:
        """Number n of controlled joints."""
        return self.kp.size

    def reset(self) -> None:
        """Clear ``last`` (the law itself keeps no state)."""
        self.last: ComputedTorqueStep | None = None

    def step(self, q, qd, q_ref, qd_ref) -> np.ndarray:
        """Compute the voltage u(k) from the measurements and the reference at k, k+1, k+2.

        Parameters
        ----------
        q, qd : (n,)
            Measured positions (rad) and velocities (rad/s) at sample k.
        q_ref, qd_ref : (3, n)
            Reference positions and velocities at k, k+1, k+2 (rows k and, for the
            acceleration, k+1 of ``qd_ref`` are used).

        Returns
        -------
        u : (n,)
            Applied voltage, saturated at +-voltage_limit. Diagnostics are in ``last``.
        """
        n = self.n_joints
        q, qd, q_ref, qd_ref = step_inputs(n, q, qd, q_ref, qd_ref)
        f, g, fault = model_at(self.model, q, qd, n)
        if not fault:
            error = q_ref[0] - q
            error_rate = qd_ref[0] - qd
            qdd_ref = reference_acceleration(qd_ref, self.dt)
            qdd_desired = pd_acceleration(qdd_ref, error, error_rate, self.kp, self.kd)
            u_raw, fault = solved_voltage(qdd_desired, f, g)
        if fault:
            self.last = fallback_step(ComputedTorqueStep, held_voltage(self.last, n), fault)
            return self.last.u.copy()
        u = clipped(u_raw, self.voltage_limit)
        self.last = ComputedTorqueStep(error=error, error_rate=error_rate, qdd_ref=qdd_ref,
                                       qdd_desired=qdd_desired, u_unsaturated=u_raw, u=u,
                                       saturated=bool(np.any(u != u_raw)))
        return u.copy()
