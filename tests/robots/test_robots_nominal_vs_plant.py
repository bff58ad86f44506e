"""Nominal model (Pinocchio) against truth plant (MuJoCo), two code bases, for every built-in arm.

Tolerance and its reason: with no uncertainty both integrate the same rigid-body equations, MuJoCo
by RK4 at 1 ms under a zero-order hold, the nominal model here by scipy's adaptive RK45 at
rtol 1e-10. RK4's local error is O(h^5 |x^(5)|): over the short horizons below the two agree to
1e-11..1e-9 rad at 1 ms (at the plant's default 2 ms, 3e-8 on the ERICC-like arm, whose
mechanical time constants of 11-23 ms are the closest to the step, so the test uses 1 ms); the
tolerance 1e-7 rad leaves a factor of 100 for the integrators and is still far below what any
modelling difference gives (a 1 % mass error moves the end points by more than 1e-5 rad, which
the second test checks). The horizons are short enough that no joint reaches a MuJoCo joint limit
(Pinocchio has none) and the torque arms, held near their gravity torque, do not fall far.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from emran.robots import BUILT_IN_ROBOTS, PinocchioModel, RobotPlant, Uncertainty, load
from emran.robots.pinocchio_model import perturbed_model

TOLERANCE = 1e-7
HORIZON = 0.3
DT = 0.01
TIMESTEP = 0.001


def _command(robot, model):
    """A constant command that moves every joint: 20 % of the limit with alternating signs for a
    voltage arm; the gravity torque at home plus 2 % of the limit for a torque arm."""
    n = robot.n_joints
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    limit = np.array(robot.actuation.input_limit)
    if robot.kind == "voltage":
        return 0.2 * signs * limit
    return model.gravity(np.array(robot.home)) + 0.02 * signs * limit


def _nominal_path(model, q0, u, horizon):
    n = q0.size

    def rhs(_, x):
        f, g = model.f_and_g(x[:n], x[n:])
        return np.concatenate((x[n:], f + g @ u))

    times = DT * np.arange(1, round(horizon / DT) + 1)
    sol = solve_ivp(rhs, (0.0, horizon), np.concatenate((q0, np.zeros(n))), rtol=1e-10,
                    atol=1e-12, t_eval=times)
    return sol.y[:n].T


def _plant_path(plant, q0, u, horizon):
    plant.reset(q0)
    return np.array([(plant.step(u), plant.state[0])[1] for _ in range(round(horizon / DT))])


@pytest.mark.parametrize("name", BUILT_IN_ROBOTS)
def test_open_loop_trajectories_agree_without_uncertainty(name):
    robot = load(name)
    model = PinocchioModel(robot)
    q0, u = np.array(robot.home), _command(robot, model)
    truth = _plant_path(RobotPlant(robot, dt=DT, timestep=TIMESTEP), q0, u, HORIZON)
    nominal = _nominal_path(model, q0, u, HORIZON)
    assert np.abs(truth - q0).max() > 1e-3  # the arm moved
    assert np.abs(truth - nominal).max() < TOLERANCE


@pytest.mark.parametrize("name", ["puma560", "panda"])
def test_payload_and_mass_errors_reach_the_plant_as_the_nominal_side_models_them(name):
    # each error alone changes the motion by far more than the tolerance, and the plant's motion is
    # the one Pinocchio predicts with the same errors (flange payload, per-link mass and inertia)
    robot = load(name)
    n = robot.n_joints
    model = PinocchioModel(robot)
    q0, u = np.array(robot.home), _command(robot, model)
    nominal = _nominal_path(model, q0, u, HORIZON)
    truth = Uncertainty(n_joints=n, payload_mass=1.5, mass_error=0.05 * np.sin(np.arange(n)),
                        inertia_error=0.1 * np.cos(np.arange(n)))
    plant = _plant_path(RobotPlant(robot, truth, dt=DT, timestep=TIMESTEP), q0, u, HORIZON)
    assert np.abs(plant - nominal).max() > 100 * TOLERANCE

    class Perturbed(PinocchioModel):
        def __init__(self):
            super().__init__(robot)
            self.model = perturbed_model(self.model, robot, truth, payload_on=True)
            self.data = self.model.createData()

    expected = _nominal_path(Perturbed(), q0, u, HORIZON)
    if name == "puma560":
        # one body per joint: the same perturbed arm
        assert np.abs(plant - expected).max() < TOLERANCE
    else:
        # the Panda's link 7 carries the hand and fingers: MuJoCo scales each body's inertia,
        # Pinocchio the composite's (see perturbed_model), a small second-order difference
        assert np.abs(plant - expected).max() < 0.05 * np.abs(plant - nominal).max()


def test_voltage_plant_with_inductance_tends_to_the_quasi_static_motor():
    # L_a / R_a = 0.1 ms against a 10 ms sample: the current follows the voltage almost at once
    robot = load("puma560")
    model = PinocchioModel(robot)
    q0, u = np.array(robot.home), _command(robot, model)
    inductance = 1e-4 * np.array(robot.actuation.armature_resistances)
    truth = Uncertainty(n_joints=6, armature_inductance=inductance)
    plant = RobotPlant(robot, truth, dt=DT, timestep=1e-4)
    path = _plant_path(plant, q0, u, HORIZON)
    nominal = _nominal_path(model, q0, u, HORIZON)
    assert plant.model.na == 6
    assert 0.0 < np.abs(path - nominal).max() < 0.02 * np.abs(nominal - q0).max()


def test_plant_clips_the_command_adds_the_disturbance_and_reads_through_the_sensors():
    robot = load("ur5")
    truth = Uncertainty(n_joints=6, position_resolution=1e-3, disturbance_amplitude=2.0,
                        disturbance_frequency=0.0, disturbance_phase=np.pi / 2)
    plant = RobotPlant(robot, truth, dt=DT, seed=3)
    reading = plant.reset(robot.home)
    assert np.allclose(reading.q / 1e-3, np.round(reading.q / 1e-3))
    plant.step(np.full(6, 1e4))
    assert np.array_equal(plant.applied_voltage, np.array(robot.actuation.torque_limits))
    # the constant 2 N m disturbance (sin(pi/2)) is in the actuator's control
    assert np.allclose(plant.data.ctrl, np.array(robot.actuation.torque_limits) + 2.0)
    with pytest.raises(ValueError, match=r"u must have shape \(6,\)"):
        plant.step(np.zeros(5))
    with pytest.raises(ValueError, match="uncertainty must be an Uncertainty with n_joints=6"):
        RobotPlant(robot, Uncertainty())
