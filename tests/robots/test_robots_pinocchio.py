"""The Pinocchio nominal model: against the 2-link analytic model, and its own structure."""

import math

import numpy as np
import pytest

from emran.robots import (
    ArmParameters,
    NominalModel,
    PinocchioModel,
    Robot,
    TorqueActuation,
    VoltageActuation,
    load,
)
from emran.robots import puma560 as P
from emran.robots.builtin import from_arm_parameters

RNG = np.random.default_rng(20261215)


def _relative(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("name", ["ericc_like", "siciliano"])
def test_pinocchio_matches_the_analytic_two_link_model(name):
    params = getattr(ArmParameters, name)()
    pin_model, analytic = PinocchioModel(load(name)), NominalModel(params)
    q, qd = RNG.uniform(-3, 3, (25, 2)), RNG.uniform(-2, 2, (25, 2))
    for method, args in (("inertia", (q,)), ("coriolis", (q, qd)), ("gravity", (q,)),
                         ("friction", (qd,)), ("f", (q, qd)), ("g", (q,))):
        assert _relative(getattr(pin_model, method)(*args), getattr(analytic, method)(*args)) \
            < 1e-9, method


def test_a_changed_two_link_arm_still_matches():
    # the URDF is generated from the parameters, so any set of them must agree (not one tuned pair)
    params = ArmParameters.ericc_like().replace(link_masses=(3.1, 0.7), com_distances=(0.2, 0.05),
                                                elbow_motor_mass=1.3, gear_ratios=(80.0, 40.0),
                                                gravity=9.81)
    pin_model = PinocchioModel(from_arm_parameters(params, "changed", ""))
    q, qd = RNG.uniform(-3, 3, (10, 2)), RNG.uniform(-2, 2, (10, 2))
    assert _relative(pin_model.f(q, qd), NominalModel(params).f(q, qd)) < 1e-9
    assert _relative(pin_model.g(q), NominalModel(params).g(q)) < 1e-9


@pytest.mark.parametrize("name", ["puma560", "panda", "ur5"])
def test_structure_of_the_rigid_body_model(name):
    model = PinocchioModel(load(name))
    n = model.n_joints
    q = np.array(load(name).home) + RNG.uniform(-0.3, 0.3, n)
    qd = RNG.uniform(-1, 1, n)
    b = model.inertia(q)
    assert np.allclose(b, b.T) and np.linalg.eigvalsh(b).min() > 0
    # dB/dt - 2C is skew-symmetric (C from the Christoffel symbols)
    h = 1e-6
    b_dot = (model.inertia(q + h * qd) - model.inertia(q - h * qd)) / (2 * h)
    skew = b_dot - 2 * model.coriolis(q, qd)
    assert np.abs(skew + skew.T).max() < 1e-6 * np.abs(b_dot).max() + 1e-9
    # (24): qdd = f + g u  <=>  B qdd + C qd + F qd + G = diag(gain) u
    u = RNG.uniform(-1, 1, n) * model.input_limit
    f, g = model.f_and_g(q, qd)
    # the compiled one-state path against the broadcasting one
    assert np.allclose(f, model.f(q, qd), rtol=1e-12, atol=1e-12 * np.abs(f).max())
    assert np.allclose(g, model.g(q), rtol=1e-12, atol=1e-12 * np.abs(g).max())
    qdd = f + g @ u
    lhs = b @ qdd + model.coriolis(q, qd) @ qd + model.friction(qd) + model.gravity(q)
    assert np.allclose(lhs, model.input_gain * u, rtol=1e-9, atol=1e-9 * np.abs(lhs).max())


def test_gravity_is_the_gradient_of_the_potential_energy():
    # an independent check of G: the potential energy of the bodies from their placements
    import pinocchio as pin

    model = PinocchioModel(load("puma560"))
    q = np.array(P.QS) + 0.1

    def potential(x):
        return pin.computePotentialEnergy(model.model, model.data, x)

    h = 1e-6
    grad = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.allclose(model.gravity(q), grad, atol=1e-5)


def test_voltage_actuation_terms_follow_23_24():
    act = VoltageActuation(2, gear_ratios=(10.0, 20.0), rotor_inertias=1e-3,
                           torque_constants=0.5, back_emf_constants=0.4,
                           armature_resistances=2.0, voltage_limits=10.0,
                           viscous_friction=1e-3, amplifier_gains=3.0)
    # by hand: k_r k_a k_t / R_a = 10 * 3 * 0.5 / 2 = 7.5; k_r^2 k_t k_v / R_a = 100 * 0.1 = 10
    assert act.input_gain == (7.5, 15.0)
    assert act.back_emf_damping == pytest.approx((10.0, 40.0))
    assert act.armature == pytest.approx((0.1, 0.4))
    assert act.viscous_damping == pytest.approx((0.1, 0.4))


def test_puma560_amplifier_meets_both_rules_one_of_them_exactly():
    robot = load("puma560")
    act = robot.actuation
    model = PinocchioModel(robot)
    holding = abs(model.gravity(np.array(P.QS))[1])
    share = holding / (act.input_gain[1] * act.voltage_limits[1])
    # no-load speed: input_gain U_M / back-EMF damping = k_a U_M / (k_r k_v)
    no_load = np.array(act.input_gain) * np.array(act.voltage_limits) / np.array(
        act.back_emf_damping)
    speed_ratio = no_load.min() / P.REFERENCE_SPEED
    assert share <= P.HOLDING_SHARE + 1e-12 and speed_ratio >= P.SPEED_FACTOR - 1e-12
    assert share == pytest.approx(P.HOLDING_SHARE) or speed_ratio == pytest.approx(
        P.SPEED_FACTOR)
    # the published reflected rotor inertias G^2 J_m at joints 1, 2 (PUMA560.md: 0.78, 2.32)
    assert robot.actuation.armature[:2] == pytest.approx((0.784, 2.325), abs=2e-3)


def test_f_and_g_rejects_bad_states_naming_them():
    model = PinocchioModel(load("ur5"))
    with pytest.raises(ValueError, match="q and qd must have shape"):
        model.f_and_g(np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError, match="qd must be finite"):
        model.f_and_g(np.zeros(6), np.full(6, np.nan))


def test_robot_from_mjcf_agrees_with_the_same_arm_from_urdf():
    # one pendulum link described twice: hinge about y, 1 kg at 0.5 m, 0.1 kg m^2 about its COM
    mjcf = """<mujoco model="pendulum"><worldbody><body name="a"><joint name="j1" axis="0 1 0"/>
      <inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body></worldbody></mujoco>"""
    urdf = """<robot name="pendulum"><link name="base"/><link name="a"><inertial>
      <origin xyz="0.5 0 0"/><mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
      <axis xyz="0 1 0"/></joint></robot>"""
    act = TorqueActuation(1, torque_limits=10.0, viscous_friction=0.2)
    a = PinocchioModel(Robot.from_mjcf(mjcf, act))
    b = PinocchioModel(Robot.from_urdf(urdf, act))
    q, qd = np.array([0.3]), np.array([0.7])
    # by hand: B = 0.1 + 1 * 0.5^2; a turn q about +y takes +x towards -z, so the potential is
    # -m g l sin q and G = dV/dq = -m g l cos q
    assert a.inertia(q)[0, 0] == pytest.approx(0.35)
    assert a.gravity(q)[0] == pytest.approx(-9.81 * 0.5 * math.cos(0.3), rel=1e-3)
    assert np.allclose(a.f(q, qd), b.f(q, qd), rtol=1e-12)


def test_robot_validates_its_arguments():
    with pytest.raises(ValueError, match="actuation must have 6 joints"):
        Robot.from_urdf(P.puma560_urdf(), TorqueActuation(5, torque_limits=1.0))
    with pytest.raises(ValueError, match="joints must be revolute"):
        Robot.from_urdf(P.puma560_urdf(), TorqueActuation(1, torque_limits=1.0),
                        joints=["flange_joint"])
    with pytest.raises(ValueError, match="flange must name a link"):
        Robot.from_urdf(P.puma560_urdf(), TorqueActuation(6, torque_limits=1.0), flange="hand")
    with pytest.raises(ValueError, match="torque_limits must be > 0"):
        TorqueActuation(2, torque_limits=(1.0, 0.0))
    with pytest.raises(ValueError, match="path must name an existing file"):
        Robot.from_urdf("no/such/file.urdf", TorqueActuation(1, torque_limits=1.0))
