"""Each condition of ``emran conditions`` changes the truth or the task as declared
(issue 24, part 1): the delayed plant applies u(k-1), the Stribeck friction by hand, the
registry's truths, the periodic task, the sampling time."""

import math

import numpy as np
import pytest

from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.robots.analytic import COULOMB_SMOOTHING, derivative, friction_torque
from emran.robots.dynamics import inertia_matrix
from emran.robots.lumped import lumped_parameters
from emran.study.closed_loop import make_plant
from emran.study.conditions import CONDITIONS, FAST_SINES, condition, periodic, truth_of
from emran.study.scenarios import paper_scenarios
from emran.trajectory import paper_reference, training_references

PARAMS = ArmParameters.ericc_like()
U_MAX = np.full(2, PARAMS.voltage_limit / PARAMS.amplifier_gain)
BASE = {name: sc.uncertainty for name, sc in paper_scenarios(PARAMS).items()}


def test_delayed_plant_applies_the_previous_command():
    commands = np.random.default_rng(0).uniform(-5, 5, (30, 2))
    delayed = AnalyticPlant(PARAMS, Uncertainty(actuator_delay=1), seed=0)
    direct = AnalyticPlant(PARAMS, Uncertainty(), seed=0)
    delayed.reset([0.1, -0.2])
    direct.reset([0.1, -0.2])
    previous = np.zeros(2)
    for u in commands:
        a, b = delayed.step(u), direct.step(previous)
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.qd, b.qd)
        # the controller's u(k) is the command it sent
        np.testing.assert_array_equal(delayed.applied_voltage, u)
        previous = u


def test_delay_restarts_with_reset():
    plant = AnalyticPlant(PARAMS, Uncertainty(actuator_delay=1), seed=0)
    plant.reset([0.0, 0.0])
    plant.step([10.0, 10.0])
    plant.reset([0.0, 0.0])
    free = AnalyticPlant(PARAMS, Uncertainty(), seed=0)
    free.reset([0.0, 0.0])
    np.testing.assert_array_equal(plant.step([3.0, 3.0]).qd, free.step([0.0, 0.0]).qd)


@pytest.mark.parametrize("bad", [-1, 0.5, True])
def test_actuator_delay_is_a_whole_number_of_samples(bad):
    with pytest.raises(ValueError, match="actuator_delay"):
        Uncertainty(actuator_delay=bad)


@pytest.mark.parametrize("qd", [0.0, 0.005, 0.02, 0.05, -0.02, 0.5])
def test_stribeck_friction_by_hand(qd):
    f_c, excess, v_s = 2.0, 3.0, 0.02
    hand = (f_c + excess * math.exp(-((qd / v_s) ** 2))) * math.tanh(qd / COULOMB_SMOOTHING)
    assert friction_torque(qd, f_c, excess, v_s, COULOMB_SMOOTHING) == pytest.approx(hand,
                                                                                     abs=1e-14)
    # no excess: the plant's Coulomb term as before
    assert friction_torque(qd, f_c, 0.0, v_s, COULOMB_SMOOTHING) == pytest.approx(
        f_c * math.tanh(qd / COULOMB_SMOOTHING), abs=1e-14)


def test_stribeck_term_enters_the_plant_as_a_joint_torque():
    theta = lumped_parameters(PARAMS.replace(amplifier_gain=1.0))
    x = np.array([0.2, -0.3, 0.02, -0.01, 0.0, 0.0])
    no_sines = (np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))
    coulomb, zeros = np.array([1.0, 0.5]), np.zeros(2)
    stribeck = np.array([[2.0, 1.0], [0.02, 0.02]])
    args = (theta, x, zeros, 0.0, *no_sines, coulomb)
    plain = derivative(*args, np.array([zeros, zeros + 0.1]), COULOMB_SMOOTHING, zeros, zeros)
    with_term = derivative(*args, stribeck, COULOMB_SMOOTHING, zeros, zeros)
    extra = np.array([stribeck[0, j] * math.exp(-((x[2 + j] / 0.02) ** 2))
                      * math.tanh(x[2 + j] / COULOMB_SMOOTHING) for j in range(2)])
    expected = np.linalg.solve(inertia_matrix(theta, x[:2]), -extra)
    np.testing.assert_allclose(with_term[2:4] - plain[2:4], expected, rtol=1e-9)


def test_mujoco_plants_refuse_a_stribeck_term():
    from emran.robots import MujocoPlant

    with pytest.raises(ValueError, match="Stribeck"):
        MujocoPlant(PARAMS.replace(rotor_coupling=False), Uncertainty(stribeck_friction=1.0))


