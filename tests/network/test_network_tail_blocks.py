"""The linear tail's covariance one block per output (``tail_per_output``, PAPER-NOTES 31)."""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import rbf

BACKENDS = ["c", "numpy"]  # the per-output tail blocks are format 5: no C


def stream(seed, N, m, n):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (N, m))
    Y = X @ rng.normal(size=(m, n)) + np.sin(2 * X[:, :1]) + 0.05 * rng.normal(size=(N, n))
    return X, Y


def linear_covariance(net):
    return net._v["P0"][: net._nl, : net._nl]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("estimator", ["vb", "windowed"])
def test_without_units_the_per_output_blocks_are_the_joint_filter(backend, estimator):
    """No unit is ever grown (E1 out of reach): output i's linear part enters y_i alone and R
    is diagonal, so the joint block's filter keeps P block-diagonal by output itself and the
    per-output filter, which never computes the cross terms, learns the same numbers."""
    X, Y = stream(0, 400, 3, 3)
    cfg = EMRANConfig.online(noise_estimator=estimator, error_threshold=1e12)
    joint = EMRAN(3, 3, cfg, backend=backend).partial_fit(X, Y)
    blocks = EMRAN(3, 3, cfg.replace(tail_per_output=True), backend=backend).partial_fit(X, Y)
    assert joint.n_neurons == blocks.n_neurons == 0
    P = linear_covariance(joint)
    # the joint filter's own cross terms between outputs stay at rounding level
    assert np.abs(P[~rbf.same_output(3, 3)]).max() < 1e-12 * np.abs(P).max()
    np.testing.assert_allclose(blocks.tail, joint.tail, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(blocks.bias, joint.bias, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(linear_covariance(blocks), P, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(blocks.measurement_noise, joint.measurement_noise, rtol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_with_units_the_cross_terms_between_outputs_stay_zero(backend):
    """The winner's shared centre and width couple the outputs; the joint filter then grows
    cross terms between outputs' linear parts, the per-output one keeps them at exactly 0."""
    X, Y = stream(1, 600, 2, 4)
    cfg = EMRANConfig.online(tail_per_output=True)
    blocks = EMRAN(2, 4, cfg, backend=backend).partial_fit(X, Y)
    joint = EMRAN(2, 4, cfg.replace(tail_per_output=False), backend=backend).partial_fit(X, Y)
    assert blocks.n_neurons > 0
    cross = ~rbf.same_output(4, 2)
    assert np.abs(linear_covariance(joint)[cross]).max() > 1e-8  # the terms it drops exist
    assert not linear_covariance(blocks)[cross].any()
    for i in range(4):  # each output's block stays symmetric positive definite
        own = np.flatnonzero(rbf.same_output(4, 2)[i])
        Pi = linear_covariance(blocks)[np.ix_(own, own)]
        np.testing.assert_array_equal(Pi, Pi.T)
        assert np.linalg.eigvalsh(Pi).min() > 0
    # dropping the coupling does not cost accuracy on this stream
    Xt, Yt = stream(2, 300, 2, 4)
    err = [np.mean((net.predict(Xt) - Yt) ** 2) for net in (blocks, joint)]
    assert err[0] < 1.5 * err[1]


def test_one_output_is_one_block_and_the_same_learner():
    """With one output the linear part is one block either way: the same learner, to
    rounding (the block's update is written as its rank-one form)."""
    X, Y = stream(3, 500, 4, 1)
    cfg = EMRANConfig.online()
    a = EMRAN(4, 1, cfg).partial_fit(X, Y)
    b = EMRAN(4, 1, cfg.replace(tail_per_output=True)).partial_fit(X, Y)
    assert a.n_neurons == b.n_neurons > 0
    for key in ("linear", "weights", "centers", "widths", "P0", "Pb", "vb"):
        np.testing.assert_allclose(a._v[key], b._v[key], rtol=1e-8, atol=1e-12, err_msg=key)


def test_the_gate_reads_the_same_blocks_as_the_update():
    """The gate's S must be the update's: a gated per-output learner agrees across backends."""
    X, Y = stream(4, 500, 2, 3)
    Y[250:260] += 30.0  # outliers the gate rejects
    cfg = EMRANConfig.online(tail_per_output=True, gate_probability=0.999)
    a = EMRAN(2, 3, cfg, backend="c").partial_fit(X, Y)
    b = EMRAN(2, 3, cfg, backend="numpy").partial_fit(X, Y)
    assert a.n_gated == b.n_gated > 0
    np.testing.assert_allclose(a.predict(X[:50]), b.predict(X[:50]), rtol=1e-8, atol=1e-10)

