"""The learner's pure equations on hand-worked numbers, at the boundaries and shapes the
mutation run of the network group found undefended: the strict tests of (4)-(6), the relative
thresholds (PAPER-NOTES 20), the one-stage q of (20) with two outputs, the whitened innovation
and the drift test of the "vb" estimator (PAPER-NOTES 16)."""

import math

import numpy as np
import pytest

from emran.network.growth import is_novel, relative_thresholds
from emran.network.kalman import drift_test, process_noise_one_stage, whitened_innovation


@pytest.mark.parametrize("at", ["error", "rms", "distance"])
def test_novelty_is_strict_in_each_of_4_to_6(at):
    # every criterion just above its threshold grows; one of them exactly at it does not
    values = {"error": 0.6, "rms": 0.4, "distance": 0.5}
    thresholds = (0.5, 0.3, 0.4)
    assert is_novel(values["error"], values["rms"], values["distance"], *thresholds)
    values[at] = dict(zip(("error", "rms", "distance"), thresholds, strict=True))[at]
    assert not is_novel(values["error"], values["rms"], values["distance"], *thresholds)


def test_relative_thresholds_by_hand_with_two_outputs_and_two_inputs():
    # sigma = sqrt(0.04 + 0.05) = 0.3; stats = [count, mean_1, mean_2, var_1, var_2]:
    # s = sqrt(9 + 16) = 5
    e1, e2, e3 = relative_thresholds(2.0, 1.0, 0.1, np.array([0.04, 0.05]),
                                     np.array([7.0, 1.0, -1.0, 9.0, 16.0]))
    assert (e1, e2, e3) == pytest.approx((0.6, 0.3, 0.5))


def test_one_stage_process_noise_of_20_by_hand_with_two_outputs():
    # H (2 parameters x 2 outputs; column i is H_i), P+ = diag(1, 2):
    # H_i^T H_i = 5, 1 and H_i^T P+ H_i = 9, 2
    H = np.array([[1.0, 0.0], [2.0, 1.0]])
    P = np.diag([1.0, 2.0])
    e, r = np.array([4.0, 3.0]), np.array([1.0, 1.0])
    # ((16 - 9 - 1) / 5 + (9 - 2 - 1) / 1) / 2 = (1.2 + 6) / 2
    assert process_noise_one_stage(e, H, P, r, 0.0) == pytest.approx(3.6)
    # the floor applies per output before the mean: max(1.2, 1.5) and max(6, 1.5)
    assert process_noise_one_stage(e, H, P, r, 1.5) == pytest.approx((1.5 + 6.0) / 2)


def test_the_whitened_innovation_uses_the_lower_cholesky_factor():
    # S = L L^T with L = [[2, 0], [1, 3]]: u = L^-1 e
    L = np.array([[2.0, 0.0], [1.0, 3.0]])
    e = np.array([4.0, 5.0])
    np.testing.assert_allclose(whitened_innovation(e, L @ L.T), [2.0, 1.0])


def test_the_drift_test_by_hand():
    # n = 2, smoothing 0.25: c0 = 0.75 * 2 + 0.25 * (9 + 16) / 2, c1 = 0.75 * 1 + 0.25 * 5 / 2
    u, u_prev = np.array([3.0, 4.0]), np.array([-1.0, 2.0])
    c0, c1, q = drift_test(u, u_prev, 2.0, 1.0, 1e-3, 0.5, 0.25, 1e-9, 1.0)
    assert (c0, c1) == pytest.approx((4.625, 1.375))
    assert q == pytest.approx(1e-3 * math.exp(0.5 * 1.375 / 4.625))
    # clipped to [q_min, q_max]
    assert drift_test(u, u_prev, 2.0, 1.0, 1e-3, 50.0, 0.25, 1e-9, 2e-3)[2] == 2e-3
    assert drift_test(u, -u, 2.0, -1.0, 1e-3, 50.0, 0.25, 5e-4, 1.0)[2] == 5e-4


def test_the_drift_test_with_innovations_below_one():
    # c0 = 0.5 * 0.1 + 0.5 * 0.25 / 2 = 0.1125, c1 = 0.5 * 0.05 + 0.5 * 0.11 / 2 = 0.0525
    c0, c1, q = drift_test(np.array([0.3, 0.4]), np.array([0.1, 0.2]), 0.1, 0.05, 1e-3, 1.0,
                           0.5, 1e-9, 1.0)
    assert (c0, c1) == pytest.approx((0.1125, 0.0525))
    assert q == pytest.approx(1e-3 * math.exp(0.0525 / 0.1125))


def test_the_drift_test_leaves_q_alone_without_any_innovation_energy():
    c0, c1, q = drift_test(np.zeros(2), np.zeros(2), 0.0, 0.0, 1e-3, 1.0, 0.5, 1e-9, 1.0)
    assert (c0, c1, q) == (0.0, 0.0, 1e-3)
