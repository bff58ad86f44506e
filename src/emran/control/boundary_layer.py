"""Continuous-time-style sliding mode control with a boundary layer (Slotine's smooth SMC).

The law a control engineer would write down first for qdd = f(q, qd) + g(q) u + Delta: with the
tracking error e = q_d - q and the sliding variable

    s = edot + Lambda_c e                                  (Lambda_c > 0, diagonal, 1/s),

the control

    u = g^-1 (qdd_d + Lambda_c edot - f + K sat(s / phi))

gives sdot = -K sat(s / phi) - Delta: outside the boundary layer |s_j| <= phi_j, s_j is driven
towards it as long as K_j exceeds the uncertainty |Delta_j|; inside, sat is linear, the law is a
high-gain linear feedback K / phi on s (no chattering), and the error is bounded by
|s| <= phi, |e| <= phi / Lambda_c in steady state. It is run every sample T as if time were
continuous (no discrete-time surface, unlike (27)-(32)); the reference acceleration is the
reference generator's, (qdot_d(k+1) - qdot_d(k)) / T.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from emran.control._checks import positive
from emran.control._fallback import fallback_step, held_voltage
from emran.control.computed_torque import (
    checked_model,
    clipped,
    joint_count,
    model_at,
    positive_per_joint,
    reference_acceleration,
    solved_voltage,
    step_inputs,
)
from emran.control.smc import Model


class BoundaryLayerStep(NamedTuple):
    """Diagnostics of one :meth:`BoundaryLayerSMC.step` (arrays of shape (n,)).

    Attributes
    ----------
    error : e(k) = q_d(k) - q(k), rad.
    error_rate : edot(k) = qdot_d(k) - qdot(k), rad/s.
    s : s = edot + Lambda_c e, rad/s.
    inside_layer : (n,) bool, |s_j| <= phi_j.
    switching : K sat(s / phi), rad/s^2.
    qdd_desired : qdd_d + Lambda_c edot + K sat(s / phi), rad/s^2.
    u_unsaturated : g^-1 (qdd_desired - f), V.
    u : applied voltage, clipped at +-voltage_limit, V.
    saturated : whether any joint was clipped.
    fault : "" for a normal step, else one of :data:`~emran.control.computed_torque.FAULTS`
        (the voltage was held).
    """

    error: np.ndarray
    error_rate: np.ndarray
    s: np.ndarray
    inside_layer: np.ndarray
    switching: np.ndarray
    qdd_desired: np.ndarray
    u_unsaturated: np.ndarray
    u: np.ndarray
    saturated: bool
    fault: str = ""


def tracking_surface(error, error_rate, lambda_c):
    """s = edot + Lambda_c e, diagonal Lambda_c, shape (n,)."""
    return error_rate + lambda_c * error


def saturated_switching(s, gain, boundary_layer):
    """K sat(s / phi): linear K s / phi inside |s| <= phi, +-K outside, shape (n,)."""
    return gain * np.clip(s / boundary_layer, -1.0, 1.0)


def uncertainty_gain(bounds, n: int) -> float:
    """K = rho_f + rho_g sqrt(n) U_M, the bound on ||Delta f + Delta g u|| behind (32), rad/s^2
    (PAPER-NOTES 9), from a ModelBounds-like object."""
    for name in ("rho_f", "rho_g", "voltage_limit"):
        if not hasattr(bounds, name):
            raise ValueError(f"bounds must have the attribute {name}")
    return float(bounds.rho_f) + float(bounds.rho_g) * math.sqrt(n) * float(bounds.voltage_limit)


class BoundaryLayerSMC:
    """Sliding mode control with a boundary layer: u = sat(g^-1 (qdd_d + Lambda_c edot - f
    + K sat(s / phi))).

    Parameters
    ----------
    model : object with ``f(q, qd) -> (n,)`` and ``g(q) -> (n, n)``
        Nominal model, qddot = f + g u.
    dt : float
        Sampling time T, s (for the reference acceleration).
    voltage_limit : float or (n,)
        U_M per joint, V; the output is clipped to +-voltage_limit.
    lambda_c : float or (n,)
        Lambda_c > 0, the surface's slope, 1/s (the error decays as exp(-Lambda_c t) on s = 0).
    gain : float or (n,)
        K >= 0, the switching gain, rad/s^2: it should exceed the bound on the uncertainty
        |Delta| in acceleration.
    boundary_layer : float or (n,)
        phi > 0, the boundary layer's half width on s, rad/s.

    Notes
    -----
    The number of joints n is ``model.n_joints`` when the model has that attribute, otherwise
    the length of the longest per-joint argument.

    See Also
    --------
    from_bounds : K from the uncertainty bounds of (32).

    Examples
    --------
    >>> class Model:
    ...     n_joints = 2
    ...     def f(self, q, qd):
    ...         return np.zeros(2)
    ...     def g(self, q):
    ...         return 10.0 * np.eye(2)
    >>> smc = BoundaryLayerSMC(Model(), dt=0.01, voltage_limit=10.0, lambda_c=5.0, gain=4.0,
    ...                        boundary_layer=0.1)
    >>> q_ref, qd_ref = np.zeros((3, 2)), np.zeros((3, 2))
    >>> smc.step([-0.005, 0.1], np.zeros(2), q_ref, qd_ref)  # s = (0.025, -0.5): in, out
    array([ 0.1, -0.4])
    >>> smc.last.inside_layer
    array([ True, False])
    """

    def __init__(self, model: Model, dt: float, voltage_limit, lambda_c, gain, boundary_layer):
        self.model = checked_model(model)
        self.dt = positive("dt", dt)
        n = joint_count(model, voltage_limit=voltage_limit, lambda_c=lambda_c, gain=gain,
                        boundary_layer=boundary_layer)
        self.voltage_limit = positive_per_joint("voltage_limit", voltage_limit, n)
        self.lambda_c = positive_per_joint("lambda_c", lambda_c, n)
        self.gain = positive_per_joint("gain", gain, n, allow_zero=True)
        self.boundary_layer = positive_per_joint("boundary_layer", boundary_layer, n)
        self.reset()

    @classmethod
    def from_bounds(cls, model: Model, bounds, dt: float, lambda_c, boundary_layer,
                    **kw) -> BoundaryLayerSMC:
        """The gain K from a ModelBounds-like object: the bound on ||Delta f + Delta g u||.

        ``gain =`` :func:`uncertainty_gain` ``(bounds, n)`` (rad/s^2, the same uncertainty bound
        behind the sector of (32), PAPER-NOTES 9) and
        ``voltage_limit = bounds.voltage_limit``, unless given in ``kw``.

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> class Model:
        ...     n_joints = 2
        ...     def f(self, q, qd):
        ...         return np.zeros(2)
        ...     def g(self, q):
        ...         return np.eye(2)
        >>> b = SimpleNamespace(rho_f=2.0, rho_g=0.5, voltage_limit=8.0)
        >>> smc = BoundaryLayerSMC.from_bounds(Model(), b, 0.01, lambda_c=5.0, boundary_layer=0.1)
        >>> smc.gain.round(3)
        array([7.657, 7.657])
        """
        n = joint_count(model, lambda_c=lambda_c, boundary_layer=boundary_layer)
        kw.setdefault("gain", uncertainty_gain(bounds, n))
        kw.setdefault("voltage_limit", bounds.voltage_limit)
        return cls(model, dt, lambda_c=lambda_c, boundary_layer=boundary_layer, **kw)

    @property
    def n_joints(self) -> int:
        """Number n of controlled joints."""
        return self.lambda_c.size

    def reset(self) -> None:
        """Clear ``last`` (the law itself keeps no state)."""
        self.last: BoundaryLayerStep | None = None

    def step(self, q, qd, q_ref, qd_ref) -> np.ndarray:
        """Compute the voltage u(k) from the measurements and the reference at k, k+1, k+2.

        Parameters
        ----------
        q, qd : (n,)
            Measured positions (rad) and velocities (rad/s) at sample k.
        q_ref, qd_ref : (3, n)
            Reference positions and velocities at k, k+1, k+2 (row k of ``q_ref`` and rows k,
            k+1 of ``qd_ref`` are used).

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
            s = tracking_surface(error, error_rate, self.lambda_c)
            switching = saturated_switching(s, self.gain, self.boundary_layer)
            qdd_desired = (reference_acceleration(qd_ref, self.dt) + self.lambda_c * error_rate
                           + switching)
            u_raw, fault = solved_voltage(qdd_desired, f, g)
        if fault:
            self.last = fallback_step(BoundaryLayerStep, held_voltage(self.last, n), fault)
            return self.last.u.copy()
        u = clipped(u_raw, self.voltage_limit)
        self.last = BoundaryLayerStep(error=error, error_rate=error_rate, s=s,
                                      inside_layer=np.abs(s) <= self.boundary_layer,
                                      switching=switching, qdd_desired=qdd_desired,
                                      u_unsaturated=u_raw, u=u,
                                      saturated=bool(np.any(u != u_raw)))
        return u.copy()
