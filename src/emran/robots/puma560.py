"""The Unimation Puma 560 with its published parameters, as a URDF and a voltage actuation.

Kinematics, link masses, centres of mass, inertias, gear ratios, rotor inertias and friction are the
consensus set of P. Corke and B. Armstrong-Helouvry, "A search for consensus among model parameters
reported for the PUMA 560 robot", ICRA 1994 (built on B. Armstrong, O. Khatib, J. Burdick, ICRA
1986), in the standard Denavit-Hartenberg convention, SI units, as the Robotics Toolbox distributes
them. What that set does not contain is chosen by the rules stated at :func:`puma560_actuation`.
"""

import math

import numpy as np

from emran.robots.actuation import VoltageActuation

#: Standard DH rows (d, a, alpha) in m, m, rad, and the joint limits in degrees.
DH = ((0.672, 0.0, math.pi / 2), (0.0, 0.4318, 0.0), (0.15005, 0.0203, -math.pi / 2),
      (0.4318, 0.0, math.pi / 2), (0.0, 0.0, -math.pi / 2), (0.0, 0.0, 0.0))
LIMITS_DEG = ((-160.0, 160.0), (-45.0, 225.0), (-225.0, 45.0), (-110.0, 170.0),
              (-100.0, 100.0), (-266.0, 266.0))

#: Link masses (kg), centres of mass in the link frame (m), principal inertias about the centre of
#: mass in the link frame (kg m^2). Link 1's mass was not identified and its inertia is only its
#: 0.35 kg m^2 about the joint-1 axis (its y axis): see ``LINK1_*``.
MASSES = (None, 17.4, 4.8, 0.82, 0.34, 0.09)
COMS = ((0.0, 0.0, 0.0), (-0.3638, 0.006, 0.2275), (-0.0203, -0.0141, 0.070), (0.0, 0.019, 0.0),
        (0.0, 0.0, 0.0), (0.0, 0.0, 0.032))
INERTIAS = ((None, 0.35, None), (0.13, 0.524, 0.539), (0.066, 0.086, 0.020),
            (1.8e-3, 1.3e-3, 1.8e-3), (0.3e-3, 0.4e-3, 0.3e-3), (0.15e-3, 0.15e-3, 0.04e-3))

#: Link 3's published Izz, 0.0125, violates the triangle inequality of a rigid body
#: (Ixx + Izz = 0.0785 < Iyy = 0.086): MuJoCo refuses it, so it is raised to 0.020 = Iyy - Ixx,
#: the smallest physical value (a departure from the consensus set by this rule, PAPER-NOTES 17).
#: Link 1 turns about joint 1's axis only, and its centre of mass sits on that axis (the frame-1
#: origin): its mass and its inertia about axes normal to the joint enter no joint torque. MuJoCo
#: still wants a physical body (mass > 0, triangle inequality), so link 1 gets 1 kg and
#: Ixx = Izz = 0.175 kg m^2 (half its 0.35): a choice with no effect on the dynamics.
LINK1_MASS = 1.0
LINK1_NORMAL_INERTIA = 0.175

#: Drives, measured at the motor: gear ratio (its sign, a direction convention, dropped), rotor
#: inertia (kg m^2), viscous friction (N m s/rad), Coulomb friction for negative and positive
#: speeds (N m).
GEAR_RATIOS = (62.6111, 107.815, 53.7063, 76.0364, 71.923, 76.686)
ROTOR_INERTIAS = (200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6)
VISCOUS = (1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6)
COULOMB = ((0.395, -0.435), (0.126, -0.071), (0.132, -0.105), (11.2e-3, -16.9e-3),
           (9.26e-3, -14.5e-3), (3.96e-3, -10.5e-3))

#: Chosen, not published in the consensus set (see :func:`puma560_actuation`).
TORQUE_CONSTANTS = (0.22, 0.22, 0.22, 0.07, 0.07, 0.07)
ARMATURE_RESISTANCES = (2.0, 2.0, 2.0, 4.0, 4.0, 4.0)
VOLTAGE_LIMIT = 10.0
HOLDING_SHARE = 0.5
SPEED_FACTOR = 2.0
REFERENCE_SPEED = math.radians(35.0)  # the paper's reference bound (section IV-C), rad/s

#: Named postures: qz (zero, the L shape), qr (ready), qs (stretched horizontally).
QZ = (0.0,) * 6
QR = (0.0, math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0)
QS = (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0)


def _rot_x(alpha):
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _f(v):
    return " ".join(repr(float(x)) for x in v)


