"""AnalyticPlant and MujocoPlant: energy, the motor, saturation, the cross-check, the truth."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.robots import (
    AnalyticPlant,
    ArmParameters,
    Measurement,
    MujocoPlant,
    NominalModel,
    Uncertainty,
)
from emran.robots import lumped as L
from emran.robots.analytic import integrate
from emran.robots.lumped import lumped_parameters

PLANTS = [AnalyticPlant, MujocoPlant]
NO_SINES = (np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))


def energy(params, q, qd, theta=None):
    """Kinetic plus potential energy of the arm (J)."""
    model = NominalModel(params)
    if theta is not None:
        model.theta = theta
    return 0.5 * qd @ model.inertia(q) @ qd + model.potential_energy(q)


def voltage_sequence(n, limit, seed):
    """Random piecewise-constant voltages (changing every 0.2 s) within +-0.8 U_M."""
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-0.8 * limit, 0.8 * limit, (n // 20 + 1, 2)), 20, axis=0)[:n]


@pytest.mark.parametrize("params", [ArmParameters.ericc_like(), ArmParameters.siciliano()])
def test_torque_mode_conserves_energy(params):
    """Back-EMF and friction off, no input: RK4 (h = 1 ms) keeps the energy within 1e-7 relative
    over 10 s of a large swing."""
    theta = lumped_parameters(params)
    theta[L.VISCOUS] = theta[L.EMF] = 0.0
    x = np.array([0.3, 1.0, 0.0, 0.0, 0.0, 0.0])
    zeros = np.zeros(2)
    e0 = energy(params, x[:2], x[2:4], theta)
    swing = e0 - energy(params, np.array([-math.pi / 2, 0.0]), zeros, theta)
    drift = top_speed = 0.0
    for k in range(1000):
        x = integrate(theta, x, zeros, k * 0.01, 0.001, 10, *NO_SINES, zeros,
                      np.array([zeros, 0.1 + zeros]), 0.005, zeros, zeros)
        drift = max(drift, abs(energy(params, x[:2], x[2:4], theta) - e0))
        top_speed = max(top_speed, np.abs(x[2:4]).max())
    assert top_speed > 1.0  # it really swings
    assert drift < 1e-7 * swing


@pytest.mark.parametrize("plant_class", PLANTS)
def test_back_emf_and_friction_dissipate_energy(plant_class):
    params = ArmParameters.ericc_like()
    plant = plant_class(params)
    plant.reset([0.3, 1.0])
    energies = [energy(params, *plant.state)]
    for _ in range(300):
        plant.step([0.0, 0.0])
        energies.append(energy(params, *plant.state))
    assert np.all(np.diff(energies) <= 1e-12)
    assert energies[-1] < energies[0] - 0.1 * abs(energies[0])


@pytest.mark.parametrize("joint", [0, 1])
def test_motor_steady_state_speed(joint):
    """Gravity off, the other joint locked, constant commanded voltage v (A v at the motor, A the
    amplifier gain): qd = (k_r k_t / R_a) A v / (k_r^2 (F_m + k_t k_v / R_a)), about
    A v / (k_r k_v) for small F_m."""
    params = ArmParameters.ericc_like().replace(gravity=0.0)
    locked = [True, True]
    locked[joint] = False
    plant = AnalyticPlant(params, locked=locked)
    plant.reset([0.0, 0.0])
    v = np.zeros(2)
    v[joint] = 3.0
    for _ in range(300):
        m = plant.step(v)
    kr, kt, kv = (
        params.gear_ratios[joint],
        params.torque_constants[joint],
        params.back_emf_constants[joint],
    )
    ra, fm = params.armature_resistances[joint], params.motor_friction[joint]
    expected = (kr * kt / ra) * params.amplifier_gain * 3.0 / (kr**2 * (fm + kt * kv / ra))
    assert m.qd[joint] == pytest.approx(expected, rel=1e-9)
    assert m.qd[1 - joint] == 0.0


def cross_check(params, uncertainty=None, seconds=5.0, **mujoco_options):
    """Largest |q_analytic - q_mujoco| (rad) and |qd difference| (rad/s) over an open-loop run."""
    analytic = AnalyticPlant(params, uncertainty)
    mujoco = MujocoPlant(params, uncertainty, **mujoco_options)
    q0, qd0 = np.array([0.2, -0.4]), np.array([0.1, -0.2])
    analytic.reset(q0, qd0)
    mujoco.reset(q0, qd0)
    n = round(seconds / analytic.dt)
    dq = dqd = 0.0
    moved = 0.0
    for u in voltage_sequence(n, params.voltage_limit, seed=7):
        a, m = analytic.step(u), mujoco.step(u)
        dq = max(dq, np.abs(a.q - m.q).max())
        dqd = max(dqd, np.abs(a.qd - m.qd).max())
        moved = max(moved, np.abs(a.q - q0).max())
    assert moved > 0.3  # the run explores the workspace
    return dq, dqd


@pytest.mark.parametrize("params", [ArmParameters.ericc_like(), ArmParameters.siciliano()])
def test_cross_check_identical_parameters_no_extras(params):
    """Same open-loop voltages for 5 s: trajectories agree to 1e-6 rad, 1e-5 rad/s, with MuJoCo's
    RK4 at half the analytic plant's substep (so the agreement is not by construction)."""
    dq, dqd = cross_check(params, timestep=0.0005)
    assert dq < 1e-6 and dqd < 1e-5


