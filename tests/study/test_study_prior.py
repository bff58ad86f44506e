"""The prior mean of the network's estimate of n(k) (PAPER-NOTES 24): zero or the time-delay map."""

from types import SimpleNamespace

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.control import DelayResidualEstimator, GuardedEstimator, TimeDelayEstimator
from emran.study import controllers as ctl
from emran.study.closed_loop import DT, run_closed_loop
from emran.study.compiled import compiled_supported, simulate_compiled
from emran.study.run import RunSpec, prepare
from emran.study.settings import shipped


def test_the_time_delay_prior_is_the_tail_started_at_the_time_delay_map():
    """Growth off, constant R, q = 0: the tailed network under the time-delay prior is
    Bayesian linear regression whose prior mean is theta0 = [b = 0, A0 = the map chi ->
    n(k-1)], prior covariance p0 I; its posterior mean, computed here by hand, is
    theta0 + (Z^T Z / r + I / p0)^-1 Z^T (Y - Z theta0) / r (not the zero-prior ridge
    solution, which shrinks A towards 0 instead of towards A0)."""
    rng = np.random.default_rng(5)
    X = rng.uniform(-1.0, 1.0, (150, 6))
    # a target close to the time-delay estimate: n(k) = 0.8 n(k-1) + 0.1 q + noise
    Y = 0.8 * X[:, 4:] + 0.1 * X[:, :2] + 0.01 * rng.normal(size=(150, 2))
    r, p0 = 1e-2, 0.05
    cfg = EMRANConfig.paper(linear_tail=True, adaptive=False, error_threshold=1e9,
                            process_noise0=0.0, measurement_noise0=r, p0=p0)
    est = ctl.with_prior(EMRAN(6, 2, cfg), "time_delay")
    for x, y in zip(X, Y, strict=True):
        est.learn_one(x, y)
    assert est.estimator.n_neurons == 0
    Z = np.c_[np.ones(len(X)), X]
    theta0 = np.zeros((7, 2))
    theta0[5, 0] = theta0[6, 1] = 1.0  # n_hat_i = chi_{4+i}: A0 = [0 0 I]
    theta = theta0 + np.linalg.solve(Z.T @ Z / r + np.eye(7) / p0, Z.T @ (Y - Z @ theta0) / r)
    x_new = rng.uniform(-1.0, 1.0, 6)
    np.testing.assert_allclose(est.predict_one(x_new), np.r_[1.0, x_new] @ theta, rtol=1e-8,
                               atol=1e-10)
    # the learner itself holds the departure from the map
    np.testing.assert_allclose(est.estimator.tail, (theta - theta0)[1:].T, rtol=1e-8,
                               atol=1e-10)
    zero_prior = np.linalg.solve(Z.T @ Z / r + np.eye(7) / p0, Z.T @ Y / r)
    assert not np.allclose(np.r_[1.0, x_new] @ zero_prior, est.predict_one(x_new), atol=1e-4)


def _frozen_network():
    """An EMRAN that grows nothing and whose filter gain is ~1e-300: it never moves off 0."""
    return EMRAN(6, 2, EMRANConfig.paper(adaptive=False, error_threshold=1e9, p0=1e-300,
                                         process_noise0=0.0))


def test_with_the_prior_and_no_learning_the_nn_smc_is_tde_smc():
    """The NN-SMC under the time-delay prior, its network frozen at 0, runs TDE-SMC's loop
    sample for sample (simulate() and the compiled loop alike)."""
    spec = RunSpec("TDE-SMC", scenario="payload", truth={"payload_time": 1.0}, duration=3.0,
                   seed=2)
    params, unc, tde, ref = prepare(spec)
    expected = run_closed_loop(tde, "analytic", params, unc, 2, ref)
    assert type(tde.estimator) is TimeDelayEstimator
    for compiled in (False, True):
        nn = ctl.sliding_mode(tde.model, _bounds_of(tde), DT,
                              estimator=ctl.with_prior(_frozen_network(), "time_delay"))
        assert compiled_supported("analytic", nn)
        got = (simulate_compiled(params, unc, 2, nn, ref, DT) if compiled
               else run_closed_loop(nn, "analytic", params, unc, 2, ref))
        for name in ("q", "u", "n", "n_hat"):
            np.testing.assert_allclose(getattr(got, name), getattr(expected, name), rtol=0,
                                       atol=1e-12, err_msg=name)
    # under the zero prior the same frozen network is the standard SMC: a different loop
    smc = ctl.sliding_mode(tde.model, _bounds_of(tde), DT, estimator=_frozen_network())
    other = run_closed_loop(smc, "analytic", params, unc, 2, ref)
    assert np.abs(other.q - expected.q).max() > 1e-4


