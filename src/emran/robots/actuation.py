"""How each joint of a :class:`~emran.robots.Robot` is driven: voltage (geared DC motor) or torque.

An actuation turns into four joint-side terms that both the nominal model (Pinocchio) and the
truth plant (MuJoCo) read from the description, each with its own dynamics code:

- ``armature`` (n,) kg m^2, the reflected rotor inertia k_r^2 I_m, added to the diagonal of B;
- ``input_gain`` (n,), joint torque per unit of command at rest, so that (22) reads
  tau = diag(input_gain) u - diag(back_emf_damping) qd;
- ``viscous_damping`` (n,) N m s/rad, k_r^2 F_m (the F_v of (22)) and ``back_emf_damping``,
  k_r^2 k_t k_v / R_a (PAPER-NOTES 12: the armature inductance neglected in the nominal model);
- ``input_limit`` (n,), the saturation of the command (V at the amplifier's input, or N m).

The nominal model is then (23)-(24) with g = B^-1 diag(input_gain).
"""

from dataclasses import dataclass, fields

import numpy as np

KINDS = ("voltage", "torque")


def _vector(value, name, n, *, positive=False):
    """``value`` (scalar or (n,)) as a tuple of n finite floats, >= 0 (> 0 with ``positive``)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or a sequence of numbers") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have {n} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    if np.any(arr < 0.0) or (positive and np.any(arr == 0.0)):
        raise ValueError(f"{name} must be {'>' if positive else '>='} 0, got {arr}")
    return tuple(float(v) for v in arr)


def _joint_count(n_joints):
    if isinstance(n_joints, bool) or not isinstance(n_joints, int | np.integer) or n_joints < 1:
        raise ValueError(f"n_joints must be a positive integer, got {n_joints!r}")
    return int(n_joints)


@dataclass(frozen=True)
class VoltageActuation:
    """Each joint driven by a permanent-magnet DC motor through a gear, the paper's (23)-(24).

    The command u is the controller's output voltage; the amplifier multiplies it by
    ``amplifier_gains`` (volts at the motor per volt commanded) after clipping it at
    ``voltage_limits``. With the armature inductance neglected (PAPER-NOTES 12) the joint torque is
    tau = k_r k_a k_t / R_a u - k_r^2 (F_m + k_t k_v / R_a) qd.

    Every per-joint parameter takes a scalar or one value per joint; quantities are motor-side.

    Parameters
    ----------
    n_joints : int
    gear_ratios : k_r > 0 (motor turns per joint turn; the sign of a gear is not modelled).
    rotor_inertias : I_m >= 0, kg m^2.
    torque_constants : k_t > 0, N m/A.
    back_emf_constants : k_v > 0, V s/rad.
    armature_resistances : R_a > 0, ohm.
    armature_inductances : L_a >= 0, H (the MuJoCo plant integrates the current when > 0; the
        nominal model neglects it).
    viscous_friction : F_m >= 0, N m s/rad.
    coulomb_friction : >= 0, N m at the motor (the nominal model (22) has none; scenarios give it
        to the truth through an :class:`Uncertainty`, see :attr:`joint_coulomb_friction`).
    amplifier_gains : k_a > 0.
    voltage_limits : U_M > 0, V at the amplifier's input.

    Examples
    --------
    >>> a = VoltageActuation(2, gear_ratios=100.0, rotor_inertias=0.01, torque_constants=2.0,
    ...                      back_emf_constants=2.0, armature_resistances=10.0,
    ...                      viscous_friction=0.01, voltage_limits=100.0)
    >>> a.input_gain, a.armature
    ((20.0, 20.0), (100.0, 100.0))
    """

    n_joints: int
    gear_ratios: tuple
    rotor_inertias: tuple
    torque_constants: tuple
    back_emf_constants: tuple
    armature_resistances: tuple
    voltage_limits: tuple
    viscous_friction: tuple = 0.0
    coulomb_friction: tuple = 0.0
    armature_inductances: tuple = 0.0
    amplifier_gains: tuple = 1.0

    kind = "voltage"

    def __post_init__(self):
        n = _joint_count(self.n_joints)
        object.__setattr__(self, "n_joints", n)
        strict = ("gear_ratios", "torque_constants", "back_emf_constants", "armature_resistances",
                  "voltage_limits", "amplifier_gains")
        for f in fields(self):
            if f.name != "n_joints":
                value = _vector(getattr(self, f.name), f.name, n, positive=f.name in strict)
                object.__setattr__(self, f.name, value)

    @property
    def armature(self):
        """k_r^2 I_m per joint (kg m^2)."""
        return tuple(float(v) for v in np.square(self.gear_ratios) * np.array(self.rotor_inertias))

    @property
    def input_gain(self):
        """k_r k_a k_t / R_a per joint (N m/V): joint torque per commanded volt at rest."""
        kr, ka, kt, ra = (np.array(x) for x in (self.gear_ratios, self.amplifier_gains,
                                                 self.torque_constants,
                                                 self.armature_resistances))
        return tuple(float(v) for v in kr * ka * kt / ra)

    @property
    def viscous_damping(self):
        """k_r^2 F_m per joint (N m s/rad), the F_v of (22) without the back-EMF."""
        return tuple(float(v) for v in np.square(self.gear_ratios)
                     * np.array(self.viscous_friction))

    @property
    def back_emf_damping(self):
        """k_r^2 k_t k_v / R_a per joint (N m s/rad) (PAPER-NOTES 12)."""
        kr, kt, kv, ra = (np.array(x) for x in (self.gear_ratios, self.torque_constants,
                                                 self.back_emf_constants,
                                                 self.armature_resistances))
        return tuple(float(v) for v in kr * kr * kt * kv / ra)

    @property
    def joint_coulomb_friction(self):
        """k_r times the motor's Coulomb friction, per joint (N m at the joint)."""
        return tuple(float(v) for v in np.array(self.gear_ratios)
                     * np.array(self.coulomb_friction))

    @property
    def input_limit(self):
        """U_M per joint (V)."""
        return self.voltage_limits


