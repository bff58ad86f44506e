"""The library peers and the standardised EMRAN as the estimators of ``emran conditions``
(issue 24, part 2); the time-delay family's are tested with emran.control
(tests/control/test_control_disturbance_estimators.py)."""

import numpy as np
import pytest

from estimator_protocol import chi, protocol


@pytest.mark.parametrize("name", ["RBF-ELM", "OS-ELM"])
def test_an_elm_peer_learns_each_output_of_n_through_the_protocol(name):
    """One library learner per output of n (PerOutput): each learns its own output, and one
    that is not ready yet (OS-ELM buffering its first block) estimates 0, not garbage."""
    from emran.bench.accuracy import PerOutput
    from emran.experiments.conditions import peer_learner

    target = np.array([0.02, -0.05])
    domain = np.stack([np.r_[-np.ones(4), target - 0.1], np.r_[np.ones(4), target + 0.1]])
    estimator = PerOutput(peer_learner(name), {"n_hidden": 25}, 2, domain)
    assert len(estimator.models) == 2
    first = estimator.predict_one(chi(target))
    if name == "OS-ELM":
        np.testing.assert_array_equal(first, 0.0)
    estimates = protocol(estimator, lambda k: target, 300)
    assert np.all(np.isfinite(estimates))
    np.testing.assert_allclose(estimates[-1], target, rtol=0.1)


def test_the_standardised_emran_learns_an_uncertainty_of_order_1e_3():
    """n(k) of order 1e-3 rad/s, the case PAPER-NOTES 29 is about: behind Standardized the
    preset estimates it within 5 % after its warm-up; before it, the running mean."""
    from types import SimpleNamespace

    from emran.experiments.conditions import STANDARDISED_WARMUP, make_estimator
    from emran.network import Standardized

    estimator = make_estimator("EMRAN (standardised)", {}, SimpleNamespace(n=2), None, 0.01, 0)
    assert isinstance(estimator, Standardized) and estimator.warmup == STANDARDISED_WARMUP
    rng = np.random.default_rng(0)
    n_of = lambda k: np.array([1e-3, -2e-3]) * (1 + 0.01 * np.sin(0.1 * k))  # noqa: E731
    states = rng.uniform(-1, 1, size=(700, 4))
    estimates = []
    for k in range(1, 700):
        estimator.learn_one(np.r_[states[k - 1], n_of(k - 2)], n_of(k - 1))
        estimates.append(estimator.predict_one(np.r_[states[k], n_of(k - 1)]))
    assert estimator.ready
    np.testing.assert_allclose(estimates[-1], n_of(699), rtol=0.05)
