"""The RBF forward pass (1)-(3) and the gradient H of (12) (PAPER-NOTES 8)."""

import numpy as np
import pytest

from emran.network import rbf


def random_network(rng, m, n, L):
    return (rng.normal(size=n), rng.normal(size=(L, n)), rng.normal(size=(L, m)),
            rng.uniform(0.5, 2.0, size=L))


def test_predict_matches_a_direct_sum():
    rng = np.random.default_rng(0)
    bias, W, C, S = random_network(rng, 3, 2, 4)
    x = rng.normal(size=3)
    expected = bias + sum(W[z] * np.exp(-np.sum((x - C[z]) ** 2) / S[z] ** 2) for z in range(4))
    np.testing.assert_allclose(rbf.predict(x, bias, W, C, S), expected, rtol=1e-14)
    np.testing.assert_allclose(rbf.unit_outputs(x, W, C, S).sum(0) + bias, expected, rtol=1e-14)


@pytest.mark.parametrize("degree", [0, 1, 2])  # no tail, the linear tail, the quadratic one
@pytest.mark.parametrize("case", range(12))
def test_gradient_matches_central_differences(case, degree):
    rng = np.random.default_rng(case)
    m, n, L = rng.integers(1, 7), rng.integers(1, 7), rng.integers(1, 5)
    bias, W, C, S = random_network(rng, m, n, L)
    tail = rbf.tail_inputs(m, degree) if degree else 0
    A = rng.normal(size=(n, tail)) if tail else None
    x = C[0] + 0.5 * rng.normal(size=m)  # near a centre, so every block matters
    w = rbf.pack_parameters(bias, W, C, S, A)
    H = rbf.parameter_gradient(x, W, C, S, tail)
    assert H.shape == (n * (1 + tail) + L * (n + m + 1), n)
    h = 1e-6
    for j in range(w.shape[0]):
        wp, wm = w.copy(), w.copy()
        wp[j] += h
        wm[j] -= h
        fd = (rbf.predict(x, *rbf.unpack_parameters(wp, m, n, tail))
              - rbf.predict(x, *rbf.unpack_parameters(wm, m, n, tail))) / (2 * h)
        np.testing.assert_allclose(H[j], fd, rtol=1e-6, atol=1e-8)


def test_the_quadratic_tails_inputs_are_the_inputs_then_their_products_by_hand():
    x = np.array([2.0, -3.0, 5.0])
    expected = [2.0, -3.0, 5.0, 4.0, -6.0, 10.0, 9.0, -15.0, 25.0]  # x, x0 x0, x0 x1, ...
    np.testing.assert_array_equal(rbf.tail_features(x, 9), expected)
    np.testing.assert_array_equal(rbf.tail_features(x, 3), x)
    A = np.arange(9.0)[None, :]
    assert rbf.predict(x, np.array([1.0]), np.zeros((0, 1)), np.zeros((0, 3)), np.zeros(0),
                       tail=A)[0] == 1.0 + A[0] @ np.array(expected)


def test_neuron_gradient_is_the_block_of_the_full_gradient():
    rng = np.random.default_rng(1)
    bias, W, C, S = random_network(rng, 2, 3, 3)
    x = rng.normal(size=2)
    H = rbf.parameter_gradient(x, W, C, S)
    b = rbf.block_size(2, 3)
    np.testing.assert_array_equal(H[3 + b : 3 + 2 * b], rbf.neuron_gradient(x, W[1], C[1], S[1]))


def test_pack_unpack_round_trip():
    rng = np.random.default_rng(3)
    parts = random_network(rng, 2, 3, 4)
    w = rbf.pack_parameters(*parts)
    *got, A = rbf.unpack_parameters(w, 2, 3)
    assert A is None
    for a, b in zip(got, parts, strict=True):
        np.testing.assert_array_equal(a, b)
    tail = rng.normal(size=(3, 2))
    w = rbf.pack_parameters(*parts, tail)
    assert w.shape == (3 + 6 + 4 * 6,)
    for a, b in zip(rbf.unpack_parameters(w, 2, 3, True), (*parts, tail), strict=True):
        np.testing.assert_array_equal(a, b)
