"""Gaussian RBF network: forward pass (1)-(3) and the gradient H of (12).

Parameters are laid out as the vector w of (10)::

    w = [lambda_0, lambda_1, c_1, beta_1, ..., lambda_L, c_L, beta_L]

so each neuron owns a block of ``n + m + 1`` entries (n outputs, m inputs). With the linear
tail (PAPER-NOTES 19) y = lambda_0 + A f(x) + sum of units, and A (n, mt) follows lambda_0 row by
row: w = [lambda_0, A_1., ..., A_n., lambda_1, c_1, beta_1, ...]. The tail's inputs f(x) are x
(mt = m) or, with the quadratic tail, x and its products x_j x_k, j <= k (mt = m + m (m + 1) / 2,
PAPER-NOTES 38): :func:`tail_features`.
Shapes: ``x`` (m,), ``centers`` (L, m), ``widths`` (L,), ``weights`` (L, n), ``bias`` (n,),
``tail`` (n, mt) or None (no tail). A ``tail`` argument that is not an array is the tail's
width mt (0 or False: no tail; True: the linear tail, mt = m).
"""

import numpy as np


def block_size(n_inputs, n_outputs):
    """Number of parameters of one neuron, ``n + m + 1`` (lambda_z, c_z, beta_z)."""
    return n_outputs + n_inputs + 1


def tail_inputs(n_inputs, degree):
    """mt, the width of the tail's inputs f(chi): m for degree 1, m + m (m + 1) / 2 for 2.

    >>> tail_inputs(3, 1), tail_inputs(3, 2)
    (3, 9)
    """
    return n_inputs if degree == 1 else n_inputs + n_inputs * (n_inputs + 1) // 2


def tail_width(config, n_inputs):
    """mt of ``config``'s tail, 0 without one: an ``EMRANConfig`` or the C library's
    ``emran_net_config`` (both have ``linear_tail`` and ``tail_degree``).

    >>> from emran.network import EMRANConfig
    >>> none, linear = EMRANConfig.paper(), EMRANConfig.paper(linear_tail=True)
    >>> tail_width(none, 3), tail_width(linear, 3), tail_width(linear.replace(tail_degree=2), 3)
    (0, 3, 9)
    """
    return tail_inputs(n_inputs, int(config.tail_degree)) if config.linear_tail else 0


def tail_features(x, width):
    """f(chi), the tail's inputs of a tail ``width`` wide: chi (width m), or chi then its
    products chi_j chi_k for j <= k, row by row of the upper triangle (PAPER-NOTES 38).

    >>> tail_features(np.array([2.0, 3.0]), 5)
    array([2., 3., 4., 6., 9.])
    """
    m = x.shape[0]
    if width == m:
        return x
    j, k = np.triu_indices(m)
    return np.concatenate([x, x[j] * x[k]])


def _width(tail, m):
    """The tail's width mt from a ``tail`` argument that is not an array (see the module)."""
    return m if tail is True else int(tail)


def hidden_outputs(x, centers, widths):
    """Gaussian activations phi_z of (3), shape (L,).

    >>> hidden_outputs(np.array([0.0]), np.array([[0.0], [1.0]]), np.array([1.0, 1.0]))
    array([1.        , 0.36787944])
    """
    d2 = np.sum((x - centers) ** 2, axis=1)  # d_z^2 = ||chi - c_z||^2
    return np.exp(-d2 / widths**2)  # (3) phi_z = exp(-d_z^2 / beta_z^2)


def predict(x, bias, weights, centers, widths, tail=None):
    """Network output y_hat = h(chi) of (1), plus A x with a ``tail``, shape (n,).

    >>> predict(np.array([0.0]), np.array([1.0]), np.array([[2.0]]), np.array([[0.0]]),
    ...         np.array([1.0]))
    array([3.])
    >>> predict(np.array([2.0]), np.array([1.0]), np.zeros((0, 1)), np.zeros((0, 1)),
    ...         np.zeros(0), tail=np.array([[0.5]]))
    array([2.])
    """
    linear = bias if tail is None else bias + tail @ tail_features(x, tail.shape[1])  # + A f(x)
    return linear + hidden_outputs(x, centers, widths) @ weights  # (1)


def unit_outputs(x, weights, centers, widths):
    """Hidden unit outputs o_z = lambda_z phi_z of (2), shape (L, n)."""
    return weights * hidden_outputs(x, centers, widths)[:, None]  # (2)