def _bounds_of(controller):
    """A ModelBounds-like view of a built controller's sector and limits."""
    return SimpleNamespace(rho_s=controller.rho_s, g_M=controller.g_norm, rho_g=0.0,
                           voltage_limit=controller.voltage_limit)


def test_the_prior_of_each_controller():
    assert ctl.estimate_prior("TDE+NN-SMC", {}) == "time_delay"
    assert ctl.estimate_prior("NN-SMC", {"network": {}}) == "zero"
    assert ctl.estimate_prior("NN-SMC", {"prior": "time_delay"}) == "time_delay"
    assert not ctl.guarded({}) and ctl.guarded({"guarded": True})
    net = EMRAN(6, 2)
    assert ctl.with_prior(net, "zero") is net
    wrapped = ctl.with_prior(net, "time_delay")
    assert type(wrapped) is DelayResidualEstimator and wrapped.estimator is net
    both = ctl.with_prior(net, "time_delay", guard=True)
    assert type(both.estimator) is GuardedEstimator and ctl.network_in(both) is net
    # the shipped NN-SMC's estimate follows its settings, and TDE+NN-SMC's is the delay's
    settings = shipped()["controllers"]["NN-SMC"]["settings"]
    shipped_est = ctl.shipped_estimate(net)
    assert isinstance(shipped_est, DelayResidualEstimator) == (
        ctl.network_prior(settings) == "time_delay")
    assert isinstance(ctl.shipped_estimate(net, residual=True), DelayResidualEstimator)


@pytest.mark.parametrize("call, name", [
    (lambda: ctl.network_prior({"prior": "tde"}), "prior"),
    (lambda: ctl.with_prior(EMRAN(6, 2), None), "prior"),
    (lambda: ctl.estimate_prior("NN-SMC", {"prior": 1}), "prior"),
    (lambda: ctl.guarded({"guarded": "yes"}), "guarded"),
])
def test_an_unknown_prior_is_refused_naming_it(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.parametrize("prior, scenario", [("time_delay", "payload"), ("zero", "disturbance")])
def test_compiled_loop_runs_the_guarded_estimate_as_simulate(prior, scenario, tmp_path):
    """The guard (GuardedEstimator: range bound, the prior after a gated pair) in the
    compiled loop: every sample within 1e-9 of simulate(), and the guard's state and the
    network left as simulate() leaves them."""
    spec = RunSpec("TDE-SMC", scenario=scenario, truth={"payload_time": 1.0}, duration=4.0,
                   seed=4)
    params, unc, tde, ref = prepare(spec)
    config = EMRANConfig.paper(error_threshold=2e-3, rms_threshold=1e-3, max_neurons=8,
                               distance_threshold=0.5, gate_probability=0.99)

    def controller():
        estimate = ctl.with_prior(EMRAN(6, 2, config, seed=1), prior, guard=True)
        return ctl.sliding_mode(tde.model, _bounds_of(tde), DT, estimator=estimate)

    a, b = controller(), controller()
    assert compiled_supported("analytic", b)
    expected = run_closed_loop(a, "analytic", params, unc, 4, ref)
    got = simulate_compiled(params, unc, 4, b, ref, DT)
    for name in ("q", "qd", "u", "sigma_tilde", "n", "n_hat"):
        np.testing.assert_allclose(getattr(got, name), getattr(expected, name), rtol=0,
                                   atol=1e-9, err_msg=name)
    assert np.array_equal(got.n_neurons, expected.n_neurons) and expected.n_neurons.max() > 0
    guards = [_guard(c.estimator) for c in (a, b)]
    assert np.array_equal(guards[0].state, guards[1].state) and guards[0].bound.min() > 0
    assert ctl.network_in(a.estimator).n_gated > 0  # the gated path ran
    for c, name in ((a, "a"), (b, "b")):
        ctl.network_in(c.estimator).save(tmp_path / f"{name}.npz")
    with np.load(tmp_path / "a.npz") as fa, np.load(tmp_path / "b.npz") as fb:
        for key in fa.files:
            assert np.array_equal(fa[key], fb[key]), key


def _guard(estimate):
    return estimate.estimator if isinstance(estimate, DelayResidualEstimator) else estimate


def test_the_prior_and_guard_take_the_joint_count_from_the_network():
    """A 3-joint network (chi of 9, n of 3): an empty guarded network under the time-delay
    prior puts out n(k-1), the last 3 entries of chi (the 2-link arm's count would not fit)."""
    net = EMRAN(9, 3, config=EMRANConfig.paper(), seed=0)
    estimate = ctl.with_prior(net, "time_delay", guard=True)
    chi = np.arange(1.0, 10.0) / 10.0
    np.testing.assert_array_equal(estimate.predict_one(chi), [0.7, 0.8, 0.9])
    assert ctl.network_in(estimate) is net
    assert ctl.with_prior(net, "zero").predict_one(chi).shape == (3,)
