"""The controllers and estimators at the edges the mutation run found unchecked: one output, a
pattern of exactly n entries, a model that does not say its joint count, options passed through
the paper's preset (the bad arguments are in test_control_arguments.py).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from emran.control import BoundaryLayerSMC, ComputedTorqueController, PIDController
from emran.control.estimators import DelayResidualEstimator, TimeDelayEstimator, ZeroEstimator
from stand_ins import IdentityModel

# three joints and no n_joints: the per-joint arguments must give the count
THREE_UNCOUNTED = IdentityModel(3, says_count=False)


class Doubling:
    """h(chi) = 2 chi[:2], learning what it is given, so the wrapper's arithmetic shows."""

    def __init__(self):
        self.learned = []

    def predict_one(self, x):
        return 2.0 * np.asarray(x)[:2]

    def learn_one(self, x, y):
        self.learned.append((np.array(x), np.array(y)))
        return "learned"


@pytest.mark.parametrize("per_joint", ["lambda_c", "boundary_layer"])
def test_from_bounds_counts_the_joints_from_either_per_joint_argument(per_joint):
    # K = rho_f + rho_g sqrt(n) U_M (PAPER-NOTES 9) with n = 3 from the (3,) argument
    args = {"lambda_c": 5.0, "boundary_layer": 0.1} | {per_joint: [1.0, 2.0, 3.0]}
    bounds = SimpleNamespace(rho_f=3.0, rho_g=0.25, voltage_limit=10.0)
    smc = BoundaryLayerSMC.from_bounds(THREE_UNCOUNTED, bounds, 0.01, **args)
    np.testing.assert_allclose(smc.gain, 3.0 + 0.25 * np.sqrt(3.0) * 10.0)
    assert smc.n_joints == 3


@pytest.mark.parametrize("bandwidth, damping, kp, kd", [
    ([1.0, 2.0, 3.0], 0.5, [1.0, 4.0, 9.0], [1.0, 2.0, 3.0]),  # kp = omega^2, kd = 2 zeta omega
    (2.0, [0.5, 1.0, 2.0], [4.0, 4.0, 4.0], [2.0, 4.0, 8.0]),
])
def test_from_bandwidth_places_the_poles_counting_the_joints_from_its_arguments(
        bandwidth, damping, kp, kd):
    ct = ComputedTorqueController.from_bandwidth(THREE_UNCOUNTED, 0.01, 10.0, bandwidth, damping)
    np.testing.assert_allclose(ct.kp, kp)
    np.testing.assert_allclose(ct.kd, kd)


@pytest.mark.parametrize("per_joint", ["voltage_limit", "lambda_c", "gain", "boundary_layer"])
def test_the_boundary_layer_law_counts_the_joints_from_any_per_joint_argument(per_joint):
    args = {"voltage_limit": 10.0, "lambda_c": 2.0, "gain": 4.0, "boundary_layer": 0.5}
    smc = BoundaryLayerSMC(THREE_UNCOUNTED, 0.1, **(args | {per_joint: [1.0, 2.0, 3.0]}))
    assert smc.n_joints == 3
    for name in args:
        assert getattr(smc, name).shape == (3,), name


def test_a_zero_switching_gain_is_allowed_and_switches_nothing():
    smc = BoundaryLayerSMC(IdentityModel(), 0.1, voltage_limit=10.0, lambda_c=2.0, gain=0.0,
                           boundary_layer=0.5)
    smc.step(np.zeros(2), np.zeros(2), np.ones((3, 2)), np.zeros((3, 2)))
    np.testing.assert_array_equal(smc.last.switching, [0.0, 0.0])


@pytest.mark.parametrize("per_joint", ["voltage_limit", "kp", "kd"])
def test_computed_torque_counts_the_joints_from_any_per_joint_argument(per_joint):
    args = {"voltage_limit": 10.0, "kp": 2.0, "kd": 4.0}
    ct = ComputedTorqueController(THREE_UNCOUNTED, 0.1, **(args | {per_joint: [1.0, 2.0, 3.0]}))
    assert ct.n_joints == 3
    for name in args:
        assert getattr(ct, name).shape == (3,), name


