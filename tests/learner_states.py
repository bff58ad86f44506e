"""A learner's state as the tests compare it: every array of its buffers, copied."""

import numpy as np
import pytest


def state(net):
    """{name: a copy of each array of ``net``'s state}."""
    return {k: v.copy() for k, v in net.state_arrays().items()}


def assert_same(a, b):
    """Two states (of :func:`state`) hold the same arrays, entry for entry."""
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def assert_an_indefinite_covariance_changes_nothing(net):
    """Make every covariance of ``net`` indefinite (S = R + H^T P H < 0 fails to factor): an
    update on a centre raises ArithmeticError and leaves the state and the counters as they
    were."""
    for P in (net._v["P0"], net._v["Pb"], net._v["Pf"]):
        P[...] = -100.0 * np.abs(P)
    before, ist = state(net), net._is.copy()
    x = net.centers[0]  # on a centre: an update, not a growth
    with pytest.raises(ArithmeticError, match="state is unchanged"):
        net.learn_one(x, net.predict_one(x) + 1e-3)
    assert_same(before, state(net))
    np.testing.assert_array_equal(ist, net._is)


def step_both(c, ref, x, y, rtol_prediction, rtol_state):
    """One sample on the C learner ``c`` from the numpy reference ``ref``'s state: the C's
    result and state are the reference's, to the given relative tolerances."""
    if c._fs.size != ref._fs.size:  # the reference's buffers grew: the C's follow
        c._reallocate(ref._capacity)
    end = ref._fs.size  # the state, not the step's scratch
    c._fs[:end] = ref._fs[:end]
    c._is[:] = ref._is
    a, b = c.learn_one(x, y), ref.learn_one(x, y)
    assert (a.grew, a.gated, a.pruned, a.n_neurons) == (b.grew, b.gated, b.pruned, b.n_neurons)
    np.testing.assert_allclose(a.prediction, b.prediction, rtol=rtol_prediction, atol=1e-12)
    np.testing.assert_array_equal(c._is, ref._is)
    np.testing.assert_allclose(c._fs[:end], ref._fs[:end], rtol=rtol_state, atol=1e-12)
    return a