def test_cross_check_with_payload_errors_and_unequal_motor_constants():
    """The truth's changes (payload picked up at 2 s, mass/inertia/friction errors) and k_t != k_v
    (MuJoCo's single motor constant plus a voltage scale) agree as well."""
    params = ArmParameters.ericc_like().replace(back_emf_constants=(0.025, 0.035))
    unc = Uncertainty(
        payload_mass=2.0,
        payload_time=2.0,
        mass_error=(0.1, -0.05),
        inertia_error=0.2,
        friction_error=0.5,
    )
    dq, dqd = cross_check(params, unc, timestep=0.0005)
    assert dq < 1e-6 and dqd < 1e-5


@pytest.mark.parametrize(
    "uncertainty, tol_q, tol_qd",
    [
        # MuJoCo holds d(t) over each of its 0.5 ms steps, the analytic plant does not
        (Uncertainty(disturbance_amplitude=(1.0, 0.5), disturbance_frequency=0.5), 2e-4, 1e-3),
        # MuJoCo integrates the current exactly over its step and uses the end value (actearly)
        (Uncertainty(armature_inductance=0.47e-3), 1e-3, 3e-2),
        # MuJoCo's frictionloss is a soft constraint (stiction), the analytic plant uses tanh
        (Uncertainty(coulomb_friction=(0.2, 0.1)), 1e-3, 3e-2),
    ],
)
def test_cross_check_extras_each_engine_models_its_own_way(uncertainty, tol_q, tol_qd):
    dq, dqd = cross_check(ArmParameters.ericc_like(), uncertainty, timestep=0.0005)
    assert dq < tol_q and dqd < tol_qd


@settings(deadline=None, max_examples=25)
@given(u=st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=2))
def test_applied_voltage_is_the_saturated_command(u):
    plant = AnalyticPlant(ArmParameters.ericc_like())
    plant.reset([0.0, 0.0])
    plant.step(u)
    np.testing.assert_array_equal(plant.applied_voltage, np.clip(u, -10.0, 10.0))


@pytest.mark.parametrize("plant_class", PLANTS)
def test_saturation_and_measurement_shapes(plant_class):
    params = ArmParameters.ericc_like()
    big, clipped = plant_class(params), plant_class(params)
    big.reset([0.0, 0.5])
    clipped.reset([0.0, 0.5])
    for _ in range(20):
        m = big.step([100.0, -100.0])
        clipped.step([10.0, -10.0])
    assert isinstance(m, Measurement) and m.q.shape == (2,) and m.qd.shape == (2,)
    np.testing.assert_array_equal(big.applied_voltage, [10.0, -10.0])
    np.testing.assert_array_equal(big.state[0], clipped.state[0])
    q, qd = big.state
    assert q.shape == qd.shape == (2,) and big.time == pytest.approx(0.2)


