"""Physical parameters of the two-link vertical arm with geared DC motors (paper section III-A)."""

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

from emran.robots._validation import check_scalar, per_joint

_POSITIVE_PAIRS = (
    "lengths",
    "com_distances",
    "link_masses",
    "link_inertias",
    "gear_ratios",
    "rotor_inertias",
    "armature_resistances",
    "torque_constants",
    "back_emf_constants",
)


class Workspace(NamedTuple):
    """An explicit workspace for :meth:`NominalModel.bounds`: joint ranges (rad), speeds (rad/s).

    Unpack it into ``bounds``: ``model.bounds(*ERICC_WORKSPACE, uncertainty)``.
    """

    q_min: tuple
    q_max: tuple
    qd_max: tuple


#: Workspace of the ERICC-like arm: shoulder from 30 deg below to 90 deg above the horizontal, elbow
#: +-120 deg relative to link 2, speeds up to 1.5 x the reference bound of 35 deg/s (room for the
#: tracking error). It contains the stretched horizontal pose, where gravity and inertia peak.
ERICC_WORKSPACE = Workspace(
    q_min=(math.radians(-30.0), math.radians(-120.0)),
    q_max=(math.radians(90.0), math.radians(120.0)),
    qd_max=(math.radians(52.5), math.radians(52.5)),
)


#: The ERICC-like arm's joint amplifier gain (V at the motor per V commanded), identified from
#: Table IV by :func:`emran.experiments.amplifier.identify_amplifier_gain` (PAPER-NOTES 15).
ERICC_AMPLIFIER_GAIN = 2.1


