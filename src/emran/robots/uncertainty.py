"""What the true arm has and the nominal model does not."""

import math
from dataclasses import dataclass, fields

import numpy as np

from emran.robots._validation import N_JOINTS, check_scalar, per_joint
from emran.robots.dynamics import gravity_torque
from emran.robots.lumped import lumped_parameters
from emran.robots.parameters import ArmParameters


def _sine_table(value, name, n_sines, n_joints=N_JOINTS):
    """Normalise an amplitude or phase table to a (n_sines, n_joints) tuple of tuples."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full((n_sines, n_joints), float(arr))
    elif arr.ndim == 1 and n_sines == 1 and arr.shape[0] == n_joints:
        arr = arr[None, :]
    elif arr.ndim == 1 and arr.shape[0] == n_sines:
        arr = np.repeat(arr[:, None], n_joints, axis=1)
    if arr.shape != (n_sines, n_joints):
        raise ValueError(
            f"{name} must be a scalar, ({n_sines},) or ({n_sines}, {n_joints}) for {n_sines} "
            f"disturbance frequencies (or ({n_joints},) for one), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return tuple(tuple(float(v) for v in row) for row in arr)


@dataclass(frozen=True)
class Uncertainty:
    """Differences between the true arm and its nominal model; the defaults mean none at all.

    Parameters
    ----------
    payload_mass : float, kg
        Point mass at the tip of link 3 (0 = none).
    payload_time : float, s
        When the payload is picked up (0 = carried from the start). The pick-up happens at the first
        sample at or after this time; the joint speeds are continuous through it.
    payload_drop_time : float or None, s
        When the payload is dropped again (None = carried to the end), > ``payload_time``; at the
        first sample at or after it, as the pick-up.
    mass_error, inertia_error, friction_error : float or (2,)
        Relative errors, truth = nominal * (1 + error), each > -1: on the link masses m_l, the link
        inertias I_l about their centres of mass, and the motors' viscous friction F_m, per joint.
    coulomb_friction : float or (2,), N m
        Coulomb friction at each joint (the joint side of the gears), >= 0.
    stribeck_friction, stribeck_velocity : float or (2,), N m and rad/s
        The Stribeck term (PAPER-NOTES 28): the friction's excess at rest over its Coulomb level,
        F_s - F_c >= 0, and the Stribeck velocity v_s > 0 over which it decays,
        tau_f = (F_c + (F_s - F_c) exp(-(qd / v_s)^2)) sgn(qd) + F_v qd (Armstrong-Helouvry,
        Dupont and Canudas de Wit, Automatica 30(7), 1994, eq. (2) with delta = 2); 0 = none.
        The analytic plant only (:class:`~emran.robots.AnalyticPlant`).
    actuator_delay : int, samples
        Samples between the command and its action (0 = none): the plant holds over sample k the
        command of sample k - ``actuator_delay`` (0 V before the first), as a servo amplifier
        that latches its input one period late (PAPER-NOTES 28).
    armature_inductance : float or (2,), H
        Armature inductance L_a (0 = the quasi-static motor of PAPER-NOTES 12); nonzero adds the
        armature currents to the plant's state, L_a di/dt = v - R_a i - k_r k_v qd, tau = k_r k_t i.
    position_noise, velocity_noise : float or (2,)
        Standard deviation of the white Gaussian noise on the potentiometer (rad) and tachometer
        (rad/s) readings.
    position_resolution, velocity_resolution : float or (2,)
        ADC quantisation step of each reading (rad, rad/s); 0 = no quantisation. The noise is added
        before quantisation, as on the analogue signal.
    disturbance_amplitude : float, (K,) or (K, 2), V
        Amplitudes of the additive voltage disturbance d_j(t) = sum_k A_kj sin(2 pi f_k t + phi_kj);
        a 1-D value is per sine (both joints alike), except for a single sine, where (2,) is per
        joint.
    disturbance_frequency : float or (K,), Hz
        Its frequencies f_k (K sines; K = 1 when a scalar is given).
    disturbance_phase : float, (K,) or (K, 2), rad
        Its phases phi_kj, read as the amplitudes are.
    n_joints : int
        Joints of the arm (default 2, the paper's); every per-joint field then takes a scalar or
        ``n_joints`` values (the ``(2,)`` above reads ``(n_joints,)``). For an n-joint
        :class:`emran.robots.Robot` the payload sits at its flange and the mass and inertia errors
        apply to the body each joint moves.

    Examples
    --------
    >>> u = Uncertainty(payload_mass=2.0, mass_error=(0.05, -0.05))
    >>> u.mass_error, u.has_disturbance
    ((0.05, -0.05), False)
    >>> Uncertainty(coulomb_friction=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: coulomb_friction must be non-negative, got -1.0
    """

    payload_mass: float = 0.0
    payload_time: float = 0.0
    payload_drop_time: float | None = None
    mass_error: tuple = 0.0
    inertia_error: tuple = 0.0
    friction_error: tuple = 0.0
    coulomb_friction: tuple = 0.0
    stribeck_friction: tuple = 0.0
    stribeck_velocity: tuple = 0.1
    actuator_delay: int = 0
    armature_inductance: tuple = 0.0
    position_noise: tuple = 0.0
    velocity_noise: tuple = 0.0
    position_resolution: tuple = 0.0
    velocity_resolution: tuple = 0.0
    disturbance_amplitude: tuple = 0.0
    disturbance_frequency: tuple = 0.0
    disturbance_phase: tuple = 0.0
    n_joints: int = N_JOINTS

    def __post_init__(self):
        if isinstance(self.n_joints, bool) or not isinstance(self.n_joints, int | np.integer) or (
            self.n_joints < 1
        ):
            raise ValueError(f"n_joints must be a positive integer, got {self.n_joints!r}")
        n = int(self.n_joints)
        object.__setattr__(self, "n_joints", n)
        for name in ("payload_mass", "payload_time"):
            object.__setattr__(
                self, name, check_scalar(getattr(self, name), name, nonnegative=True)
            )
        if self.payload_drop_time is not None:
            drop = check_scalar(self.payload_drop_time, "payload_drop_time", nonnegative=True)
            if drop <= self.payload_time:
                raise ValueError(f"payload_drop_time must be after payload_time "
                                 f"({self.payload_time} s), got {drop}")
            object.__setattr__(self, "payload_drop_time", drop)
        for name in ("mass_error", "inertia_error", "friction_error"):
            object.__setattr__(self, name, per_joint(getattr(self, name), name, lower=-1.0, n=n))
        if isinstance(self.actuator_delay, bool) or not isinstance(
            self.actuator_delay, int | np.integer
        ) or self.actuator_delay < 0:
            raise ValueError(
                f"actuator_delay must be an integer >= 0 (samples), got {self.actuator_delay!r}"
            )
        object.__setattr__(self, "actuator_delay", int(self.actuator_delay))
        velocity = per_joint(self.stribeck_velocity, "stribeck_velocity", positive=True, n=n)
        object.__setattr__(self, "stribeck_velocity", velocity)
        for name in (
            "coulomb_friction",
            "stribeck_friction",
            "armature_inductance",
            "position_noise",
            "velocity_noise",
            "position_resolution",
            "velocity_resolution",
        ):
            value = per_joint(getattr(self, name), name, nonnegative=True, n=n)
            object.__setattr__(self, name, value)
        freq = np.atleast_1d(np.asarray(self.disturbance_frequency, dtype=float))
        if freq.ndim != 1 or not np.all(np.isfinite(freq)) or np.any(freq < 0):
            raise ValueError("disturbance_frequency must be a non-negative scalar or 1-D sequence")
        object.__setattr__(self, "disturbance_frequency", tuple(float(f) for f in freq))
        for name in ("disturbance_amplitude", "disturbance_phase"):
            table = _sine_table(getattr(self, name), name, freq.size, n)
            object.__setattr__(self, name, table)

    def replace(self, **changes):
        """Return a copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise ValueError(f"unknown Uncertainty fields: {sorted(unknown)}")
        values.update(changes)
        return Uncertainty(**values)

    @property
    def has_disturbance(self):
        """True when some disturbance amplitude is nonzero."""
        return any(a != 0.0 for row in self.disturbance_amplitude for a in row)

    @property
    def has_stribeck(self):
        """True when some Stribeck excess F_s - F_c is nonzero (the analytic plant only)."""
        return any(v > 0.0 for v in self.stribeck_friction)

    def friction_bound(self):
        """Per-joint bound (n,) on the friction beyond the viscous term, N m: the static level
        F_s = F_c + (F_s - F_c) the Stribeck curve peaks at (rest), which the sectors bound.

        >>> Uncertainty(coulomb_friction=1.0, stribeck_friction=(0.5, 0.0)).friction_bound()
        array([1.5, 1. ])
        """
        return np.array(self.coulomb_friction) + np.array(self.stribeck_friction)

    @property
    def has_inductance(self):
        """True when some armature inductance is nonzero (the plant then carries the currents)."""
        return any(v > 0.0 for v in self.armature_inductance)

    def disturbance_arrays(self):
        """(amplitude (K, 2), angular frequency (K,), phase (K, 2)) as float arrays."""
        return (
            np.array(self.disturbance_amplitude),
            2.0 * math.pi * np.array(self.disturbance_frequency),
            np.array(self.disturbance_phase),
        )

    def disturbance(self, t):
        """d(t) (2,) in volts, added to the commanded voltages.

        >>> Uncertainty(disturbance_amplitude=0.5, disturbance_frequency=0.25).disturbance(1.0)
        array([0.5, 0.5])
        """
        amp, omega, phase = self.disturbance_arrays()
        return disturbance_voltage(amp, omega, phase, float(t))

    def disturbance_bound(self):
        """Per-joint bound sum_k |A_kj| (2,) on |d_j(t)|."""
        return np.abs(np.array(self.disturbance_amplitude)).sum(axis=0)

    def truth_parameters(self, params):
        """The true arm's :class:`ArmParameters` (the payload excluded: the plants add it in time).

        >>> from emran.robots import ArmParameters
        >>> p = ArmParameters.siciliano()
        >>> Uncertainty(mass_error=0.1).truth_parameters(p).link_masses
        (55.0, 55.0)
        """
        return params.replace(
            link_masses=_scaled(params.link_masses, self.mass_error),
            link_inertias=_scaled(params.link_inertias, self.inertia_error),
            motor_friction=_scaled(params.motor_friction, self.friction_error),
        )

    @classmethod
    def realistic(cls, params=None):
        """A physically reasoned truth for ``params`` (default: ERICC-like): what a bench arm has.

        - Potentiometers read through a 12-bit ADC over a 340 deg single-turn span:
          position_resolution = 340 deg / 4096 = 1.45e-3 rad; wiper noise 0.5 LSB rms.
        - Tachometers read through a 12-bit ADC over +-2 x the reference speed bound (+-70 deg/s):
          velocity_resolution = 140 deg/s / 4096 = 6.0e-4 rad/s; tachometer ripple and noise
          0.2 deg/s rms (the low end of PAPER-NOTES section 3's range).
        - Parameter errors of a careful identification: link masses +-5 % (cable and bolt masses are
          hard to weigh on the assembled arm), inertias +-10 % (they come from CAD or swing tests),
          viscous friction +20 % (gear lubricant is stiffer than the datasheet's).
        - Light Coulomb friction: 3 % of each joint's holding torque for the stretched horizontal
          arm (brushes and gear meshing).
        - Armature inductance giving L_a / R_a = 1 ms, a typical small DC motor's electrical time
          constant, a tenth of the 10 ms sample: small but not zero.
        No payload and no disturbance: the scenarios add those.

        >>> u = Uncertainty.realistic()
        >>> round(u.position_resolution[0], 6)
        0.001449
        """
        if params is None:
            params = ArmParameters.ericc_like()
        g_stretched = np.abs(_holding_torque_stretched(params))
        return cls(
            mass_error=(0.05, -0.05),
            inertia_error=(0.10, 0.10),
            friction_error=(0.20, 0.20),
            coulomb_friction=tuple(0.03 * g_stretched),
            armature_inductance=tuple(1e-3 * np.asarray(params.armature_resistances)),
            position_noise=0.5 * math.radians(340.0) / 4096,
            velocity_noise=math.radians(0.2),
            position_resolution=math.radians(340.0) / 4096,
            velocity_resolution=math.radians(140.0) / 4096,
        )


def _holding_torque_stretched(params):
    """Gravity torques (2,) of the stretched horizontal arm (q = 0), no payload."""
    return gravity_torque(lumped_parameters(params), np.zeros(N_JOINTS))


def disturbance_voltage(amplitude, omega, phase, t):
    """d(t) = sum_k A_k sin(omega_k t + phi_k) (2,), with A, phi (K, 2) and omega (K,)."""
    return (amplitude * np.sin(omega[:, None] * t + phase)).sum(axis=0)


def _scaled(nominal, error):
    """truth = nominal * (1 + error), per joint."""
    return np.asarray(nominal) * (1.0 + np.asarray(error))