def test_computed_torque_records_its_terms_by_hand_and_allows_zero_gains():
    # f = 0, g = I, kp = 0, kd = 3: e = (0.1, -0.1, 1), edot = (0.2, 0, 0),
    # qdd_d = (qd_ref[1] - qd_ref[0]) / T = (1, 0, -2); qdd_des = qdd_d + 3 edot = (1.6, 0, -2)
    ct = ComputedTorqueController(THREE_UNCOUNTED, 0.1, voltage_limit=10.0, kp=0.0,
                                  kd=[3.0, 3.0, 3.0])
    q_ref = np.array([[0.1, -0.1, 1.0]] * 3)
    qd_ref = np.array([[0.2, 0.0, 0.0], [0.3, 0.0, -0.2], [0.4, 0.0, -0.4]])
    u = ct.step(np.zeros(3), np.zeros(3), q_ref, qd_ref)
    last = ct.last
    np.testing.assert_allclose(last.error, [0.1, -0.1, 1.0])
    np.testing.assert_allclose(last.error_rate, [0.2, 0.0, 0.0])
    np.testing.assert_allclose(last.qdd_ref, [1.0, 0.0, -2.0])
    np.testing.assert_allclose(last.qdd_desired, [1.6, 0.0, -2.0])
    np.testing.assert_allclose(u, [1.6, 0.0, -2.0])


def test_the_boundary_layer_step_records_its_terms_by_hand():
    # f = 0, g = I; e = (0.1, -0.1, 1), edot = (0.2, 0, 0), reference acceleration 0:
    # s = edot + 2 e = (0.4, -0.2, 2); K sat(s / phi) = 4 (0.8, -0.4, 1);
    # qdd_d = 2 edot + K sat(s / phi) = (3.6, -1.6, 4) = u (g = I, inside the 10 V limit)
    smc = BoundaryLayerSMC(THREE_UNCOUNTED, 0.1, voltage_limit=10.0, lambda_c=[2.0, 2.0, 2.0],
                           gain=4.0, boundary_layer=0.5)
    q_ref = np.array([[0.1, -0.1, 1.0]] * 3)
    qd_ref = np.array([[0.2, 0.0, 0.0]] * 3)
    u = smc.step(np.zeros(3), np.zeros(3), q_ref, qd_ref)
    last = smc.last
    np.testing.assert_allclose(last.error, [0.1, -0.1, 1.0])
    np.testing.assert_allclose(last.error_rate, [0.2, 0.0, 0.0])
    np.testing.assert_allclose(last.s, [0.4, -0.2, 2.0])
    np.testing.assert_allclose(last.switching, [3.2, -1.6, 4.0])
    np.testing.assert_allclose(last.qdd_desired, [3.6, -1.6, 4.0])
    np.testing.assert_allclose(last.u_unsaturated, [3.6, -1.6, 4.0])
    np.testing.assert_allclose(u, [3.6, -1.6, 4.0])
    np.testing.assert_array_equal(last.inside_layer, [True, True, False])
    assert last.saturated is False and last.fault == ""


def test_one_output_and_a_pattern_of_exactly_n_entries():
    np.testing.assert_array_equal(TimeDelayEstimator(1).predict_one([1.0, 2.0, 3.0]), [3.0])
    np.testing.assert_array_equal(TimeDelayEstimator(2).predict_one([1.0, 2.0]), [1.0, 2.0])
    np.testing.assert_array_equal(ZeroEstimator(1).predict_one([0.0, 0.0, 0.0]), [0.0])


def test_the_delay_residual_estimator_adds_and_learns_the_residual_by_hand():
    h = Doubling()
    est = DelayResidualEstimator(h, 2)
    x = [1.0, 2.0, 0.5, 0.5, 3.0, 4.0]
    # n(k-1) + h(chi) = (3, 4) + 2 (1, 2)
    np.testing.assert_array_equal(est.predict_one(x), [5.0, 8.0])
    # h learns y - n(k-1) = (10, 10) - (3, 4)
    assert est.learn_one(x, [10.0, 10.0]) == "learned"
    np.testing.assert_array_equal(h.learned[0][1], [7.0, 6.0])


def test_the_paper_preset_passes_the_options_on():
    pid = PIDController.paper(0.01, 10.0, derivative_filter=0.0, anti_windup="none")
    assert pid.derivative_filter == 0.0 and pid.anti_windup == "none"
