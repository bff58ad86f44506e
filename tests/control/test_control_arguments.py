"""The alternative controllers' and estimators' argument checks and fault labels: each bad
argument is refused naming it (before any state changes), each bad step is labelled with its
cause (the mutation run of the control group left these unchecked).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from emran.control import BoundaryLayerSMC, ComputedTorqueController, PIDController
from emran.control.estimators import DelayResidualEstimator, TimeDelayEstimator
from stand_ins import IdentityModel

UNCOUNTED = IdentityModel(2, says_count=False)  # a model that does not say its joint count


class WrongF(IdentityModel):
    def f(self, q, qd):
        return np.zeros(3)


class WrongG(IdentityModel):
    def g(self, q):
        return np.eye(3)


class NanF(IdentityModel):
    def f(self, q, qd):
        return np.array([np.nan, 0.0])


def counted(n):
    return SimpleNamespace(n_joints=n, f=IdentityModel().f, g=IdentityModel().g)


def ct(model=None, **kw):
    args = {"voltage_limit": 10.0, "kp": 10.0, "kd": 1.0} | kw
    return ComputedTorqueController(IdentityModel() if model is None else model, 0.01, **args)


def bl(model=None, **kw):
    args = {"voltage_limit": 10.0, "lambda_c": 2.0, "gain": 4.0, "boundary_layer": 0.5} | kw
    return BoundaryLayerSMC(IdentityModel() if model is None else model, 0.01, **args)


def pid(**kw):
    return PIDController(**({"kp": 1.0, "ki": 0.0, "kd": 0.0, "dt": 0.1, "voltage_limit": 10.0}
                            | kw))


WINDOW = np.zeros((3, 2))


@pytest.mark.parametrize("make", [ct, bl])
def test_a_model_that_gives_a_non_finite_f_is_a_model_fault(make):
    controller = make(NanF())
    u = controller.step(np.zeros(2), np.zeros(2), WINDOW, WINDOW)
    assert controller.last.fault == "model"
    np.testing.assert_array_equal(u, [0.0, 0.0])  # nothing good before: 0 V held


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow is the point
@pytest.mark.parametrize("make, q, qd", [
    (ct, [1e308, 0.0], [0.0, 0.0]),  # Kp e = 10 (-1e308) overflows
    (bl, [0.0, 0.0], [1e308, 0.0]),  # Lambda_c edot = 2 (-1e308) overflows (Lambda_c e is in s,
])                                   # which sat() bounds)
def test_a_measurement_that_overflows_the_law_is_a_measurement_fault(make, q, qd):
    # finite, but the law overflows to -inf: held, not clipped to the limit
    controller = make()
    u = controller.step(np.array(q), np.array(qd), WINDOW, WINDOW)
    assert controller.last.fault == "measurement"
    np.testing.assert_array_equal(u, [0.0, 0.0])


def test_the_pid_step_records_the_error_by_hand():
    controller = pid()
    controller.step(np.zeros(2), np.zeros(2), np.full((3, 2), 0.5), WINDOW)
    np.testing.assert_array_equal(controller.last.error, [0.5, 0.5])


def test_the_pid_defaults_to_a_20_ms_derivative_filter():
    assert pid().derivative_filter == 0.02


@pytest.mark.parametrize("call, message", [
    (lambda: TimeDelayEstimator(2).predict_one(["a", "b", "c"]), "x must be a 1-D float array"),
    (lambda: TimeDelayEstimator(2).predict_one([1.0, np.nan]), "x must be finite"),
    (lambda: TimeDelayEstimator(2).predict_one([1.0]), "x must be 1-D with at least 2"),
    (lambda: DelayResidualEstimator(SimpleNamespace(predict_one=len), 2),
     "estimator must have predict_one"),
    (lambda: DelayResidualEstimator(SimpleNamespace(learn_one=len), 2),
     "estimator must have predict_one"),
    (lambda: ct(SimpleNamespace(f=IdentityModel().f)), "model must have methods f"),
    (lambda: ct(SimpleNamespace(g=IdentityModel().g)), "model must have methods f"),
    (lambda: ct(counted(0)), "model.n_joints must be a positive integer"),
    (lambda: ct(counted(2.5)), "model.n_joints must be a positive integer"),
    (lambda: ct(counted(True)), "model.n_joints must be a positive integer"),
    (lambda: ct(UNCOUNTED), "model must have n_joints when every per-joint argument is a scalar"),
    (lambda: ct(UNCOUNTED, kp=[np.nan, 1.0]), "^kp must be finite"),
    (lambda: ct(kp=-1.0), "^kp must be >= 0 for every joint"),
    (lambda: bl(lambda_c=-1.0), "^lambda_c must be > 0 for every joint"),
    (lambda: ct().step(np.zeros(2), np.zeros(2), WINDOW, np.zeros((2, 2))),
     r"^qd_ref must have shape \(3, 2\)"),
    (lambda: ct(WrongF()).step(np.zeros(2), np.zeros(2), WINDOW, WINDOW),
     r"^model\.f\(q, qd\) must have shape \(2,\)"),
    (lambda: ct(WrongG()).step(np.zeros(2), np.zeros(2), WINDOW, WINDOW),
     r"^model\.g\(q\) must have shape \(2, 2\)"),
    (lambda: BoundaryLayerSMC(IdentityModel(), 0.0, 10.0, 2.0, 4.0, 0.5), "^dt must be > 0"),
    (lambda: BoundaryLayerSMC(IdentityModel(), 0.1, -1.0, 2.0, 4.0, 0.5),
     "^voltage_limit must be > 0"),
    (lambda: ComputedTorqueController.from_bandwidth(IdentityModel(), 0.01, 10.0, [1.0, 2.0, 3.0]),
     "^bandwidth must have one value per joint"),
    (lambda: ComputedTorqueController.from_bandwidth(IdentityModel(), 0.01, 10.0, 1.0,
                                                     [1.0, 2.0, 3.0]),
     "^damping must have one value per joint"),
    (lambda: pid(voltage_limit=[np.nan]), "^voltage_limit must be finite"),
    (lambda: pid(derivative_filter="x"), "^derivative_filter must be a real number"),
    (lambda: pid(kp=[1.0, 1.0]).step(np.zeros(3), np.zeros(3), np.zeros((3, 3)),
                                     np.zeros((3, 3))), r"^q must have shape \(2,\)"),
    (lambda: pid().step(np.zeros((1, 2)), np.zeros(2), WINDOW, WINDOW),
     "^q must be a non-empty 1-D array"),
    (lambda: pid().step(np.zeros(0), np.zeros(0), np.zeros((3, 0)), np.zeros((3, 0))),
     "^q must be a non-empty 1-D array"),
    (lambda: pid().step(["a", "b"], np.zeros(2), WINDOW, WINDOW), "^q must be a float array"),
    (lambda: pid().step(np.zeros(2), np.zeros(2), WINDOW, np.zeros((2, 2))),
     r"^qd_ref must have shape \(3, 2\)"),
])
def test_bad_arguments_are_refused_naming_them(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_a_pid_of_scalar_gains_keeps_the_joint_count_of_its_first_step():
    controller = pid()
    controller.step(np.zeros(2), np.zeros(2), WINDOW, WINDOW)
    with pytest.raises(ValueError, match=r"^q must have shape \(2,\) as at the previous step"):
        controller.step(np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3)))