@pytest.mark.parametrize("plant_class", PLANTS)
def test_bad_input_raises_before_any_change(plant_class):
    plant = plant_class(ArmParameters.ericc_like())
    plant.reset([0.1, 0.2])
    before = plant.state
    for bad in ([1.0], [np.nan, 0.0], [[1.0, 2.0]], "ab"):
        with pytest.raises(ValueError, match="^u must"):
            plant.step(bad)
    with pytest.raises(ValueError, match="^q must"):
        plant.reset([0.0, np.inf])
    np.testing.assert_array_equal(plant.state[0], before[0])
    assert plant.time == 0.0
    with pytest.raises(ValueError, match="dt"):
        plant_class(ArmParameters.ericc_like(), dt=0.0)


def test_mujoco_refuses_the_rotor_coupling():
    with pytest.raises(ValueError, match="rotor_coupling"):
        MujocoPlant(ArmParameters.siciliano().replace(rotor_coupling=True))


def run(plant, n=100):
    plant.reset([0.2, -0.3])
    for u in voltage_sequence(n, 10.0, seed=3):
        plant.step(0.3 * u)
    return plant.state


@pytest.mark.parametrize(
    "uncertainty",
    [
        Uncertainty(payload_mass=2.0),
        Uncertainty(mass_error=0.1),
        Uncertainty(inertia_error=0.3),
        Uncertainty(friction_error=1.0),
        Uncertainty(coulomb_friction=0.3),
        Uncertainty(disturbance_amplitude=1.0, disturbance_frequency=1.0),
        Uncertainty(armature_inductance=5e-3),
    ],
)
def test_uncertainty_changes_the_truth_not_the_nominal_model(uncertainty):
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    q, qd = np.array([0.2, -0.3]), np.array([0.1, 0.2])
    f0, g0 = model.f(q, qd), model.g(q)
    nominal_q = run(AnalyticPlant(params))[0]
    true_q = run(AnalyticPlant(params, uncertainty))[0]
    assert np.abs(true_q - nominal_q).max() > 1e-4
    np.testing.assert_array_equal(model.f(q, qd), f0)
    np.testing.assert_array_equal(model.g(q), g0)
    assert params == ArmParameters.ericc_like()


@pytest.mark.parametrize("plant_class", PLANTS)
def test_payload_is_picked_up_at_its_time(plant_class):
    params = ArmParameters.ericc_like()
    late = plant_class(params, Uncertainty(payload_mass=2.0, payload_time=0.5))
    never = plant_class(params)
    late.reset([0.0, 0.0])
    never.reset([0.0, 0.0])
    for k in range(100):
        a, b = late.step([1.0, 0.5]), never.step([1.0, 0.5])
        if k < 50:
            np.testing.assert_array_equal(a.q, b.q)
    assert np.abs(a.q - b.q).max() > 1e-3


@pytest.mark.parametrize("plant_class", PLANTS)
def test_clean_sensors_read_the_true_state(plant_class):
    plant = plant_class(ArmParameters.ericc_like(), seed=0)
    plant.reset([0.1, 0.2])
    for _ in range(10):
        m = plant.step([2.0, -1.0])
        q, qd = plant.state
        np.testing.assert_array_equal(m.q, q)
        np.testing.assert_array_equal(m.qd, qd)
    q[0] = 99.0  # state is a copy
    assert plant.state[0][0] != 99.0


def test_same_seed_same_noise():
    unc = Uncertainty(position_noise=1e-3, velocity_noise=1e-2)
    a = AnalyticPlant(ArmParameters.ericc_like(), unc, seed=11)
    b = AnalyticPlant(ArmParameters.ericc_like(), unc, seed=11)
    a.reset([0.0, 0.0])
    b.reset([0.0, 0.0])
    np.testing.assert_array_equal(a.step([1.0, 1.0]).qd, b.step([1.0, 1.0]).qd)
