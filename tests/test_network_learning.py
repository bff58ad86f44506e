"""Learning works: Hermite and Mackey-Glass benchmarks with the paper's Table I settings.

Settings: ``EMRANConfig.paper()`` unchanged (E1 = 4e-4, E2 = 3e-4, E3 = 0.3, M = 48,
delta = 3e-3, xi = 100, gamma = 0.4, p0 = 0.2, sigma_v^2(0) = 1e-3, sigma_eta^2(0) = 8e-3,
l_v = l_eta = 50, winner strategy, AEKF), one pass over the training data, numba backend.
"""

import numpy as np

from emran import EMRAN, EMRANConfig


def hermite(x):
    return 1.1 * (1.0 - x + 2.0 * x**2) * np.exp(-(x**2) / 2.0)


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_hermite_one_pass():
    rng = np.random.default_rng(2)
    X, Xt = rng.uniform(-4.0, 4.0, (2000, 1)), rng.uniform(-4.0, 4.0, (1000, 1))
    net = EMRAN(1, 1, EMRANConfig.paper(), seed=0).partial_fit(X, hermite(X))
    assert net.n_neurons <= 40
    assert rmse(net.predict(Xt), hermite(Xt)) <= 0.05


def mackey_glass(n_samples, tau=17.0, h=0.1, x0=1.2, discard=1000):
    """Samples at unit time of dx/dt = 0.2 x(t-tau) / (1 + x(t-tau)^10) - 0.1 x(t), by RK4.

    The delayed value at the half step is the mean of its two grid neighbours.
    """
    d, per = round(tau / h), round(1.0 / h)
    total = (n_samples + discard) * per
    x = np.empty(total + d + 1)
    x[: d + 1] = x0

    def f(xt, xd):
        return 0.2 * xd / (1.0 + xd**10) - 0.1 * xt

    for i in range(d, total + d):
        xd0, xd1 = x[i - d], x[i - d + 1]
        xdm = 0.5 * (xd0 + xd1)
        k1 = f(x[i], xd0)
        k2 = f(x[i] + 0.5 * h * k1, xdm)
        k3 = f(x[i] + 0.5 * h * k2, xdm)
        k4 = f(x[i] + h * k3, xd1)
        x[i + 1] = x[i] + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x[d::per][discard : discard + n_samples]


def test_mackey_glass_one_pass():
    s = mackey_glass(3000 + 500 + 24)
    t = np.arange(18, s.shape[0] - 6)
    X = np.c_[s[t], s[t - 6], s[t - 12], s[t - 18]]  # x(t), x(t-6), x(t-12), x(t-18)
    Y = s[t + 6][:, None]  # x(t+6)
    net = EMRAN(4, 1, EMRANConfig.paper(), seed=0).partial_fit(X[:3000], Y[:3000])
    assert net.n_neurons <= 60
    assert rmse(net.predict(X[3000:3500]), Y[3000:3500]) <= 0.04
