"""Growth: the novelty criteria (4)-(6), allocation of a new neuron (7)-(9), and (14)."""

import numpy as np


def rms_error(squared_norms, count):
    """Sliding rms error e_rms of (5) over the last M squared error norms.

    ``squared_norms`` is a ring buffer of length M holding ||e_j||^2; ``count`` is how many
    values were ever pushed. Before M samples exist the mean is over those seen so far
    (PAPER-NOTES 7).

    >>> rms_error(np.array([4.0, 0.0, 0.0]), 1)
    2.0
    """
    k = min(count, squared_norms.shape[0])
    return float(np.sqrt(np.sum(squared_norms[:k]) / k))  # (5)


def distance_threshold_at(k, constant, distance_max, distance_min, distance_decay):
    """E3 at sample k: the paper's constant, or MRAN's max(eps_max decay^k, eps_min).

    ``distance_decay=None`` selects the constant.

    >>> distance_threshold_at(2, 0.3, 2.0, 0.5, 0.5)
    0.5
    """
    if distance_decay is None:
        return constant
    return max(distance_max * distance_decay**k, distance_min)


def nearest_center(x, centers):
    """Index r and distance d(k) = ||chi - c_r|| of (6); ``(-1, inf)`` with no neurons.

    >>> nearest_center(np.array([0.0]), np.array([[3.0], [-1.0]]))
    (1, 1.0)
    """
    if centers.shape[0] == 0:
        return -1, np.inf
    d2 = np.sum((x - centers) ** 2, axis=1)
    r = int(np.argmin(d2))
    return r, float(np.sqrt(d2[r]))


def is_novel(error_norm, e_rms, distance, error_threshold, rms_threshold, distance_threshold):
    """All three growth criteria (4), (5), (6) hold.

    >>> is_novel(1.0, 1.0, np.inf, 0.5, 0.5, 0.3)
    True
    """
    return bool(
        error_norm > error_threshold  # (4)
        and e_rms > rms_threshold  # (5)
        and distance > distance_threshold  # (6)
    )


def allocate(x, error, distance, overlap, distance_threshold, width_floor):
    """Parameters of the new neuron: ``(lambda, c, beta)`` of (7)-(9).

    With no neuron yet (``distance`` infinite) the width is gamma * E3 (PAPER-NOTES 7;
    MRAN uses eps_max). The width never goes below ``width_floor``.

    >>> allocate(np.array([1.0]), np.array([0.5]), 2.0, 0.4, 0.3, 1e-6)
    (array([0.5]), array([1.]), 0.8)
    """
    reach = distance if np.isfinite(distance) else distance_threshold
    width = max(overlap * reach, width_floor)  # (9) beta = gamma ||chi - c_r||
    return error.copy(), x.copy(), width  # (7) lambda = e, (8) c = chi


def enlarge_covariance(P, n_new, p0):
    """(14) P <- blockdiag(P, p0 I) for ``n_new`` new parameters.

    >>> enlarge_covariance(np.eye(1), 2, 0.2)
    array([[1. , 0. , 0. ],
           [0. , 0.2, 0. ],
           [0. , 0. , 0.2]])
    """
    nu = P.shape[0]
    out = np.zeros((nu + n_new, nu + n_new))
    out[:nu, :nu] = P
    out[nu:, nu:] = p0 * np.eye(n_new)  # (14)
    return out