def puma560_urdf():
    """The URDF text: joint i turns about z_{i-1}; link i's inertial is placed at its DH frame i.

    With standard DH, T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i): in the frame that turns
    with joint i, frame i sits at (a_i, 0, d_i) rotated by Rx(alpha_i), which is where joint i+1
    and link i's centre of mass and inertia (given in frame i) are placed.
    """
    links, joints = ['  <link name="base"/>'], []
    parent = "base"
    origin = ((0.0, 0.0, 0.0), 0.0)
    for i, ((d, a, alpha), (low, high)) in enumerate(zip(DH, LIMITS_DEG, strict=True)):
        name = f"link{i + 1}"
        mass = LINK1_MASS if MASSES[i] is None else MASSES[i]
        ixx, iyy, izz = (LINK1_NORMAL_INERTIA if v is None else v for v in INERTIAS[i])
        com = np.array([a, 0.0, d]) + _rot_x(alpha) @ np.array(COMS[i])
        links.append(
            f'  <link name="{name}">\n    <inertial>\n      <origin xyz="{_f(com)}" '
            f'rpy="{alpha!r} 0 0"/>\n      <mass value="{mass!r}"/>\n'
            f'      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>'
            "\n    </inertial>\n  </link>")
        joints.append(
            f'  <joint name="joint{i + 1}" type="revolute">\n    <parent link="{parent}"/>\n'
            f'    <child link="{name}"/>\n    <origin xyz="{_f(origin[0])}" '
            f'rpy="{origin[1]!r} 0 0"/>\n    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{math.radians(low)!r}" upper="{math.radians(high)!r}" '
            'effort="1000" velocity="10"/>\n  </joint>')
        parent, origin = name, ((a, 0.0, d), alpha)
    links.append('  <link name="flange"/>')
    joints.append(f'  <joint name="flange_joint" type="fixed">\n    <parent link="{parent}"/>\n'
                  f'    <child link="flange"/>\n    <origin xyz="{_f(origin[0])}" '
                  f'rpy="{origin[1]!r} 0 0"/>\n  </joint>')
    return '<robot name="puma560">\n' + "\n".join(links + joints) + "\n</robot>\n"


def puma560_actuation(amplifier_gain):
    """The drives: published gears, rotor inertias, friction; chosen electrical constants.

    Chosen by stated rules (the consensus set has no electrical constants or amplifiers):

    - torque constant k_t = back-EMF constant k_v (equal in SI units) 0.22 N m/A on the large
      motors (joints 1-3) and 0.07 N m/A on the small wrist motors (joints 4-6): the order of the
      permanent-magnet servo motors of this size; an assumption.
    - armature resistance R_a 2 ohm (joints 1-3) and 4 ohm (joints 4-6), same class: an assumption.
    - inductance 0 (the quasi-static motor of PAPER-NOTES 12; an :class:`Uncertainty` adds it).
    - Coulomb friction: the mean of the published magnitudes for the two directions.
    - U_M = 10 V at the amplifier's input (a controller board's range, as for ERICC), one
      amplifier gain k_a for all joints, ``amplifier_gain``, from :func:`amplifier_gain`: the
      smallest with which joint 2 holds the stretched arm (qs) within half its authority
      k_r k_a k_t / R_a U_M and every joint runs unloaded at U_M at least twice the reference
      speed, 70 deg/s (the no-load speed k_a U_M / (k_r k_v) does not depend on R_a; with the
      holding rule alone joint 1 could not reach 35 deg/s against its back-EMF).
    """
    return VoltageActuation(
        6, gear_ratios=GEAR_RATIOS, rotor_inertias=ROTOR_INERTIAS,
        torque_constants=TORQUE_CONSTANTS, back_emf_constants=TORQUE_CONSTANTS,
        armature_resistances=ARMATURE_RESISTANCES, voltage_limits=VOLTAGE_LIMIT,
        viscous_friction=VISCOUS,
        coulomb_friction=tuple(0.5 * (abs(lo) + abs(hi)) for lo, hi in COULOMB),
        amplifier_gains=amplifier_gain)


def amplifier_gain(gravity_at_qs_joint2):
    """The smallest k_a meeting both rules: joint 2 holds the stretched arm (qs) within
    ``HOLDING_SHARE`` of its authority, and every joint's no-load speed at U_M is at least
    ``SPEED_FACTOR`` x the reference speed bound ``REFERENCE_SPEED``."""
    j = 1
    # k_r k_a k_t / R_a * (HOLDING_SHARE U_M) = |G_2(qs)|
    holding = abs(gravity_at_qs_joint2) * ARMATURE_RESISTANCES[j] / (
        GEAR_RATIOS[j] * TORQUE_CONSTANTS[j] * HOLDING_SHARE * VOLTAGE_LIMIT)
    # no-load joint speed k_a U_M / (k_r k_v) >= SPEED_FACTOR V_ref on every joint
    speed = max(SPEED_FACTOR * REFERENCE_SPEED * kr * kv / VOLTAGE_LIMIT
                for kr, kv in zip(GEAR_RATIOS, TORQUE_CONSTANTS, strict=True))
    return max(holding, speed)
