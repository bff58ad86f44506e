"""The controllers a user would pick instead of ours: computed-torque PD, boundary-layer SMC."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.control import BoundaryLayerSMC, ComputedTorqueController
from stand_ins import IdentityModel

DT = 0.01


class CoupledModel:
    """A state-dependent model with a full g, so that solving with g is really exercised."""

    n_joints = 2

    def f(self, q, qd):
        return np.array([-2.0 * qd[0] + np.sin(q[0]), -3.0 * qd[1] + 0.5 * q[0] * qd[1]])

    def g(self, q):
        return np.array([[8.0 + np.cos(q[1]), 1.5], [1.5, 12.0]])


def euler_acceleration(model, q, qd, u):
    """What the model does with u: qdd = f + g u (the true arm when the model is exact)."""
    return model.f(q, qd) + model.g(q) @ u


def windows(q0, qd0, qdd):
    """(3, 2) reference windows starting at (q0, qd0) with acceleration qdd held over samples."""
    qd_ref = np.array([qd0, qd0 + DT * qdd, qd0 + 2 * DT * qdd])
    q_ref = np.array([q0, q0 + DT * qd0, q0 + 2 * DT * qd0 + DT * DT * qdd])
    return q_ref, qd_ref


state = st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8).map(np.array)


@settings(deadline=None, max_examples=40)
@given(state)
def test_computed_torque_gives_the_desired_acceleration(x):
    """On the exact model, f + g u equals qdd_ref + Kd edot + Kp e (saturation inactive)."""
    model = CoupledModel()
    kp, kd = np.array([30.0, 50.0]), np.array([9.0, 11.0])
    ct = ComputedTorqueController(model, DT, voltage_limit=1e6, kp=kp, kd=kd)
    q, qd, q0, qd0 = x[:2], x[2:4], x[4:6], x[6:8]
    qdd_ref = np.array([0.7, -0.4])
    q_ref, qd_ref = windows(q0, qd0, qdd_ref)
    u = ct.step(q, qd, q_ref, qd_ref)
    expected = qdd_ref + kd * (qd0 - qd) + kp * (q0 - q)
    np.testing.assert_allclose(euler_acceleration(model, q, qd, u), expected, atol=1e-10)
    assert not ct.last.saturated


def test_computed_torque_at_zero_error_follows_the_reference_acceleration():
    """Hand-checked: f = 0, g = diag(10, 20), on the reference, u = g^-1 qdd_ref."""

    class Diagonal:
        n_joints = 2

        def f(self, q, qd):
            return np.zeros(2)

        def g(self, q):
            return np.diag([10.0, 20.0])

    ct = ComputedTorqueController.from_bandwidth(Diagonal(), DT, 10.0, bandwidth=7.0)
    q_ref, qd_ref = windows(np.array([0.2, 0.1]), np.array([0.3, -0.1]), np.array([2.0, -4.0]))
    u = ct.step(q_ref[0], qd_ref[0], q_ref, qd_ref)
    np.testing.assert_allclose(u, [0.2, -0.2])
    np.testing.assert_allclose(ct.kp, 49.0)
    np.testing.assert_allclose(ct.kd, 14.0)


def test_computed_torque_closed_loop_on_the_exact_model_converges():
    """Euler-integrated exact model, fixed target: the error decays (nominal poles at -omega)."""
    model = CoupledModel()
    ct = ComputedTorqueController.from_bandwidth(model, DT, 1e6, bandwidth=5.0)
    q, qd = np.array([0.3, -0.2]), np.zeros(2)
    q_ref, qd_ref = np.zeros((3, 2)), np.zeros((3, 2))
    for _ in range(400):
        u = ct.step(q, qd, q_ref, qd_ref)
        qdd = euler_acceleration(model, q, qd, u)
        q, qd = q + DT * qd, qd + DT * qdd
    assert np.abs(q).max() < 1e-3


@settings(deadline=None, max_examples=40)
@given(st.floats(-3.0, 3.0), st.floats(0.05, 2.0), st.floats(0.1, 20.0))
def test_boundary_layer_is_linear_inside_and_saturates_outside(s, phi, gain):
    """K sat(s / phi): K s / phi for |s| <= phi, K sign(s) beyond; f = 0, g = I, on the
    reference velocity, so that qdd_desired = Lambda_c edot + K sat(s/phi) = K sat(s/phi)."""

    lambda_c = 4.0
    smc = BoundaryLayerSMC(IdentityModel(1), DT, 1e6, lambda_c=lambda_c, gain=gain,
                           boundary_layer=phi)
    q = np.array([-s / lambda_c])  # e = s / lambda_c, edot = 0
    u = smc.step(q, np.zeros(1), np.zeros((3, 1)), np.zeros((3, 1)))
    expected = gain * s / phi if abs(s) <= phi else gain * np.sign(s)
    np.testing.assert_allclose(u, [expected], rtol=1e-12, atol=1e-12)
    assert bool(smc.last.inside_layer[0]) == (abs(s) <= phi)
    np.testing.assert_allclose(smc.last.s, [s], atol=1e-12)


@settings(deadline=None, max_examples=30)
@given(state)
def test_boundary_layer_gives_its_desired_acceleration_on_the_exact_model(x):
    model = CoupledModel()
    lambda_c, gain, phi = np.array([3.0, 6.0]), np.array([2.0, 5.0]), np.array([0.2, 0.4])
    smc = BoundaryLayerSMC(model, DT, 1e6, lambda_c=lambda_c, gain=gain, boundary_layer=phi)
    q, qd, q0, qd0 = x[:2], x[2:4], x[4:6], x[6:8]
    qdd_ref = np.array([-0.3, 0.9])
    q_ref, qd_ref = windows(q0, qd0, qdd_ref)
    u = smc.step(q, qd, q_ref, qd_ref)
    e, edot = q0 - q, qd0 - qd
    s = edot + lambda_c * e
    expected = qdd_ref + lambda_c * edot + gain * np.clip(s / phi, -1.0, 1.0)
    np.testing.assert_allclose(euler_acceleration(model, q, qd, u), expected, atol=1e-10)


def test_boundary_layer_from_bounds_sets_the_gain_to_the_uncertainty_bound():
    from types import SimpleNamespace

    bounds = SimpleNamespace(rho_f=3.0, rho_g=0.25, voltage_limit=10.0)
    smc = BoundaryLayerSMC.from_bounds(CoupledModel(), bounds, DT, lambda_c=5.0,
                                       boundary_layer=0.1)
    np.testing.assert_allclose(smc.gain, 3.0 + 0.25 * np.sqrt(2.0) * 10.0)
    np.testing.assert_allclose(smc.voltage_limit, 10.0)
    with pytest.raises(ValueError, match="rho_f"):
        BoundaryLayerSMC.from_bounds(CoupledModel(), SimpleNamespace(rho_g=0.0), DT, 5.0, 0.1)


@pytest.mark.parametrize("make", [
    lambda m: ComputedTorqueController(m, DT, voltage_limit=(2.0, 3.0), kp=1e4, kd=0.0),
    lambda m: BoundaryLayerSMC(m, DT, voltage_limit=(2.0, 3.0), lambda_c=50.0, gain=1e4,
                               boundary_layer=1e-3),
])
def test_output_saturates_at_the_voltage_limit(make):
    controller = make(CoupledModel())
    q_ref = np.tile([1.0, -1.0], (3, 1))
    u = controller.step(np.zeros(2), np.zeros(2), q_ref, np.zeros((3, 2)))
    np.testing.assert_allclose(np.abs(u), [2.0, 3.0])
    assert controller.last.saturated
    assert np.all(np.abs(controller.last.u_unsaturated) > [2.0, 3.0])


def test_reset_clears_the_diagnostics():
    ct = ComputedTorqueController(CoupledModel(), DT, 10.0, kp=1.0, kd=1.0)
    ct.step(np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    assert ct.last is not None
    ct.reset()
    assert ct.last is None


@pytest.mark.parametrize("kwargs, name", [
    ({"dt": 0.0}, "dt"),
    ({"kp": -1.0}, "kp"),
    ({"kd": (1.0, 2.0, 3.0)}, "kd"),
    ({"voltage_limit": 0.0}, "voltage_limit"),
    ({"kp": np.nan}, "kp"),
])
def test_computed_torque_rejects_bad_arguments(kwargs, name):
    args = {"dt": DT, "voltage_limit": 10.0, "kp": 1.0, "kd": 1.0} | kwargs
    with pytest.raises(ValueError, match=name):
        ComputedTorqueController(CoupledModel(), **args)


@pytest.mark.parametrize("kwargs, name", [
    ({"lambda_c": 0.0}, "lambda_c"),
    ({"gain": -1.0}, "gain"),
    ({"boundary_layer": 0.0}, "boundary_layer"),
    ({"boundary_layer": (0.1, 0.2, 0.3)}, "boundary_layer"),
])
def test_boundary_layer_rejects_bad_arguments(kwargs, name):
    args = {"dt": DT, "voltage_limit": 10.0, "lambda_c": 1.0, "gain": 1.0,
            "boundary_layer": 0.1} | kwargs
    with pytest.raises(ValueError, match=name):
        BoundaryLayerSMC(CoupledModel(), **args)


def test_bandwidth_and_model_are_checked():
    with pytest.raises(ValueError, match="bandwidth"):
        ComputedTorqueController.from_bandwidth(CoupledModel(), DT, 10.0, bandwidth=-1.0)
    with pytest.raises(ValueError, match="damping"):
        ComputedTorqueController.from_bandwidth(CoupledModel(), DT, 10.0, 5.0, damping=0.0)
    with pytest.raises(ValueError, match="model"):
        ComputedTorqueController(object(), DT, 10.0, kp=1.0, kd=1.0)


@pytest.mark.parametrize("make", [
    lambda m: ComputedTorqueController(m, DT, 10.0, kp=1.0, kd=1.0),
    lambda m: BoundaryLayerSMC(m, DT, 10.0, lambda_c=1.0, gain=1.0, boundary_layer=0.1),
])
@pytest.mark.parametrize("q, qd, q_ref, qd_ref, name", [
    (np.zeros(3), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)), "q"),
    (np.zeros(2), "fast", np.zeros((3, 2)), np.zeros((3, 2)), "qd"),
    ([np.nan, 0.0], np.zeros(2), np.full((3, 2), np.nan), np.zeros((3, 2)), "q_ref"),
    (np.zeros(2), np.zeros(2), np.zeros((2, 2)), np.zeros((3, 2)), "q_ref"),
    (np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.full((3, 2), np.inf), "qd_ref"),
])
def test_step_rejects_bad_input_without_changing_state(make, q, qd, q_ref, qd_ref, name):
    controller = make(CoupledModel())
    controller.step(np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    before = controller.last
    with pytest.raises(ValueError, match=name):
        controller.step(q, qd, q_ref, qd_ref)
    assert controller.last is before


class FastPathModel(CoupledModel):
    """The same model with a one-state ``f_and_g``; ``f`` and ``g`` must then not be called."""

    def f_and_g(self, q, qd):
        return CoupledModel.f(self, q, qd), CoupledModel.g(self, q)

    def f(self, q, qd):
        raise AssertionError("f called although f_and_g exists")

    def g(self, q):
        raise AssertionError("g called although f_and_g exists")


@pytest.mark.parametrize("cls, kwargs", [
    (ComputedTorqueController, {"kp": 20.0, "kd": 9.0}),
    (BoundaryLayerSMC, {"lambda_c": 4.0, "gain": 3.0, "boundary_layer": 0.2}),
])
def test_the_fast_path_gives_the_same_voltage(cls, kwargs):
    q_ref, qd_ref = windows(np.array([0.3, -0.1]), np.array([0.2, 0.1]), np.array([1.0, -1.0]))
    args = (np.array([0.25, 0.0]), np.array([0.1, 0.3]), q_ref, qd_ref)
    slow = cls(CoupledModel(), DT, 1e6, **kwargs).step(*args)
    fast = cls(FastPathModel(), DT, 1e6, **kwargs).step(*args)
    np.testing.assert_array_equal(fast, slow)


def test_a_singular_g_holds_zero_voltage_and_flags_the_model():
    class Singular(CoupledModel):
        def g(self, q):
            return np.ones((2, 2))

    ct = ComputedTorqueController(Singular(), DT, 10.0, kp=1.0, kd=1.0)
    u = ct.step(np.zeros(2), np.zeros(2), np.ones((3, 2)), np.zeros((3, 2)))
    np.testing.assert_array_equal(u, [0.0, 0.0])
    assert ct.last.fault == "model"
