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


# --------------------------------------------------------------------------- relative thresholds
# A departure from (4)-(6) (PAPER-NOTES 20, off in the paper): E1 and E2 as multiples of the
# running noise level, E3 as a multiple of the running spread of the inputs.


def update_input_statistics(stats, x, weight):
    """In place: stats = [k, mean (m), variance (m)] of the inputs seen, with sample k + 1.

    Exponentially weighted with the weight w = max(1 / (k + 1), ``weight``): the plain mean
    and (population) variance until 1 / ``weight`` samples are seen, then a running window of
    about that length. d = x - mean; mean += w d; var = (1 - w) (var + w d^2).

    >>> s = np.zeros(3)
    >>> update_input_statistics(s, np.array([1.0]), 0.01)
    >>> update_input_statistics(s, np.array([3.0]), 0.01)
    >>> s  # two samples: mean 2, variance 1
    array([2., 2., 1.])
    """
    m = x.shape[0]
    k = stats[0] + 1.0
    w = max(1.0 / k, weight)
    d = x - stats[1 : 1 + m]
    stats[1 : 1 + m] += w * d
    stats[1 + m :] = (1.0 - w) * (stats[1 + m :] + w * d * d)
    stats[0] = k


def relative_thresholds(error_threshold, rms_threshold, distance_threshold, noise, stats):
    """(E1, E2, E3) of (4)-(6) read as multiples: E1 sigma, E2 sigma and E3 s, with
    sigma = sqrt(sum_i r_i) the expected ||e|| of pure noise (``noise`` the diagonal of R)
    and s = sqrt(sum_j var_j) the inputs' running spread (rms distance to their mean).

    >>> relative_thresholds(2.0, 1.0, 0.5, np.array([0.01]), np.array([2.0, 0.0, 4.0]))
    (0.2, 0.1, 1.0)
    """
    m = (stats.shape[0] - 1) // 2
    sigma = float(np.sqrt(np.sum(noise)))
    spread = float(np.sqrt(np.sum(stats[1 + m :])))
    return error_threshold * sigma, rms_threshold * sigma, distance_threshold * spread
