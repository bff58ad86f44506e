"""The innovation gate's statistic worked by hand: e^2 / S against the chi-square bound, with
S = r + h^T (P + q I) h of the step's subproblem (lambda_0 and the winner, or every neuron),
the r and q held before the sample. At a neuron's centre (one input, one output) the
gradient is h = [1, 1, 0, 0] over (lambda_0, lambda_1, c_1, beta_1): phi = 1 there and
d phi / d c = d phi / d beta = 0, so S is read off the public covariance and noise levels."""

import copy

import numpy as np
import pytest
from scipy.stats import chi2

from emran import EMRAN, EMRANConfig

PROBABILITY = 0.99


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("settings", [dict(), dict(winner_only=False),
                                      dict(noise_estimator="vb"),
                                      dict(winner_only=False, adaptive=False)],
                         ids=["winner", "full", "vb", "full-ekf"])
def test_the_gate_rejects_exactly_the_errors_beyond_the_bound(backend, settings):
    cfg = EMRANConfig.paper(gate_probability=PROBABILITY, **settings)
    net = EMRAN(1, 1, cfg, backend=backend)
    step = net.learn_one(np.array([0.0]), np.array([1.0]))  # the first neuron, at c = 0
    assert step.grew and not step.gated and net.n_neurons == 1
    h = np.array([1.0, 1.0, 0.0, 0.0])
    P, q = net.covariance, net.process_noise
    S = net.measurement_noise[0] + h @ (P + q * np.eye(4)) @ h
    bound = chi2.ppf(PROBABILITY, 1)
    x = np.array([0.0])
    y_hat = net.predict_one(x)[0]
    for factor, gated in ((0.9, False), (1.1, True)):
        trial = copy.deepcopy(net)
        e = np.sqrt(factor * bound * S)  # e^2 / S = factor * bound
        step = trial.learn_one(x, np.array([y_hat + e]))
        assert step.gated == gated and trial.n_gated == int(gated)
        assert not step.grew  # at the centre: d = 0 < E3
