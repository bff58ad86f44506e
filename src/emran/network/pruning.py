"""Pruning: normalised hidden outputs (15) and the consecutive-low counter over xi samples."""

import numpy as np


def normalized_outputs(unit_outputs):
    """|o_zi| / max_z |o_zi| of (15), shape (L, n).

    The paper prints o_zi / max_z o_zi; outputs may be negative, so absolute values are used
    (PAPER-NOTES 3, as in MRAN). An output i for which every |o_zi| is zero contributes
    nothing, so its normalised values are 0.

    >>> normalized_outputs(np.array([[2.0, 0.0], [-4.0, 0.0]]))
    array([[0.5, 0. ],
           [1. , 0. ]])
    """
    a = np.abs(unit_outputs)
    peak = a.max(axis=0) if a.shape[0] else np.zeros(a.shape[1])
    safe = np.where(peak > 0.0, peak, 1.0)
    return np.where(peak > 0.0, a / safe, 0.0)  # (15)


def update_low_counts(counts, normalized, prune_threshold):
    """Consecutive observations for which every normalised output of a neuron is < delta.

    The counter of a neuron grows by one when all its n normalised outputs are below delta
    and resets to zero otherwise.

    >>> update_low_counts(np.array([3, 3]), np.array([[0.1], [0.9]]), 0.5)
    array([4, 0])
    """
    low = np.all(normalized < prune_threshold, axis=1)
    return np.where(low, counts + 1, 0)


def neurons_to_prune(counts, prune_window):
    """Indices of neurons low for xi consecutive observations.

    >>> neurons_to_prune(np.array([99, 100, 3]), 100)
    array([1])
    """
    return np.flatnonzero(counts >= prune_window)


def parameter_indices(neurons, block, first):
    """Positions of the given neurons' blocks of ``block`` parameters in a vector that holds
    ``first`` others before them: [lambda_z, c_z, beta_z] (n + m + 1) in w of (10), after
    lambda_0 (and A with the linear tail); or lambda_z (n) in the joint output block
    (PAPER-NOTES 22).

    >>> parameter_indices(np.array([1]), 3, 1)
    array([4, 5, 6])
    """
    return (first + block * np.asarray(neurons)[:, None] + np.arange(block)).ravel()


def remove_parameters(P, indices):
    """P without the rows and columns ``indices``; every other entry is kept.

    >>> remove_parameters(np.arange(9.0).reshape(3, 3), np.array([1]))
    array([[0., 2.],
           [6., 8.]])
    """
    keep = np.setdiff1d(np.arange(P.shape[0]), indices)
    return P[np.ix_(keep, keep)]
