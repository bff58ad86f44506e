"""Growth: novelty (4)-(6), allocation (7)-(9), enlargement (14), the first neuron."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import growth

BACKENDS = ["c", "numpy"]


def test_rms_window_start_up_and_sliding():
    ring = np.zeros(3)
    count = 0
    for v in (1.0, 4.0):
        ring[count % 3] = v
        count += 1
    assert growth.rms_error(ring, count) == pytest.approx(np.sqrt(2.5))  # mean of seen ones
    for v in (9.0, 16.0):
        ring[count % 3] = v
        count += 1
    assert growth.rms_error(ring, count) == pytest.approx(np.sqrt((4 + 9 + 16) / 3))


def test_distance_schedule():
    assert growth.distance_threshold_at(10, 0.3, 1.0, 0.1, None) == 0.3
    assert growth.distance_threshold_at(1, 0.3, 1.0, 0.1, 0.5) == 0.5
    assert growth.distance_threshold_at(50, 0.3, 1.0, 0.1, 0.5) == 0.1


def test_each_criterion_is_required():
    assert growth.is_novel(1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
    assert not growth.is_novel(0.4, 1.0, 1.0, 0.5, 0.5, 0.5)  # (4)
    assert not growth.is_novel(1.0, 0.4, 1.0, 0.5, 0.5, 0.5)  # (5)
    assert not growth.is_novel(1.0, 1.0, 0.4, 0.5, 0.5, 0.5)  # (6)


def test_enlarge_covariance_keeps_old_entries():
    P = np.array([[2.0, 0.5], [0.5, 1.0]])
    out = growth.enlarge_covariance(P, 3, 0.2)
    np.testing.assert_array_equal(out[:2, :2], P)
    np.testing.assert_array_equal(out[2:, 2:], 0.2 * np.eye(3))
    assert not out[:2, 2:].any() and not out[2:, :2].any()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("winner_only", [True, False])
def test_first_and_second_neuron_hand_built(backend, winner_only):
    cfg = EMRANConfig.paper(winner_only=winner_only, adaptive=False, p0=0.5,
                            distance_threshold=0.3, overlap=0.4, pruning=False)
    net = EMRAN(2, 1, cfg, backend=backend)
    step = net.learn_one(np.array([1.0, 2.0]), np.array([3.0]))
    # first neuron: lambda = e = 3 (bias 0), c = chi, beta = gamma E3 (PAPER-NOTES 7)
    assert step.grew and step.n_neurons == 1
    np.testing.assert_array_equal(net.weights, [[3.0]])
    np.testing.assert_array_equal(net.centers, [[1.0, 2.0]])
    assert net.widths[0] == pytest.approx(0.4 * 0.3)
    x2 = np.array([1.0, 3.0])  # distance 1 > E3, the first neuron's output there is ~0
    y_hat = net.predict_one(x2)
    step = net.learn_one(x2, np.array([-1.0]))
    assert step.grew
    np.testing.assert_allclose(net.weights[1], -1.0 - y_hat)  # (7) lambda = e(k)
    np.testing.assert_array_equal(net.centers[1], x2)  # (8)
    assert net.widths[1] == pytest.approx(0.4 * 1.0)  # (9) gamma ||chi - c_r||
    P = net.covariance  # (14): p0 I for the new blocks, nothing coupled to them
    assert P.shape == (1 + 2 * 4, 1 + 2 * 4)
    np.testing.assert_array_equal(P, 0.5 * np.eye(9))


@pytest.mark.parametrize("backend", BACKENDS)
def test_no_growth_inside_the_distance_threshold_and_cap(backend):
    cfg = EMRANConfig.paper(max_neurons=2, adaptive=False)
    net = EMRAN(1, 1, cfg, backend=backend)
    assert net.learn_one(np.array([0.0]), np.array([1.0])).grew
    assert not net.learn_one(np.array([0.1]), np.array([5.0])).grew  # d < E3: update instead
    assert net.learn_one(np.array([1.0]), np.array([5.0])).grew
    step = net.learn_one(np.array([3.0]), np.array([-5.0]))  # novel, but at the cap
    assert not step.grew and net.n_neurons == 2
