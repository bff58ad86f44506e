"""A robot's implementation (emran.robots.implementation): the 2-link arms run on their analytic
model and plant, chosen automatically, and these are the arm the robot's description is.

Tolerance and its reason: the analytic plant integrates the equations of section III-A by RK4
at its own substep, MuJoCo the description's rigid bodies by RK4 at 2 ms, both under a
zero-order hold at 10 ms; over 0.3 s of a constant command they agree to 6e-8 rad on the
ERICC-like arm (the one whose 11-23 ms mechanical time constants are nearest the step) and to
3e-10 rad on Siciliano's. 1e-6 rad leaves a factor of 15 for the integrators and is far below
what a modelling difference gives (the mass-error test below: 5e-4 rad).
"""

import numpy as np
import pytest

from emran.robots import (
    AnalyticPlant,
    ArmParameters,
    NominalModel,
    Robot,
    RobotPlant,
    Uncertainty,
    load,
)
from emran.robots.implementation import implementation_of, nominal_model, truth_plant

TOLERANCE = 1e-6
STEPS = 30  # 0.3 s at 10 ms


def _path(plant, robot):
    u = 0.2 * np.array([1.0, -1.0]) * np.array(robot.actuation.input_limit)
    plant.reset(np.array(robot.home))
    return np.array([(plant.step(u), plant.state[0])[1] for _ in range(STEPS)])


def test_the_two_link_robots_carry_their_analytic_parameters_and_the_others_none():
    assert load("ericc_like").analytic == ArmParameters.ericc_like()
    assert load("siciliano").analytic == ArmParameters.siciliano()
    assert load("puma560").analytic is None
    assert implementation_of(load("ericc_like")) == "analytic"
    assert implementation_of(load("puma560")) == "rigid-body"


def test_the_analytic_implementation_is_chosen_and_the_rigid_body_one_can_be_asked_for():
    pytest.importorskip("pinocchio")
    from emran.robots import PinocchioModel

    robot = load("ericc_like")
    assert type(nominal_model(robot)) is NominalModel
    assert type(truth_plant(robot)) is AnalyticPlant
    assert type(nominal_model(robot, prefer="rigid-body")) is PinocchioModel
    assert type(truth_plant(robot, prefer="rigid-body")) is RobotPlant
    assert type(nominal_model(load("puma560"))) is PinocchioModel


def test_asking_for_an_implementation_a_robot_lacks_names_the_argument():
    with pytest.raises(ValueError, match="prefer: 'puma560' has no analytic implementation"):
        nominal_model(load("puma560"), prefer="analytic")
    with pytest.raises(ValueError, match="prefer: expected one of"):
        truth_plant(load("ericc_like"), prefer="fast")


def test_analytic_parameters_must_be_a_two_joint_arms():
    puma = load("puma560")
    fields = {name: getattr(puma, name) for name in ("name", "text", "format", "joints",
                                                    "actuation", "flange", "home", "q_limits")}
    with pytest.raises(ValueError, match="analytic must be None or, for a 2-joint robot"):
        Robot(**fields, analytic=ArmParameters.ericc_like())


@pytest.mark.parametrize("name", ["ericc_like", "siciliano"])
@pytest.mark.parametrize("truth", [None, Uncertainty(payload_mass=1.0, payload_time=0.0),
                                   Uncertainty(inertia_error=(0.1, -0.1)),
                                   Uncertainty(friction_error=(0.1, 0.2))],
                         ids=["nominal", "payload", "inertia", "friction"])
def test_the_analytic_plant_moves_as_mujoco_moves_the_description(name, truth):
    robot = load(name)
    analytic = _path(truth_plant(robot, truth, prefer="analytic"), robot)
    rigid = _path(truth_plant(robot, truth, prefer="rigid-body"), robot)
    assert np.abs(analytic - np.array(robot.home)).max() > 1e-2  # the arm moved
    assert np.abs(analytic - rigid).max() < TOLERANCE


def test_a_mass_error_scales_the_elbow_motor_too_on_the_rigid_body_plant():
    """The one difference (PAPER-NOTES 36): MuJoCo scales every body joint j moves, the elbow
    motor on link 2 included; the analytic plant scales the link masses m1, m2. The analytic arm
    whose motor mass is scaled as well moves as MuJoCo does."""
    robot = load("ericc_like")
    truth = Uncertainty(mass_error=(0.05, -0.05))
    rigid = _path(truth_plant(robot, truth, prefer="rigid-body"), robot)
    analytic = _path(truth_plant(robot, truth, prefer="analytic"), robot)
    assert np.abs(analytic - rigid).max() > 100 * TOLERANCE
    params = robot.analytic
    scaled = params.replace(elbow_motor_mass=params.elbow_motor_mass * 1.05)
    same = _path(AnalyticPlant(scaled, truth, dt=0.01, seed=0), robot)
    assert np.abs(same - rigid).max() < TOLERANCE
