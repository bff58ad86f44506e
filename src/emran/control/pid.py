"""Discrete PID controller per joint, the paper's third baseline (Table IV, PAPER-NOTES 10)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from emran.control import _fast
from emran.control._checks import per_joint, positive, scalar
from emran.control._fallback import fallback_step, held_voltage

PAPER_TABLE4 = {"kp": (50.0, 30.0), "ki": (15.0, 10.0), "kd": (1.378, 1.425)}
"""Table IV's PID gains for joints 2 and 3 (V/rad, V/(rad s), V s/rad; PAPER-NOTES 10)."""

ANTI_WINDUP_RULES = ("conditional", "none")


class PIDStep(NamedTuple):
    """Diagnostics of one :meth:`PIDController.step` (arrays of shape (n,)).

    Attributes
    ----------
    error : e(k) = q_d(k) - q(k), rad.
    error_rate : filtered velocity error, rad/s.
    integral : integral of the error after this step, rad*s.
    u_unsaturated : kp e + ki integral + kd error_rate, V.
    u : applied voltage, clipped at +-voltage_limit, V.
    saturated : whether any joint was clipped.
    fault : "" for a normal step, else "measurement": q or qd was not finite or overflowed the
        law, the last voltage was held and the integral and filter kept.
    """

    error: np.ndarray
    error_rate: np.ndarray
    integral: np.ndarray
    u_unsaturated: np.ndarray
    u: np.ndarray
    saturated: bool
    fault: str = ""


def filtered_rate(rate, rate_prev_filtered, smoothing):
    """First-order low-pass of the velocity error, backward Euler of 1 / (tau s + 1).

    ``smoothing`` = tau / (tau + T); 0 passes the rate through unfiltered.
    """
    return smoothing * rate_prev_filtered + (1.0 - smoothing) * rate


def pid_output(error, integral, rate, kp, ki, kd):
    """u = Kp e + Ki integral + Kd edot, shape (n,)."""
    return kp * error + ki * integral + kd * rate


