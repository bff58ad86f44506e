"""Potentiometers and tachometers: quantisation and noise match their settings."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.robots import AnalyticPlant, ArmParameters, Uncertainty
from emran.robots.sensors import SensorModel, quantize


@settings(deadline=None, max_examples=50)
@given(
    x=st.lists(st.floats(-10, 10), min_size=2, max_size=2),
    step=st.lists(st.floats(1e-4, 0.5), min_size=2, max_size=2),
)
def test_quantisation_rounds_to_the_nearest_step(x, step):
    x, step = np.array(x), np.array(step)
    y = quantize(x, step)
    np.testing.assert_allclose(y / step, np.round(y / step), atol=1e-9)
    assert np.all(np.abs(y - x) <= step / 2 + 1e-12)


def test_zero_step_is_no_quantisation():
    x = np.array([0.123456789, -3.3])
    np.testing.assert_array_equal(quantize(x, np.zeros(2)), x)


def test_noise_statistics_match_the_settings():
    unc = Uncertainty(position_noise=(1e-3, 2e-3), velocity_noise=(0.01, 0.03))
    sensors = SensorModel(unc, np.random.default_rng(0))
    q, qd = np.array([0.5, -0.2]), np.array([1.0, 0.0])
    readings = [sensors.read(q, qd) for _ in range(20000)]
    q_err = np.array([r.q for r in readings]) - q
    qd_err = np.array([r.qd for r in readings]) - qd
    np.testing.assert_allclose(q_err.std(axis=0), [1e-3, 2e-3], rtol=0.03)
    np.testing.assert_allclose(qd_err.std(axis=0), [0.01, 0.03], rtol=0.03)
    assert np.all(np.abs(q_err.mean(axis=0)) < 4 * np.array([1e-3, 2e-3]) / np.sqrt(20000))
    # independent channels
    assert abs(np.corrcoef(q_err[:, 0], qd_err[:, 0])[0, 1]) < 0.03


def test_plant_readings_are_quantised_true_states():
    res_q, res_qd = np.radians(340) / 4096, np.radians(140) / 4096
    unc = Uncertainty(position_resolution=res_q, velocity_resolution=(res_qd, 2 * res_qd))
    plant = AnalyticPlant(ArmParameters.ericc_like(), unc, seed=0)
    plant.reset([0.1, 0.2])
    for _ in range(50):
        m = plant.step([3.0, -1.0])
        q, qd = plant.state
        np.testing.assert_allclose(m.q / res_q, np.round(m.q / res_q), atol=1e-9)
        assert np.all(np.abs(m.q - q) <= res_q / 2 + 1e-12)
        steps = np.array([res_qd, 2 * res_qd])
        assert np.all(np.abs(m.qd - qd) <= steps / 2 + 1e-12)


def test_noise_then_quantisation_keeps_readings_on_the_grid():
    unc = Uncertainty(velocity_noise=0.05, velocity_resolution=0.01)
    sensors = SensorModel(unc, np.random.default_rng(1))
    values = np.array([sensors.read(np.zeros(2), np.full(2, 0.003)).qd for _ in range(2000)])
    np.testing.assert_allclose(values / 0.01, np.round(values / 0.01), atol=1e-9)
    assert values.std() == pytest.approx(np.sqrt(0.05**2 + 0.01**2 / 12), rel=0.1)