def neuron_gradient(x, weight, center, width):
    """Block of H for one neuron's parameters [lambda_z, c_z, beta_z], shape (n + m + 1, n).

    Row j, column i is d y_i / d w_j (PAPER-NOTES 8; H is the transpose of the Jacobian).

    >>> neuron_gradient(np.array([1.0]), np.array([2.0]), np.array([0.0]), 1.0).round(4)
    array([[0.3679],
           [1.4715],
           [1.4715]])
    """
    n, m = weight.shape[0], x.shape[0]
    diff = x - center
    d2 = diff @ diff
    phi = np.exp(-d2 / width**2)  # (3)
    G = np.zeros((n + m + 1, n))
    G[:n] = phi * np.eye(n)  # dy/dlambda_z = phi_z I
    G[n : n + m] = np.outer(2.0 * phi / width**2 * diff, weight)  # dy/dc_z
    G[n + m] = weight * (2.0 * phi * d2 / width**3)  # dy/dbeta_z
    return G


def linear_gradient(x, n, tail):
    """Block of H for the linear part [lambda_0, A], shape (l, n): I for lambda_0 and, with the
    ``tail`` (its width), dy_i/dA_ij = f_j(x) (PAPER-NOTES 19, 38).

    >>> linear_gradient(np.array([2.0, 3.0]), 1, True)
    array([[1.],
           [2.],
           [3.]])
    """
    blocks = [np.eye(n)]  # dy/dlambda_0 = I
    if tail:
        f = tail_features(x, _width(tail, x.shape[0]))
        blocks.append(np.kron(np.eye(n), f[:, None]))  # row i mt + j, column i: f_j(x)
    return np.vstack(blocks)


def parameter_gradient(x, weights, centers, widths, tail=False):
    """Gradient H of (12) for the full vector w of (10), shape (l + L (n + m + 1), n), with
    l = n, or n (1 + mt) with the ``tail`` (its width).

    >>> parameter_gradient(np.zeros(1), np.zeros((0, 2)), np.zeros((0, 1)), np.zeros(0))
    array([[1., 0.],
           [0., 1.]])
    """
    n = weights.shape[1]
    blocks = [linear_gradient(x, n, tail)]
    blocks += [neuron_gradient(x, weights[z], centers[z], widths[z]) for z in range(len(widths))]
    return np.vstack(blocks)


def same_output(n_outputs, n_inputs):
    """Mask of the linear part's covariance entries between parameters of one output (the
    per-output blocks of PAPER-NOTES 31), shape (l, l) for [lambda_0, A] with the tail
    (``n_inputs``: its width mt): lambda_0i and A_i (row i of A) belong to output i.

    >>> same_output(2, 1).astype(int)
    array([[1, 0, 1, 0],
           [0, 1, 0, 1],
           [1, 0, 1, 0],
           [0, 1, 0, 1]])
    """
    owner = np.concatenate([np.arange(n_outputs), np.repeat(np.arange(n_outputs), n_inputs)])
    return owner[:, None] == owner[None, :]


def pack_parameters(bias, weights, centers, widths, tail=None):
    """The vector w of (10) from the network's arrays, shape (l + L (n + m + 1),)."""
    blocks = np.hstack([weights, centers, widths[:, None]])
    linear = [bias] if tail is None else [bias, tail.ravel()]
    return np.concatenate([*linear, blocks.ravel()])


def unpack_parameters(w, n_inputs, n_outputs, tail=False):
    """Inverse of :func:`pack_parameters`: ``(bias, weights, centers, widths, A)``, A of shape
    (n, mt), or None without the ``tail`` (its width).

    >>> b, W, C, s, A = unpack_parameters(np.arange(5.0), 2, 1)
    >>> b, W, C, s, A
    (array([0.]), array([[1.]]), array([[2., 3.]]), array([4.]), None)
    """
    n, m = n_outputs, n_inputs
    mt = _width(tail, m)
    nl = n * (1 + mt)
    A = w[n:nl].reshape(n, mt).copy() if tail else None
    blocks = w[nl:].reshape(-1, block_size(m, n))
    return (w[:n].copy(), blocks[:, :n].copy(), blocks[:, n : n + m].copy(),
            blocks[:, n + m].copy(), A)