class PIDController:
    """Discrete PID on the joint error in rad, output in V, with saturation and anti-windup.

    Per joint, at sample k with e = q_d(k) - q(k) and the velocity error edot = qdot_d(k) - qdot(k)
    (measured velocity, so no differentiation of the noisy position):

        I(k)    = I(k-1) + T e(k)                        (backward rectangle: e(k) acts at once)
        edot_f  = a edot_f(k-1) + (1 - a) edot(k),  a = tau / (tau + T)
        u(k)    = sat(Kp e(k) + Ki I(k) + Kd edot_f(k))

    The filter is the backward-Euler discretisation of 1 / (tau s + 1) with tau =
    ``derivative_filter``; it starts at edot_f(0) = edot(0) (no start-up transient).

    Anti-windup ``"conditional"`` (conditional integration): a joint's integral is not updated
    at a step where the update would leave the output saturated in the direction of that
    joint's error, so the integral stops growing while the actuator is at its limit and
    resumes as soon as the error reverses or the output leaves the limit. ``"none"`` always
    integrates.

    A non-finite reference or a wrong shape raises ValueError before any state changes; a
    non-finite measurement (or one that overflows the law) holds the last voltage, keeps the
    integral and the filter, and sets ``last.fault``.

    Parameters
    ----------
    kp, ki, kd : float or (n,)
        Gains >= 0, in V/rad, V/(rad s), V s/rad. Scalars apply to every joint.
    dt : float
        Sampling time T, s.
    voltage_limit : float or (n,)
        Output saturation, V.
    derivative_filter : float
        Filter time constant tau >= 0, s; default 0.02 s (two samples at T = 0.01 s, cut-off
        8 Hz, well above the 60 s trajectories' bandwidth). 0 disables the filter.
    anti_windup : {"conditional", "none"}

    Examples
    --------
    >>> pid = PIDController(kp=2.0, ki=1.0, kd=0.5, dt=0.1, voltage_limit=10.0,
    ...                     derivative_filter=0.1)
    >>> q_ref = np.ones((3, 1)); qd_ref = np.full((3, 1), 0.5)
    >>> pid.step(np.zeros(1), np.zeros(1), q_ref, qd_ref)
    array([2.35])
    """

    def __init__(self, kp, ki, kd, dt: float, voltage_limit, derivative_filter: float = 0.02,
                 anti_windup: str = "conditional"):
        gains = [per_joint(name, value) for name, value in (("kp", kp), ("ki", ki), ("kd", kd))]
        limit = per_joint("voltage_limit", voltage_limit)
        sizes = {a.size for a in (*gains, limit)} - {1}
        if len(sizes) > 1:
            raise ValueError(f"kp, ki, kd and voltage_limit must have one common length, got "
                             f"{[a.size for a in (*gains, limit)]}")
        for name, gain in zip(("kp", "ki", "kd"), gains, strict=True):
            if np.any(gain < 0.0):
                raise ValueError(f"{name} must be >= 0, got {gain}")
        if np.any(limit <= 0.0):
            raise ValueError(f"voltage_limit must be > 0, got {limit}")
        self.kp, self.ki, self.kd = gains
        self.voltage_limit = limit
        self.dt = positive("dt", dt)
        self.derivative_filter = scalar("derivative_filter", derivative_filter)
        if self.derivative_filter < 0.0:
            raise ValueError(f"derivative_filter must be >= 0 s, got {self.derivative_filter}")
        if anti_windup not in ANTI_WINDUP_RULES:
            raise ValueError(f"anti_windup must be one of {ANTI_WINDUP_RULES}, got {anti_windup!r}")
        self.anti_windup = anti_windup
        self._n = sizes.pop() if sizes else None  # None: scalar gains, any number of joints
        self.reset()

    @classmethod
    def paper(cls, dt: float, voltage_limit, **kw) -> PIDController:
        """Table IV gains for joints 2 and 3: Kp (50, 30), Ki (15, 10), Kd (1.378, 1.425).

        Examples
        --------
        >>> PIDController.paper(0.01, 10.0).kp
        array([50., 30.])
        """
        return cls(**PAPER_TABLE4, dt=dt, voltage_limit=voltage_limit, **kw)

    def reset(self) -> None:
        """Clear the integral, the filter state and ``last``."""
        self._integral: np.ndarray | None = None
        self._rate: np.ndarray | None = None
        self.last: PIDStep | None = None

    def step(self, q, qd, q_ref, qd_ref) -> np.ndarray:
        """Compute the voltage u(k); only the first rows q_ref[0], qd_ref[0] are used.

        Parameters
        ----------
        q, qd : (n,)
            Measured positions (rad) and velocities (rad/s).
        q_ref, qd_ref : (3, n)
            Reference at k, k+1, k+2.

        Returns
        -------
        u : (n,)
            Voltage, clipped at +-voltage_limit.
        """
        q_arr = np.asarray(q)
        if q_arr.ndim != 1 or q_arr.size == 0:
            raise ValueError(f"q must be a non-empty 1-D array, got shape {q_arr.shape}")
        n = q_arr.size
        if self._n is not None and n != self._n:
            raise ValueError(f"q must have shape ({self._n},), got {q_arr.shape}")
        q = _fast.float_array("q", q, (n,))
        qd = _fast.float_array("qd", qd, (n,))
        q_ref = _fast.float_array("q_ref", q_ref, (3, n))
        qd_ref = _fast.float_array("qd_ref", qd_ref, (3, n))
        started = self._rate is not None
        if started and self._integral.size != n:
            raise ValueError(f"q must have shape {self._integral.shape} as at the previous step")

        # the compiled form of filtered_rate, pid_output and the anti-windup rule
        out = np.empty((_fast.PID_ROWS, n))
        smoothing = self.derivative_filter / (self.derivative_filter + self.dt)
        code, saturated = _fast.pid_into(
            q, qd, q_ref, qd_ref, self._integral if started else q, self._rate if started else q,
            started, self.kp, self.ki, self.kd, smoothing, self.dt, self.voltage_limit,
            self.anti_windup == "conditional", out)
        if code in (3, 4):
            raise ValueError(f"{('q_ref', 'qd_ref')[code - 3]} must be finite")
        if code:
            # a bad measurement: hold, and keep the integral and the filter as they were
            self.last = fallback_step(PIDStep, held_voltage(self.last, n), "measurement")
            return self.last.u.copy()
        error, rate, integral, u_raw, u, u_out = out
        self._integral = integral
        self._rate = rate
        self.last = PIDStep(error=error, error_rate=rate, integral=integral, u_unsaturated=u_raw,
                            u=u, saturated=saturated)
        return u_out
