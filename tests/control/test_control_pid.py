"""Discrete PID with derivative filter and conditional-integration anti-windup."""

import numpy as np
import pytest

from emran.control import PIDController


def ref(value, rate=0.0):
    return np.full((3, 1), value), np.full((3, 1), rate)


def test_three_steps_by_hand():
    # kp 2, ki 1, kd 0.5, T 0.1, tau 0.1 -> a = tau / (tau + T) = 0.5
    pid = PIDController(kp=2.0, ki=1.0, kd=0.5, dt=0.1, voltage_limit=10.0,
                        derivative_filter=0.1)
    # k=0: e = 1, edot = 0.5 (filter starts at it), I = 0.1: u = 2 + 0.1 + 0.25
    assert pid.step([0.0], [0.0], *ref(1.0, 0.5))[0] == pytest.approx(2.35)
    # k=1: e = 0.8, edot = -0.5 -> filtered 0.5*0.5 + 0.5*(-0.5) = 0, I = 0.18: u = 1.6 + 0.18
    assert pid.step([0.2], [1.0], *ref(1.0, 0.5))[0] == pytest.approx(1.78)
    # k=2: e = 0.6, edot = 1.0 -> filtered 0.5, I = 0.24: u = 1.2 + 0.24 + 0.25
    assert pid.step([0.5], [0.5], *ref(1.1, 1.5))[0] == pytest.approx(1.69)
    assert pid.last.integral[0] == pytest.approx(0.24)
    assert pid.last.error_rate[0] == pytest.approx(0.5)


def test_unfiltered_derivative_and_per_joint_gains():
    pid = PIDController(kp=(1.0, 2.0), ki=0.0, kd=(3.0, 4.0), dt=0.01, voltage_limit=100.0,
                        derivative_filter=0.0)
    pid.step(np.zeros(2), np.zeros(2), np.ones((3, 2)), np.zeros((3, 2)))
    u = pid.step(np.zeros(2), np.array([1.0, -1.0]), np.ones((3, 2)), np.zeros((3, 2)))
    np.testing.assert_allclose(u, [1.0 - 3.0, 2.0 + 4.0])


def test_anti_windup_stops_the_integral_while_saturated():
    kw = dict(kp=2.0, ki=5.0, kd=0.0, dt=0.1, voltage_limit=1.0)
    held = PIDController(**kw)
    wound = PIDController(**kw, anti_windup="none")
    for _ in range(50):  # constant error 1 rad: kp e alone saturates
        assert held.step([0.0], [0.0], *ref(1.0))[0] == 1.0
        wound.step([0.0], [0.0], *ref(1.0))
        assert held.last.saturated
    assert held.last.integral[0] == 0.0
    assert wound.last.integral[0] == pytest.approx(5.0)
    # when the error reverses, the held controller leaves saturation at once, the wound one not
    assert held.step([1.2], [0.0], *ref(1.0))[0] == pytest.approx(-0.4 + 5.0 * -0.02)
    assert wound.step([1.2], [0.0], *ref(1.0))[0] == 1.0


def test_integral_grows_while_not_saturated_and_integrates_against_saturation():
    pid = PIDController(kp=0.0, ki=1.0, kd=0.0, dt=0.5, voltage_limit=1.0)
    pid.step([0.0], [0.0], *ref(1.0))
    pid.step([0.0], [0.0], *ref(1.0))
    assert pid.last.integral[0] == pytest.approx(1.0)
    pid.step([0.0], [0.0], *ref(1.0))  # would give 1.5 > 1: held
    assert pid.last.integral[0] == pytest.approx(1.0)
    pid.step([2.0], [0.0], *ref(1.0))  # error -1 pulls the output back: integrated
    assert pid.last.integral[0] == pytest.approx(0.5)


def test_paper_gains_and_saturation():
    pid = PIDController.paper(0.01, voltage_limit=(10.0, 8.0))
    np.testing.assert_array_equal(pid.kp, [50.0, 30.0])
    np.testing.assert_array_equal(pid.ki, [15.0, 10.0])
    np.testing.assert_array_equal(pid.kd, [1.378, 1.425])
    u = pid.step(np.zeros(2), np.zeros(2), np.ones((3, 2)), np.zeros((3, 2)))
    np.testing.assert_array_equal(u, [10.0, 8.0])
    pid.reset()
    assert pid.last is None


@pytest.mark.parametrize("name, value", [
    ("kp", -1.0), ("ki", np.nan), ("kd", (1.0, 2.0, 3.0)), ("dt", 0.0), ("dt", -1.0),
    ("voltage_limit", 0.0), ("derivative_filter", -0.1), ("anti_windup", "clamp"),
])
def test_bad_arguments_raise_naming_them(name, value):
    kw = dict(kp=(1.0, 1.0), ki=1.0, kd=1.0, dt=0.01, voltage_limit=10.0)
    with pytest.raises(ValueError, match=name):
        PIDController(**{**kw, name: value})


@pytest.mark.parametrize("name, args", [
    ("q_ref", ([np.nan, 0.0], np.zeros(2), np.full((3, 2), np.nan), np.zeros((3, 2)))),
    ("q", (np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3)))),
    ("qd", (np.zeros(2), np.zeros(3), np.zeros((3, 2)), np.zeros((3, 2)))),
    ("q_ref", (np.zeros(2), np.zeros(2), np.zeros(2), np.zeros((3, 2)))),
    ("qd_ref", (np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.full((3, 2), np.inf))),
])
def test_bad_step_input_raises_before_any_state_change(name, args):
    pid = PIDController.paper(0.01, 10.0)
    pid.step(np.zeros(2), np.zeros(2), np.full((3, 2), 0.1), np.zeros((3, 2)))
    before = pid.last
    with pytest.raises(ValueError, match=name):
        pid.step(*args)
    assert pid.last is before
