"""Learn the Hermite function online with the paper's AEKF-EMRAN (Table I settings).

    python examples/learn_hermite.py

One pass over 2000 samples x ~ U[-4, 4] of f(x) = 1.1 (1 - x + 2 x^2) exp(-x^2 / 2), then
the RMSE on 1000 fresh samples and the number of hidden neurons.
"""

import time

import numpy as np

from emran import EMRAN, EMRANConfig
from emran.bench.datasets import hermite


def main(seed=0):
    rng = np.random.default_rng(seed)
    X_train = rng.uniform(-4.0, 4.0, size=(2000, 1))
    X_test = rng.uniform(-4.0, 4.0, size=(1000, 1))
    net = EMRAN(n_inputs=1, n_outputs=1, config=EMRANConfig.paper(), seed=seed)
    start = time.perf_counter()
    grown = pruned = 0
    for x, y in zip(X_train, hermite(X_train), strict=True):
        step = net.learn_one(x, y)
        grown += step.grew
        pruned += step.pruned
    elapsed = time.perf_counter() - start
    rmse = float(np.sqrt(np.mean((net.predict(X_test) - hermite(X_test)) ** 2)))
    print(f"test RMSE {rmse:.4f} with {net.n_neurons} neurons "
          f"({grown} grown, {pruned} pruned) in {elapsed:.2f} s "
          f"(including the first call's compilation)")
    print(f"noise estimates: sigma_v^2 = {net.measurement_noise[0]:.3g}, "
          f"sigma_eta^2 = {net.process_noise:.3g}")
    return rmse


if __name__ == "__main__":
    main()
