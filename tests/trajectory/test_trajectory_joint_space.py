"""References for n joints: inside the limits, within the bounds, rest-to-rest, all joints moved."""

import numpy as np
import pytest

from emran.robots import load
from emran.trajectory import (
    PAPER_MAX_ACCELERATION,
    PAPER_MAX_VELOCITY,
    joint_space_reference,
    reference_workspace,
    training_references,
)


@pytest.mark.parametrize("name", ["puma560", "panda", "ur5"])
def test_reference_stays_in_the_limits_and_bounds_and_moves_every_joint(name):
    robot = load(name)
    ref = joint_space_reference(robot.home, robot.q_limits)
    limits = np.array(robot.q_limits)
    assert ref.n_joints == robot.n_joints
    assert np.all(ref.q >= limits[:, 0]) and np.all(ref.q <= limits[:, 1])
    assert np.abs(ref.qd).max() <= PAPER_MAX_VELOCITY + 1e-12
    assert np.abs(ref.qdd).max() <= PAPER_MAX_ACCELERATION + 1e-12
    assert np.all(np.ptp(ref.q, axis=0) > np.radians(10.0))
    assert np.allclose(ref.q[0], robot.home) and np.allclose(ref.q[-1], robot.home)
    assert np.allclose(ref.qd[-1], 0.0)


def test_workspace_keeps_its_margin_from_a_near_limit():
    # home 0.1 rad above the lower limit: 80 % of 0.1 on both sides
    box = reference_workspace([0.1, 0.0], [[0.0, 3.0], [-3.0, 3.0]])
    assert box[0] == pytest.approx([0.02, 0.18])
    assert box[1] == pytest.approx([-np.radians(45.0), np.radians(45.0)])
    with pytest.raises(ValueError, match="home must lie inside q_limits"):
        reference_workspace([4.0, 0.0], [[0.0, 3.0], [-3.0, 3.0]])


def test_bounds_too_low_for_the_schedule_are_refused():
    with pytest.raises(ValueError, match="max_velocity, max_acceleration"):
        joint_space_reference(np.zeros(3), np.tile([-2.0, 2.0], (3, 1)), max_velocity=0.05,
                              max_acceleration=0.02)


def test_training_references_for_n_joints_stay_in_their_workspace():
    box = reference_workspace(np.zeros(6), np.tile([-2.0, 2.0], (6, 1)))
    refs = training_references(seed=3, n=2, duration=20.0, workspace=box)
    for ref in refs:
        assert ref.n_joints == 6
        assert np.all(ref.q >= box[:, 0] - 1e-9) and np.all(ref.q <= box[:, 1] + 1e-9)
    # two joints: the default workspace gives the same sequences as before (same random stream)
    assert np.array_equal(training_references(seed=3, n=1, duration=5.0)[0].q,
                          training_references(seed=3, n=1, duration=5.0,
                                              workspace=np.radians([[-30.0, 60.0],
                                                                    [-70.0, 70.0]]))[0].q)
