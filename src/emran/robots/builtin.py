"""The built-in robots: ``load(name)`` and the table ``emran robots`` prints.

- ``ericc_like``, ``siciliano``: the two-link vertical arms of :class:`ArmParameters` as a URDF
  (the same arm as the embedded analytic model, which
  ``tests/robots/test_robots_pinocchio.py`` checks against Pinocchio on this description);
- ``puma560``: 6 joints, voltage, the published set (:mod:`emran.robots.puma560`);
- ``panda`` (7 joints) and ``ur5`` (6), torque, from the URDFs of the ``example-robot-data``
  wheel (BSD-3), found inside the installed package.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emran.extras import MissingExtra
from emran.robots import puma560 as P
from emran.robots.actuation import TorqueActuation, VoltageActuation
from emran.robots.description import Robot, urdf_joint_damping
from emran.robots.parameters import ERICC_WORKSPACE, ArmParameters


def two_link_urdf(params):
    """The URDF of a two-link :class:`ArmParameters` arm (hinges about -y, gravity along -z).

    Link 2 carries the elbow motor at the elbow (mass m_m, rotor inertia I_m2 as a body of its
    own, which turns with link 2); the rotors' reflected inertias k_r^2 I_m are the actuation's
    armature. The flange ``tip`` is at the end of link 3, where the payload sits.
    """
    (a1, a2), (l1, l2) = params.lengths, params.com_distances
    (m1, m2), (i1, i2) = params.link_masses, params.link_inertias
    im2 = params.rotor_inertias[1]

    def inertial(x, mass, inertia):
        return (f'<inertial><origin xyz="{x!r} 0 0"/><mass value="{mass!r}"/>'
                f'<inertia ixx="{inertia!r}" ixy="0" ixz="0" iyy="{inertia!r}" iyz="0" '
                f'izz="{inertia!r}"/></inertial>')

    def joint(name, kind, parent, child, x, axis=True):
        lim = '<axis xyz="0 -1 0"/><limit lower="-3.2" upper="3.2" effort="1e4" velocity="10"/>'
        return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                f'<child link="{child}"/><origin xyz="{x!r} 0 0"/>{lim if axis else ""}</joint>')

    return "\n".join([
        '<robot name="two_link_vertical_arm">', '<link name="base"/>',
        f'<link name="link2">{inertial(l1, m1, i1)}</link>',
        f'<link name="elbow_motor">{inertial(0.0, params.elbow_motor_mass, im2)}</link>',
        f'<link name="link3">{inertial(l2, m2, i2)}</link>', '<link name="tip"/>',
        joint("q2", "revolute", "base", "link2", 0.0),
        joint("elbow_motor_mount", "fixed", "link2", "elbow_motor", a1, axis=False),
        joint("q3", "revolute", "link2", "link3", a1),
        joint("tip_mount", "fixed", "link3", "tip", a2, axis=False), "</robot>"])


def two_link_actuation(params):
    """The voltage actuation of an :class:`ArmParameters` arm (its amplifier gain if it has one)."""
    return VoltageActuation(
        2, gear_ratios=params.gear_ratios, rotor_inertias=params.rotor_inertias,
        torque_constants=params.torque_constants, back_emf_constants=params.back_emf_constants,
        armature_resistances=params.armature_resistances, voltage_limits=params.voltage_limit,
        viscous_friction=params.motor_friction,
        amplifier_gains=getattr(params, "amplifier_gain", 1.0))


def from_arm_parameters(params, name, source):
    """A :class:`Robot` of a two-link :class:`ArmParameters` arm (``rotor_coupling`` off) that
    carries ``params`` as its analytic implementation (``Robot.analytic``)."""
    if params.rotor_coupling:
        raise ValueError("params.rotor_coupling must be False: a URDF's joint armature cannot "
                         "express the rotor coupling k_r I_m in b12")
    limits = tuple(zip(ERICC_WORKSPACE.q_min, ERICC_WORKSPACE.q_max, strict=True))
    robot = Robot.from_urdf(two_link_urdf(params), two_link_actuation(params), name=name,
                            flange="tip", home=(0.0, 0.0), q_limits=limits, source=source)
    return dataclasses.replace(robot, analytic=params)


def example_robot_data_urdf(relative):
    """The path of a URDF inside the installed ``example-robot-data`` wheel."""
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise MissingExtra("example_robot_data", "robots", f"the robot of {relative}") from None
    for file in files:
        if str(file).replace("\\", "/").endswith(relative):
            return Path(file.locate())
    raise ValueError(f"name: {relative} is not inside the installed example-robot-data")


def _puma560():
    text = P.puma560_urdf()
    limits = tuple((math.radians(lo), math.radians(hi)) for lo, hi in P.LIMITS_DEG)
    # the amplifier gain comes from the arm's own gravity at qs (puma560.amplifier_gain)
    from emran.robots.pinocchio_model import PinocchioModel

    probe = Robot.from_urdf(text, P.puma560_actuation(1.0), q_limits=limits, home=P.QZ)
    gravity = PinocchioModel(probe).gravity(np.array(P.QS))
    return Robot.from_urdf(
        text, P.puma560_actuation(P.amplifier_gain(gravity[1])), name="puma560", flange="flange",
        home=P.QZ, q_limits=limits,
        source="Corke & Armstrong-Helouvry, ICRA 1994 consensus set (robots/PUMA560.md); "
               "electrical constants and amplifier chosen (emran.robots.puma560)")


#: The Panda's "ready" posture of Franka's own examples, away from every limit.
PANDA_READY = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
#: The UR5 elbow-up posture with the tool pointing down.
UR5_HOME = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)
#: UR5 joints turn +-2 pi; the references stay within +-pi of home.
UR5_RANGE = math.pi


def _torque_arm(relative, name, flange, home, limits=None):
    path = example_robot_data_urdf(relative)
    text = path.read_text()
    probe = Robot.from_urdf(text, TorqueActuation(len(home), torque_limits=1.0), home=home,
                            q_limits=limits)
    efforts = []
    for joint in probe.joints:
        start = text.index(f'name="{joint}"')
        limit = text[start:].split("<limit", 1)[1].split("/>", 1)[0]
        efforts.append(float(limit.split('effort="', 1)[1].split('"', 1)[0]))
    actuation = TorqueActuation(len(home), torque_limits=efforts,
                                viscous_friction=urdf_joint_damping(text, probe.joints))
    version = importlib.metadata.version("example-robot-data")
    return Robot.from_urdf(text, actuation, name=name, flange=flange, home=home,
                           q_limits=probe.q_limits,
                           source=f"example-robot-data {version} {relative} (BSD-3); torque "
                                  "limits its <limit effort>, viscous friction its <dynamics "
                                  "damping>")


def _panda():
    return _torque_arm("panda_description/urdf/panda.urdf", "panda", "panda_link8", PANDA_READY)


def _ur5():
    limits = tuple((h - UR5_RANGE, h + UR5_RANGE) for h in UR5_HOME)
    return _torque_arm("ur_description/urdf/ur5_robot.urdf", "ur5", "tool0", UR5_HOME, limits)


@dataclass(frozen=True)
class BuiltIn:
    """One built-in robot as ``emran robots`` lists it, before (or without) building it."""

    joints: int
    actuation: str
    build: Callable[[], Robot]
    extra: str | None = None
    """The extra its description or its nominal model needs beyond the base install."""


_BUILT_IN = {
    "ericc_like": BuiltIn(2, "voltage", lambda: from_arm_parameters(
        ArmParameters.ericc_like(), "ericc_like",
        "ArmParameters.ericc_like(): an arm like the ERICC's links 2 and 3 (PAPER-NOTES 2)")),
    "siciliano": BuiltIn(2, "voltage", lambda: from_arm_parameters(
        ArmParameters.siciliano(), "siciliano",
        "ArmParameters.siciliano(): Siciliano et al. (2009) sec. 7.3.2, motors of sec. 8.7")),
    "puma560": BuiltIn(6, "voltage", _puma560, extra="robots"),
    "panda": BuiltIn(7, "torque", _panda, extra="robots"),
    "ur5": BuiltIn(6, "torque", _ur5, extra="robots"),
}

NAMES = tuple(_BUILT_IN)


@functools.cache
def load(name):
    """The built-in robot ``name`` (one of :data:`NAMES`), built once and shared (immutable).

    >>> load("panda").n_joints, load("panda").kind
    (7, 'torque')
    >>> load("abb")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: name must be one of ('ericc_like', ..., 'ur5'), got 'abb'
    """
    if name not in _BUILT_IN:
        raise ValueError(f"name must be one of {NAMES}, got {name!r}")
    return _BUILT_IN[name].build()


def catalogue():
    """One row per built-in robot: name, joints, actuation, source (what ``emran robots`` lists).

    A robot whose extra is not installed is listed all the same, its source saying which extra
    to install."""
    rows = []
    for name, entry in _BUILT_IN.items():
        try:
            source = load(name).source
        except MissingExtra as exc:
            source = f'needs the {exc.extra} extra: pip install -e ".[{exc.extra}]"'
        rows.append({"name": name, "joints": entry.joints, "actuation": entry.actuation,
                     "source": source})
    return rows
