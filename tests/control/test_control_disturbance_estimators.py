"""The time-delay family's estimators of n(k) beside TDE (emran.control.estimators): the
second-order time-delay estimate and the disturbance observer, against hand-derived cases and
in the closed loop (the estimators of ``emran conditions``, issue 24 part 2)."""

import math

import numpy as np
import pytest

from emran.control import (
    DisturbanceObserver,
    SecondOrderDelayEstimator,
    SlidingModeController,
    TimeDelayEstimator,
)
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.sim import simulate
from emran.study.scenarios import sector_bounds
from emran.trajectory import paper_reference
from estimator_protocol import chi, protocol


def test_second_order_tde_is_exact_on_a_ramp():
    ramp = lambda k: np.array([0.3 * k - 1.0, -0.05 * k + 0.2])  # noqa: E731
    estimates = protocol(SecondOrderDelayEstimator(2), ramp, 20)
    expected = np.array([ramp(k) for k in range(1, 21)])
    np.testing.assert_allclose(estimates, expected, atol=1e-12)
    # the first-order estimate lags by one sample's change
    lagged = protocol(TimeDelayEstimator(2), ramp, 20)
    np.testing.assert_allclose(expected - lagged, np.tile([0.3, -0.05], (20, 1)), atol=1e-12)


def test_second_order_tde_before_any_pair_is_first_order():
    est = SecondOrderDelayEstimator(2)
    np.testing.assert_array_equal(est.predict_one(chi([0.4, -0.1])), [0.4, -0.1])


def test_second_order_tde_noise_gain_is_five():
    rng = np.random.default_rng(0)
    noise = rng.standard_normal((20001, 1))
    est = SecondOrderDelayEstimator(1)
    estimates = protocol(est, lambda k: noise[k + 1], 20000)
    # 2 n(k-1) - n(k-2) of white noise: variance 4 + 1
    assert np.var(estimates) == pytest.approx(5.0, rel=0.05)


@pytest.mark.parametrize("cutoff, dt", [(1.0, 0.01), (5.0, 0.02), (0.5, 0.05)])
def test_dob_step_response_is_one_minus_a_to_the_m(cutoff, dt):
    dob = DisturbanceObserver(2, cutoff, dt)
    a = math.exp(-2 * math.pi * cutoff * dt)
    assert dob.pole == pytest.approx(a)
    step = np.array([1.0, -2.0])
    for m in range(1, 30):
        dob.learn_one(chi(step), step)
        np.testing.assert_allclose(dob.predict_one(chi(step)), (1 - a ** m) * step, rtol=1e-12)


def test_dob_steady_noise_variance():
    dob = DisturbanceObserver(1, 2.0, 0.01)
    a = dob.pole
    rng = np.random.default_rng(1)
    out = []
    for v in rng.standard_normal(40000):
        dob.learn_one(np.zeros(3), [v])
        out.append(dob.predict_one(np.zeros(3))[0])
    assert np.var(out[1000:]) == pytest.approx((1 - a) / (1 + a), rel=0.1)


def test_dob_at_a_high_cutoff_is_tde():
    dob = DisturbanceObserver(2, 1e4, 0.01)
    dob.learn_one(chi([0.0, 0.0]), [0.3, 0.7])
    np.testing.assert_allclose(dob.predict_one(chi([0.3, 0.7])), [0.3, 0.7], atol=1e-12)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, True, "1"])
def test_dob_refuses_a_bad_cutoff(bad):
    with pytest.raises(ValueError, match="cutoff"):
        DisturbanceObserver(2, bad, 0.01)


def test_estimators_refuse_bad_patterns_before_changing():
    est = SecondOrderDelayEstimator(2)
    with pytest.raises(ValueError):
        est.learn_one(np.array([np.nan] * 6), [0.0, 0.0])
    assert est._older is None
    dob = DisturbanceObserver(2, 1.0, 0.01)
    with pytest.raises(ValueError):
        dob.learn_one(np.zeros(6), [np.nan, 0.0])
    np.testing.assert_array_equal(dob.state, 0.0)


def closed_loop(estimator):
    params = ArmParameters.ericc_like()
    truth = Uncertainty.realistic(params)
    model = NominalModel(params)
    bounds = sector_bounds(model, truth, 0.01)
    smc = SlidingModeController.from_bounds(model, bounds, 0.01, estimator=estimator)
    plant = AnalyticPlant(params, truth, dt=0.01, seed=0)
    return simulate(plant, smc, paper_reference(0.01, 3.0))


def test_second_order_tde_in_the_loop_uses_the_last_two_measurements():
    res = closed_loop(SecondOrderDelayEstimator(2))
    # n_hat(k) = 2 n(k-1) - n(k-2); the log's n[k] is n(k-1)
    np.testing.assert_allclose(res.n_hat[2:], 2 * res.n[2:] - res.n[1:-1], atol=1e-15)


def test_dob_in_the_loop_filters_the_measurements():
    dob = DisturbanceObserver(2, 3.0, 0.01)
    res = closed_loop(dob)
    a = dob.pole
    np.testing.assert_allclose(res.n_hat[2:], a * res.n_hat[1:-1] + (1 - a) * res.n[2:],
                               atol=1e-15)


def test_dob_at_pole_zero_is_exactly_tde():
    dob = DisturbanceObserver.from_pole(2, 0.0, 0.01)
    rng = np.random.default_rng(2)
    previous = np.zeros(2)
    for _ in range(50):
        n = rng.standard_normal(2)
        dob.learn_one(chi(previous), n)
        np.testing.assert_array_equal(dob.predict_one(chi(n)),
                                      TimeDelayEstimator(2).predict_one(chi(n)))
        previous = n
    with pytest.raises(ValueError, match="pole"):
        DisturbanceObserver.from_pole(2, 1.0, 0.01)


def test_the_observer_of_a_pole_records_its_cut_off_and_refuses_a_bad_pole():
    """from_pole(a) is the observer of f_c = -ln(a) / (2 pi T) (the constructor's inverse);
    a pole outside [0, 1), or not a number, is refused naming it."""
    dob = DisturbanceObserver.from_pole(2, 0.5, 0.01)
    assert dob.cutoff == pytest.approx(math.log(2.0) / (2 * math.pi * 0.01), rel=1e-15)
    assert DisturbanceObserver(2, dob.cutoff, 0.01).pole == pytest.approx(0.5, rel=1e-15)
    assert DisturbanceObserver.from_pole(2, 0.0, 0.01).cutoff == math.inf
    for bad in (True, "0.5", -0.1, 1.0, math.nan):
        with pytest.raises(ValueError, match="pole must be a number in"):
            DisturbanceObserver.from_pole(2, bad, 0.01)


@pytest.mark.parametrize("estimator", [SecondOrderDelayEstimator(2),
                                       DisturbanceObserver(2, 1.0, 0.01)],
                         ids=["second-order TDE", "observer"])
def test_a_non_finite_measurement_is_refused_naming_y(estimator):
    with pytest.raises(ValueError, match="^y "):
        estimator.learn_one(np.zeros(6), [np.nan, 0.0])
