"""Learning works: Hermite and Mackey-Glass benchmarks with the paper's Table I settings.

Settings: ``EMRANConfig.paper()`` unchanged (E1 = 4e-4, E2 = 3e-4, E3 = 0.3, M = 48,
delta = 3e-3, xi = 100, gamma = 0.4, p0 = 0.2, sigma_v^2(0) = 1e-3, sigma_eta^2(0) = 8e-3,
l_v = l_eta = 50, winner strategy, AEKF), one pass over the training data, numba backend.
The data come from :mod:`emran.bench.datasets`, the one definition the benchmarks use too.
"""

import numpy as np

from emran import EMRAN, EMRANConfig
from emran.bench.datasets import hermite_problem, mackey_glass_problem


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_hermite_one_pass():
    """2000 samples, x uniform in [-4, 4]: test RMSE <= 0.05 with at most 40 neurons."""
    p = hermite_problem(2000, 1000, seed=2)
    net = EMRAN(1, 1, EMRANConfig.paper(), seed=0).partial_fit(p.X, p.Y)
    assert net.n_neurons <= 40
    assert rmse(net.predict(p.X_test), p.Y_test) <= 0.05


def test_mackey_glass_one_pass():
    """tau = 17 (RK4, step 0.1), x(t+6) from x(t), x(t-6), x(t-12), x(t-18); 3000 training
    and 500 test samples: test RMSE <= 0.04 with at most 60 neurons."""
    p = mackey_glass_problem(3000, 500)
    net = EMRAN(4, 1, EMRANConfig.paper(), seed=0).partial_fit(p.X, p.Y)
    assert net.n_neurons <= 60
    assert rmse(net.predict(p.X_test), p.Y_test) <= 0.04