@dataclass(frozen=True)
class TorqueActuation:
    """Each joint driven by a torque (u in N m, g = B^-1): a torque-controlled arm.

    Every per-joint parameter takes a scalar or one value per joint.

    Parameters
    ----------
    n_joints : int
    torque_limits : > 0, N m.
    viscous_friction : >= 0, N m s/rad at the joint (the F_v of (22)).
    coulomb_friction : >= 0, N m at the joint (for the truth, as for :class:`VoltageActuation`).
    rotor_inertias : reflected rotor inertia >= 0 at the joint, kg m^2 (default 0).

    Examples
    --------
    >>> TorqueActuation(3, torque_limits=87.0).input_gain
    (1.0, 1.0, 1.0)
    """

    n_joints: int
    torque_limits: tuple
    viscous_friction: tuple = 0.0
    coulomb_friction: tuple = 0.0
    rotor_inertias: tuple = 0.0

    kind = "torque"

    def __post_init__(self):
        n = _joint_count(self.n_joints)
        object.__setattr__(self, "n_joints", n)
        for f in fields(self):
            if f.name != "n_joints":
                value = _vector(getattr(self, f.name), f.name, n,
                                positive=f.name == "torque_limits")
                object.__setattr__(self, f.name, value)

    @property
    def armature(self):
        return self.rotor_inertias

    @property
    def input_gain(self):
        return (1.0,) * self.n_joints

    @property
    def viscous_damping(self):
        return self.viscous_friction

    @property
    def back_emf_damping(self):
        return (0.0,) * self.n_joints

    @property
    def joint_coulomb_friction(self):
        return self.coulomb_friction

    @property
    def input_limit(self):
        return self.torque_limits