def test_sector_bounds_see_the_stribeck_peak():
    model = NominalModel(PARAMS)
    ws = np.radians([[-30.0, 60.0], [-70.0, 70.0]])
    plain = model.bounds(ws[:, 0], ws[:, 1], [0.5, 0.5], Uncertainty(coulomb_friction=1.0),
                         dt=0.01)
    peak = model.bounds(ws[:, 0], ws[:, 1], [0.5, 0.5],
                        Uncertainty(coulomb_friction=1.0, stribeck_friction=1.0), dt=0.01)
    same = model.bounds(ws[:, 0], ws[:, 1], [0.5, 0.5], Uncertainty(coulomb_friction=2.0),
                        dt=0.01)
    assert peak.rho_f > plain.rho_f
    assert peak.rho_f == pytest.approx(same.rho_f)


EXPECTED = {
    "nominal": {},
    "payload": {"payload_mass": 2.0},
    "disturbance": {"disturbance_frequency": (0.1, 0.5)},
    "fast_disturbance": {"disturbance_frequency": (1.0, 3.0, 10.0)},
    "noise_x4": {"noise": 4.0},
    "noise_x10": {"noise": 10.0},
    "coarse_encoder": {"position_step": 4.0},
    "dt_0.02": {"dt": 0.02},
    "dt_0.05": {"dt": 0.05},
    "actuator_delay": {"actuator_delay": 1},
    "coulomb_x5": {"coulomb": 5.0},
    "coulomb_x15": {"coulomb": 15.0},
    "stribeck": {"coulomb": 5.0, "stribeck": 5.0},
    "periodic": {"period": 24.0},
}


def test_the_registry_is_the_declared_one():
    assert list(CONDITIONS) == list(EXPECTED)
    with pytest.raises(ValueError, match="condition"):
        condition("nope")


@pytest.mark.parametrize("name", list(EXPECTED))
def test_each_condition_changes_the_truth_as_declared(name):
    cond = CONDITIONS[name]
    base = BASE[cond.scenario]
    truth = truth_of(cond, base, U_MAX)
    want = EXPECTED[name]
    np.testing.assert_allclose(truth.velocity_noise,
                               want.get("noise", 1.0) * np.array(base.velocity_noise))
    np.testing.assert_allclose(truth.position_noise,
                               want.get("noise", 1.0) * np.array(base.position_noise))
    np.testing.assert_allclose(truth.position_resolution,
                               want.get("position_step", 1.0) * np.array(
                                   base.position_resolution))
    np.testing.assert_allclose(truth.velocity_resolution, base.velocity_resolution)
    coulomb = want.get("coulomb", 1.0) * np.array(base.coulomb_friction)
    np.testing.assert_allclose(truth.coulomb_friction, coulomb)
    np.testing.assert_allclose(truth.stribeck_friction,
                               want.get("stribeck", 0.0) * np.array(base.coulomb_friction))
    assert truth.actuator_delay == want.get("actuator_delay", 0)
    assert truth.payload_mass == want.get("payload_mass", 0.0)
    assert cond.dt == want.get("dt", 0.01)
    assert cond.period == want.get("period")
    if "disturbance_frequency" in want:
        assert truth.disturbance_frequency == want["disturbance_frequency"]
    else:
        assert not truth.has_disturbance
    # the parameter errors and the armature stay the scenario's
    assert truth.mass_error == base.mass_error
    assert truth.armature_inductance == base.armature_inductance


def test_fast_disturbance_amplitudes_are_fractions_of_u_max():
    truth = truth_of(CONDITIONS["fast_disturbance"], BASE["no_payload"], U_MAX)
    amp = np.array(truth.disturbance_amplitude)
    np.testing.assert_allclose(amp, np.array([f for _, f in FAST_SINES])[:, None] * U_MAX)


def test_the_plant_samples_at_the_conditions_dt():
    plant = make_plant("analytic", PARAMS, BASE["no_payload"], 0, dt=0.05)
    plant.reset([0.0, 0.0])
    plant.step([0.0, 0.0])
    assert plant.time == pytest.approx(0.05)
    assert make_plant("analytic", PARAMS, BASE["no_payload"], 0).dt == 0.01


@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_periodic_task_repeats_one_cycle(dt):
    base = paper_reference(dt, 30.0)
    task = periodic(base, 24.0, 72.0)
    m = int(round(24.0 / dt))
    assert task.n_samples == 3 * m
    np.testing.assert_array_equal(task.q[:m], task.q[m:2 * m])
    np.testing.assert_array_equal(task.q[:m], task.q[2 * m:])
    # the first half follows the base reference; each cycle ends at rest at the start
    half = m // 2
    np.testing.assert_allclose(task.q[:half], base.q[:half])
    np.testing.assert_allclose(task.q[m - 1], base.q[0], atol=1e-12)
    assert not task.qd[m - 1].any()
    np.testing.assert_array_equal(task.q_ahead, task.q[:2])


def test_periodic_training_references_stay_continuous():
    for ref in training_references(100, n=3, dt=0.01, duration=30.0):
        task = periodic(ref, 24.0, 50.0)
        steps = np.abs(np.diff(task.q, axis=0)).max()
        assert steps <= 0.01 * max(np.abs(task.qd).max(), 1e-9) + 1e-9