@dataclass(frozen=True)
class ArmParameters:
    """Two rigid links in a vertical plane, each joint driven by a geared permanent-magnet DC motor.

    Joint 0 is the paper's joint 2 (shoulder), joint 1 its joint 3 (elbow); q is measured from the
    horizontal, q3 relative to link 2. Per-joint fields take a scalar (same for both joints) or two
    values and are stored as tuples of floats. The motor of the elbow sits on link 2 at the elbow
    (mass ``elbow_motor_mass``, rotor inertia ``rotor_inertias[1]``); the shoulder motor is on the
    base.

    Joint torque from the armature voltage v, armature inductance neglected (PAPER-NOTES 12):
    tau = (k_r k_t / R_a) v - k_r^2 (F_m + k_t k_v / R_a) qdot.

    Parameters
    ----------
    lengths : a1, a2 (m), joint-to-joint length of link 2 and joint-to-tip length of link 3.
    com_distances : l1, l2 (m), distance of each link's centre of mass from its joint.
    link_masses : m_l1, m_l2 (kg).
    link_inertias : I_l1, I_l2 (kg m^2), about the centre of mass, axis normal to the plane.
    elbow_motor_mass : m_m (kg), the elbow motor, carried by link 2 at the elbow.
    gear_ratios : k_r (motor turns per joint turn).
    rotor_inertias : I_m (kg m^2), motor side.
    motor_friction : F_m (N m s/rad), viscous, motor side (>= 0).
    armature_resistances : R_a (ohm).
    torque_constants : k_t (N m/A).
    back_emf_constants : k_v (V s/rad).
    voltage_limit : U_M (V), the amplifier rating: every joint's voltage is clipped to +-U_M.
    gravity : g (m/s^2, >= 0; 0 switches gravity off for bench tests).
    amplifier_gain : A (V at the motor per V commanded, > 0), the joint amplifier between the
        controller's output and each armature: the motor sees A u. 1 = no amplifier.
    rotor_coupling : bool
        Add the elbow rotor's gyroscopic coupling k_r I_m to b12 (Siciliano (7.xx)). MuJoCo's
        joint armature cannot express this off-diagonal term, so it is off by default and
        :class:`MujocoPlant` refuses parameters that switch it on; both engines then model the same
        arm (see the module docs of ``emran.robots.mujoco_plant``).

    Raises
    ------
    ValueError
        naming the field, when a mass, length, inertia or motor constant is not positive (motor
        friction and gravity may be zero).

    Examples
    --------
    >>> p = ArmParameters.siciliano()
    >>> p.lengths, p.gear_ratios, p.voltage_limit
    ((1.0, 1.0), (100.0, 100.0), 100.0)
    >>> ArmParameters.siciliano().replace(link_masses=(-1.0, 50.0))
    Traceback (most recent call last):
    ...
    ValueError: link_masses must be positive, got -1.0
    """

    lengths: tuple
    com_distances: tuple
    link_masses: tuple
    link_inertias: tuple
    elbow_motor_mass: float
    gear_ratios: tuple
    rotor_inertias: tuple
    motor_friction: tuple
    armature_resistances: tuple
    torque_constants: tuple
    back_emf_constants: tuple
    voltage_limit: float
    gravity: float = 9.81
    rotor_coupling: bool = False
    amplifier_gain: float = 1.0

    def __post_init__(self):
        for name in _POSITIVE_PAIRS:
            object.__setattr__(self, name, per_joint(getattr(self, name), name, positive=True))
        object.__setattr__(
            self,
            "motor_friction",
            per_joint(self.motor_friction, "motor_friction", nonnegative=True),
        )
        for name in ("elbow_motor_mass", "voltage_limit", "amplifier_gain"):
            object.__setattr__(self, name, check_scalar(getattr(self, name), name, positive=True))
        object.__setattr__(self, "gravity", check_scalar(self.gravity, "gravity", nonnegative=True))
        if not isinstance(self.rotor_coupling, bool):
            raise ValueError(f"rotor_coupling must be a bool, got {self.rotor_coupling!r}")

    def replace(self, **changes):
        """Return a copy with some fields changed (validated again).

        >>> ArmParameters.siciliano().replace(gravity=0.0).gravity
        0.0
        """
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise ValueError(f"unknown ArmParameters fields: {sorted(unknown)}")
        values.update(changes)
        return ArmParameters(**values)

    @property
    def motor_gains(self):
        """k_r k_t / R_a per joint (N m/V): joint torque per armature volt at rest."""
        return tuple(
            kr * kt / ra
            for kr, kt, ra in zip(
                self.gear_ratios, self.torque_constants, self.armature_resistances, strict=True
            )
        )

    @property
    def joint_damping(self):
        """k_r^2 (F_m + k_t k_v / R_a) per joint (N m s/rad): viscous friction plus back-EMF."""
        return tuple(
            kr**2 * (fm + kt * kv / ra)
            for kr, fm, kt, kv, ra in zip(
                self.gear_ratios,
                self.motor_friction,
                self.torque_constants,
                self.back_emf_constants,
                self.armature_resistances,
                strict=True,
            )
        )

    @classmethod
    def siciliano(cls):
        """The two-link vertical arm of Siciliano et al. (2009), sec. 7.3.2, motors of sec. 8.7.

        a1 = a2 = 1 m, l1 = l2 = 0.5 m, m_l = 50 kg, I_l = 10 kg m^2, k_r = 100, m_m = 5 kg,
        I_m = 0.01 kg m^2, F_m = 0.01 N m s/rad, R_a = 10 ohm, k_t = 2 N m/A, k_v = 2 V s/rad,
        g = 9.81 (PAPER-NOTES section 2). The book gives no voltage limit: U_M = 100 V is our
        assumption: holding the stretched arm horizontally takes 1030 N m at the shoulder, 52 V at
        k_r k_t / R_a = 20 N m/V, so 100 V leaves room to move. The book's b12 contains k_r I_m; it
        is left out here (``rotor_coupling=False``) so that both plants model the same arm; pass
        ``.replace(rotor_coupling=True)`` for the book's exact matrix on the analytic side.
        """
        return cls(
            lengths=(1.0, 1.0),
            com_distances=(0.5, 0.5),
            link_masses=(50.0, 50.0),
            link_inertias=(10.0, 10.0),
            elbow_motor_mass=5.0,
            gear_ratios=(100.0, 100.0),
            rotor_inertias=(0.01, 0.01),
            motor_friction=(0.01, 0.01),
            armature_resistances=(10.0, 10.0),
            torque_constants=(2.0, 2.0),
            back_emf_constants=(2.0, 2.0),
            voltage_limit=100.0,
        )

    @classmethod
    def ericc_like(cls):
        """An arm like the ERICC's links 2 and 3 (its real values are not public, PAPER-NOTES 2).

        Every value is an assumption; the reason is given with it.

        - lengths a1 = 0.25 m, a2 = 0.30 m: a bench-top educational arm with a reach of about half a
          metre (link 3 measured to the tool point, where the payload sits).
        - link masses 2.5 kg, 1.8 kg: aluminium links; link 3 carries the two wrist motors.
        - centres of mass l1 = 0.12 m (about mid-link), l2 = 0.17 m (pulled out by the wrist
          motors).
        - link inertias m a^2 / 12 about the centre of mass: uniform slender links,
          0.0130 and 0.0135 kg m^2.
        - elbow motor and gearbox 0.6 kg at the elbow.
        - the same permanent-magnet DC motor on both joints, of the 100 W, 24 V class:
          k_t = k_v = 0.03 N m/A = V s/rad (equal in SI units), rotor plus gearbox input inertia
          I_m = 2e-5 kg m^2, bearing and brush friction F_m = 1e-5 N m s/rad (a few per cent of the
          back-EMF damping k_t k_v / R_a).
        - gears k_r = 150 (shoulder), 100 (elbow): the shoulder carries the whole arm.
        - R_a = 0.47 ohm: the calibrated value, chosen so that min ||g|| is near Table II's 10.3
          (rad/s^2)/V; plausible for the motor class (stall current 21 A at 10 V).
        - U_M = 10 V: the DS1102 board's analogue outputs span +-10 V, so the commanded voltages
          are those of the board (the paper's Figs. 7, 9, 13).
        - amplifier gain A = 2.1 (:data:`ERICC_AMPLIFIER_GAIN`): the joint interface module
          "contains the hardware to drive the motors" (section IV-A), an amplifier of unknown gain.
          One unknown fitted to one datum (PAPER-NOTES 4 and 15): the gain at which Table IV's PID,
          with the paper's gains, on training references without payload, gives the paper's summed
          IAE (14.92 + 15.99 deg*s); the rule is
          :func:`emran.experiments.amplifier.identify_amplifier_gain`, re-run by
          ``tests/robots/test_amplifier.py``. The calibration figures below are per volt at the
          motor (``calibration_figures`` leaves the amplifier out).
        - g = 9.81 m/s^2, the rotor coupling k_r I_m of b12 left out (see ``rotor_coupling``).

        Calibration figures (``calibration_figures`` over ``ERICC_WORKSPACE``, a 41 x 42 grid;
        re-checked by ``tests/robots/test_robots_parameters.py``):

        ===============================================  ==================  =================
        rule                                             figure              target
        ===============================================  ==================  =================
        min over q of sigma_min(g(q)), nominal           10.32 (rad/s^2)/V   near 10.3
        ... with the 2 kg payload                        5.35 (rad/s^2)/V
        2 kg at the tip, q = 0: diag B grows by          +70 %, +68 %        matters
        ... and G grows by                               +91 %, +196 %       matters
        holding the 2 kg payload, max over q             24 %, 14 % of U_M   <= about 60 %
        holding without payload                          12 %, 5 % of U_M
        following 35 deg/s, 10 deg/s^2 with 2 kg         52 %, 33 % of U_M   <= about 80 %
        ===============================================  ==================  =================

        The 10 V board range and the g_min of Table II leave the arm a wide voltage margin: at
        g_min = 10.3 the holding share is (G/B) / (g_min U_M), and G/B stays below about 30 rad/s^2
        for any arm of this size. Consequences worth knowing: the no-load joint speeds at U_M are
        127 and 190 deg/s, and the mechanical time constants (eigenvalues of B^-1 F_v) are 11 to
        23 ms, close to the 10 ms sample, so the Euler model (25) is coarse and n(k) carries a
        discretisation part (``NominalModel.bounds`` accounts for it).
        """
        return cls(
            lengths=(0.25, 0.30),
            com_distances=(0.12, 0.17),
            link_masses=(2.5, 1.8),
            link_inertias=(2.5 * 0.25**2 / 12.0, 1.8 * 0.30**2 / 12.0),
            elbow_motor_mass=0.6,
            gear_ratios=(150.0, 100.0),
            rotor_inertias=(2e-5, 2e-5),
            motor_friction=(1e-5, 1e-5),
            armature_resistances=(0.47, 0.47),
            torque_constants=(0.03, 0.03),
            back_emf_constants=(0.03, 0.03),
            voltage_limit=10.0,
            amplifier_gain=ERICC_AMPLIFIER_GAIN,
        )


TWO_LINK_ARMS = {"ericc_like": ArmParameters.ericc_like, "siciliano": ArmParameters.siciliano}
"""The built-in 2-link arms by their one name (``emran robots``, ``--robot``, sweep specs), each a
constructor of its :class:`ArmParameters`."""
