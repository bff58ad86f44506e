"""An estimator of n(k) driven as the sliding mode controller drives it (PAPER-NOTES 3):
the pattern chi(k) of (33) and the order of its calls, for the estimators' tests."""

import numpy as np


def chi(n_prev, n_joints=2):
    """chi(k) = [q(k), u_n(k-1), n(k-1)] with only the last block set."""
    return np.concatenate([np.zeros(2 * n_joints), n_prev])


def protocol(estimator, n_of_k, steps):
    """The controller's order at each sample k >= 1: learn (chi(k-1), n(k-1)), then predict
    from chi(k); returns the estimates n_hat(k), k = 1 .. steps."""
    out = []
    for k in range(1, steps + 1):
        estimator.learn_one(chi(n_of_k(k - 2)), n_of_k(k - 1))
        out.append(estimator.predict_one(chi(n_of_k(k - 1))))
    return np.array(out)
