"""A robot description that no rigid body has is refused by name before anything is built:
a NaN, infinite or negative mass, a zero or non-physical inertia, a joint that moves no mass, or
no joint at all (before: f = nan, g = inf or an IndexError, with no word of which link)."""

import numpy as np
import pytest

from emran.robots import ArmParameters, Robot, TorqueActuation
from emran.robots.builtin import two_link_actuation, two_link_urdf
from emran.robots.description import check_inertia

ACTUATION = TorqueActuation(2, torque_limits=10.0)


def inertial(mass="1.0", ixx="0.1", iyy="0.1", izz="0.1", ixy="0", ixz="0", iyz="0"):
    return (f'<inertial><origin xyz="0.25 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" '
            f'izz="{izz}"/></inertial>')


def urdf(link1=None, link2=None, joints=True):
    """Two links on two hinges about -y; ``link1``, ``link2``: their <inertial> text."""
    link1 = inertial() if link1 is None else link1
    link2 = inertial() if link2 is None else link2
    lim = '<axis xyz="0 -1 0"/><limit lower="-3" upper="3" effort="10" velocity="10"/>'
    hinges = (f'<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
              f'<origin xyz="0 0 0"/>{lim}</joint>'
              f'<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>'
              f'<origin xyz="0.5 0 0"/>{lim}</joint>') if joints else ""
    return (f'<robot name="arm"><link name="base"/><link name="l1">{link1}</link>'
            f'<link name="l2">{link2}</link>{hinges}</robot>')


def test_a_valid_description_builds():
    robot = Robot.from_urdf(urdf(), ACTUATION)
    assert robot.joints == ("j1", "j2") and robot.flange == "l2"
    # a thin disc meets the triangle inequality with equality: a body, not an error
    Robot.from_urdf(urdf(link2=inertial(ixx="0.05", iyy="0.05", izz="0.1")), ACTUATION)
    # a massless frame without inertia hangs anywhere
    Robot.from_urdf(urdf().replace('<link name="base"/>',
                                   f'<link name="base">{inertial("0", "0", "0", "0")}</link>'),
                    ACTUATION)
    arm = ArmParameters.ericc_like()
    assert Robot.from_urdf(two_link_urdf(arm), two_link_actuation(arm)).n_joints == 2


@pytest.mark.parametrize("link2, message", [
    (inertial(mass="nan"), "link 'l2': mass must be a finite number >= 0 kg, got nan"),
    (inertial(mass="-1.5"), "link 'l2': mass must be a finite number >= 0 kg, got -1.5"),
    (inertial(mass="inf"), "link 'l2': mass must be a finite number >= 0 kg, got inf"),
    (inertial(mass="heavy"), "link 'l2': mass: expected a number, got 'heavy'"),
    (inertial(ixx="nan"), "link 'l2': inertia must be a finite 3 x 3 tensor"),
    (inertial(iyy="1e400"), "link 'l2': inertia must be a finite 3 x 3 tensor"),
    (inertial(ixx="0", iyy="0", izz="0"), "link 'l2': inertia must be positive definite "
                                          "for a mass of 1.0 kg"),
    (inertial(ixx="-0.1"), "link 'l2': inertia must be positive definite"),
    # every moment positive, yet not definite: eigenvalues -0.1, 0.2, 0.3... of this tensor
    (inertial(ixx="0.1", iyy="0.1", izz="0.1", ixy="0.2"), "link 'l2': inertia must be "
                                                           "positive definite"),
    (inertial(ixx="0.01", iyy="0.01", izz="0.1"), "link 'l2': inertia must satisfy the "
                                                  "triangle inequality of the principal moments"),
    (inertial(mass="0"), "link 'l2': a massless link must have no inertia"),
    ('<inertial><inertia ixx="1" iyy="1" izz="1"/></inertial>',
     "link 'l2': <inertial> must give <mass value=...>"),
    ('<inertial><mass value="1"/></inertial>', "link 'l2': <inertial> must give <inertia"),
])
def test_a_non_physical_link_is_refused_by_name(link2, message):
    with pytest.raises(ValueError) as info:
        Robot.from_urdf(urdf(link2=link2), ACTUATION)
    assert message in str(info.value)


def test_a_joint_that_moves_no_mass_is_refused():
    """The last link massless (no <inertial>): the second column of M(q) is zero, g = inf."""
    with pytest.raises(ValueError, match="joint 'j2': moves no mass"):
        Robot.from_urdf(urdf(link2=""), ACTUATION)
    # the first joint still moves the first link: only the second is named
    with pytest.raises(ValueError, match="joint 'j1': moves no mass"):
        Robot.from_urdf(urdf(link1="", link2=""), ACTUATION)


def test_a_description_without_joints_is_refused():
    with pytest.raises(ValueError, match="no revolute or continuous joint to control"):
        Robot.from_urdf(urdf(joints=False), TorqueActuation(1, torque_limits=1.0))
    with pytest.raises(ValueError, match=r"joints must name at least one of the URDF's joints"):
        Robot.from_urdf(urdf(), ACTUATION, joints=[])


def _mjcf(mass="1", inertia="0.1 0.1 0.1", joint='<joint name="j1" axis="0 1 0"/>'):
    return (f'<mujoco><worldbody><body name="a">{joint}<inertial pos="0.5 0 0" mass="{mass}" '
            f'diaginertia="{inertia}"/></body></worldbody></mujoco>')


@pytest.mark.parametrize("text, message", [
    (_mjcf(mass="inf"), "body 'a': mass must be a finite number >= 0 kg, got inf"),
    (_mjcf(inertia="inf inf inf"), "body 'a': inertia must be a finite 3 x 3 tensor"),
    (_mjcf(joint=""), "path: the MJCF has no hinge joint to control"),
    # what MuJoCo's compiler refuses itself, named by the body
    (_mjcf(mass="-1"), "Element name 'a'"),
    (_mjcf(inertia="0.1 0.1 0.5"), "A + B >= C"),
])
def test_a_non_physical_mjcf_is_refused_by_name(text, message):
    with pytest.raises(ValueError) as info:
        Robot.from_mjcf(text, TorqueActuation(1, torque_limits=10.0))
    assert message in str(info.value)


def test_check_inertia_takes_the_tensor_in_any_frame():
    """The principal moments are the tensor's eigenvalues: a valid body rotated stays valid, an
    invalid one stays invalid."""
    c, s = np.cos(0.7), np.sin(0.7)
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    check_inertia("x", 2.0, rotation @ np.diag([0.1, 0.2, 0.25]) @ rotation.T)
    with pytest.raises(ValueError, match="triangle"):
        check_inertia("x", 2.0, rotation @ np.diag([0.1, 0.2, 0.35]) @ rotation.T)
