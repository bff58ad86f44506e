"""The compiled control kernels (control/_fast.py) at the edges their mutation run found
unchecked, through the public controllers: a zero surface, a non-finite g, a PID output that
overflows or lands exactly on the limit, a non-finite measured velocity.
"""

import numpy as np
import pytest

from emran.control import PIDController, SlidingModeController

T = 0.01
WINDOW = np.zeros((3, 2))


class Model:
    """f = 0, g = 10 I, or a g with a NaN entry."""

    def __init__(self, nan_g=False):
        self.nan_g = nan_g

    def f(self, q, qd):
        return np.zeros(2)

    def g(self, q):
        return np.array([[np.nan, 0.0], [0.0, 10.0]]) if self.nan_g else 10.0 * np.eye(2)


def test_at_rest_on_the_reference_the_surface_norm_is_zero():
    # q = qd = q_d = 0, f = 0: s = sigma = sigma~ = 0 by (28), (29), (32), so ||sigma~|| = 0
    smc = SlidingModeController(Model(), T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)
    smc.step(np.zeros(2), np.zeros(2), WINDOW, WINDOW)
    assert smc.last.sigma_tilde_norm == 0.0 and smc.last.inside


def test_a_non_finite_g_is_a_model_fault():
    smc = SlidingModeController(Model(nan_g=True), T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)
    u = smc.step(np.zeros(2), np.zeros(2), WINDOW, WINDOW)
    assert smc.last.fault == "model"
    np.testing.assert_array_equal(u, [0.0, 0.0])


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow is the point
def test_a_pid_output_that_overflows_is_held_as_a_measurement_fault():
    # e = -1e308 is finite, Kp e = -1e309 is not: held (0 V, nothing good before), not clipped
    pid = PIDController(kp=10.0, ki=1.0, kd=0.0, dt=T, voltage_limit=5.0)
    u = pid.step(np.array([1e308, 0.0]), np.zeros(2), WINDOW, WINDOW)
    assert pid.last.fault == "measurement"
    np.testing.assert_array_equal(u, [0.0, 0.0])


def test_a_non_finite_measured_velocity_is_held_not_refused():
    pid = PIDController(kp=10.0, ki=1.0, kd=1.0, dt=T, voltage_limit=5.0)
    u = pid.step(np.zeros(2), np.array([0.0, np.nan]), WINDOW, WINDOW)
    assert pid.last.fault == "measurement"
    np.testing.assert_array_equal(u, [0.0, 0.0])


def test_an_output_exactly_at_the_limit_still_integrates():
    # Kp = Kd = 0, Ki = 1, T = 0.5, e = 1: I = 0.5, then I = 1.0 and u = 1.0 = the limit;
    # conditional anti-windup holds I only when |u| would exceed the limit
    pid = PIDController(kp=0.0, ki=1.0, kd=0.0, dt=0.5, voltage_limit=1.0)
    q_ref = np.ones((3, 1))
    for integral in (0.5, 1.0):
        u = pid.step(np.zeros(1), np.zeros(1), q_ref, np.zeros((3, 1)))
        assert pid.last.integral[0] == integral
    assert u[0] == 1.0 and not pid.last.saturated


def test_a_saturated_output_against_the_error_still_integrates():
    # Kp = 0, Ki = Kd = 1, T = 0.5, no filter: e = -0.5, edot = 3: I = -0.25, u = -0.25 + 3 = 2.75
    # is past the 1 V limit but against the error, so the integral (which pulls back) updates
    pid = PIDController(kp=0.0, ki=1.0, kd=1.0, dt=0.5, voltage_limit=1.0, derivative_filter=0.0)
    qd_ref = np.full((3, 1), 3.0)
    u = pid.step(np.array([0.5]), np.zeros(1), np.zeros((3, 1)), qd_ref)
    assert pid.last.integral[0] == -0.25 and pid.last.u_unsaturated[0] == 2.75
    assert u[0] == 1.0 and pid.last.saturated
