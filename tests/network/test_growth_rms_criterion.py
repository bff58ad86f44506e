"""The rms criterion (5) of growth, e_rms > E2, through the public API on both backends.

From an empty network the first sample's error is the target itself (y_hat = lambda_0 = 0), the
nearest centre is at infinity (6) and the rms window holds that one error, so e_rms(0) = ||y||:
the growth decision depends on E2 alone once ||y|| > E1. Hand-derived, for ||y|| = 1.
"""

import numpy as np
import pytest

from emran.network import EMRAN, EMRANConfig

TARGET = np.array([0.6, 0.8])  # ||y|| = 1


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("rms_threshold, grows", [
    (1.5, False),   # e_rms = 1 <= E2: refused although ||e|| > E1 and d = inf > E3
    (1.0, False),   # e_rms = E2 exactly: (5) is strict
    (0.95, True),   # just above: an e_rms computed 10 % low would refuse it
    (0.5, True),
])
def test_growth_is_refused_when_the_rms_error_is_not_above_e2(backend, rms_threshold, grows):
    config = EMRANConfig.paper(error_threshold=0.1, rms_threshold=rms_threshold)
    net = EMRAN(3, 2, config=config, seed=0, backend=backend)
    step = net.learn_one(np.zeros(3), TARGET)
    np.testing.assert_allclose(step.error, TARGET)
    assert step.grew is grows
    assert net.n_neurons == (1 if grows else 0)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_a_small_error_history_holds_growth_back_until_the_window_forgets_it(backend):
    """M = 4: three samples with zero error, then ||e|| = 1 gives e_rms = sqrt(1/4) = 0.5; with
    E2 = 0.6 it is refused although ||e|| = 1 > E1 = 0.1."""
    config = EMRANConfig.paper(error_threshold=0.1, rms_threshold=0.6, rms_window=4)
    net = EMRAN(3, 2, config=config, seed=0, backend=backend)
    for _ in range(3):
        assert net.learn_one(np.zeros(3), np.zeros(2)).grew is False
    step = net.learn_one(np.ones(3), TARGET)
    np.testing.assert_allclose(np.linalg.norm(step.error), 1.0, rtol=1e-12)
    assert step.grew is False and net.n_neurons == 0
