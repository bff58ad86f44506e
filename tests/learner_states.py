"""A learner's state as the tests compare it: every array of its buffers, copied."""

import numpy as np


def state(net):
    """{name: a copy of each array of ``net``'s state}."""
    return {k: v.copy() for k, v in net._arrays().items()}


def assert_same(a, b):
    """Two states (of :func:`state`) hold the same arrays, entry for entry."""
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
