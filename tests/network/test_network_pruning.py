"""The pruning strategy's pure functions, (15) and its bookkeeping, on hand-worked numbers (the
mutation run of the network group found them defended by their doctests only)."""

import warnings

import numpy as np
import pytest

from emran.network.pruning import (
    neurons_to_prune,
    normalized_outputs,
    parameter_indices,
    remove_parameters,
    update_low_counts,
)


def test_normalised_outputs_of_15_by_hand_with_a_silent_output_and_no_warning():
    # outputs (L = 2 neurons, n = 4): |o| / max_z |o| per output; output 2 is silent and
    # output 4 peaks below 1
    outputs = np.array([[2.0, 0.0, -1.0, 0.25],
                        [-4.0, 0.0, 3.0, -0.5]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a division by a zero peak would warn
        with np.errstate(all="raise"):
            got = normalized_outputs(outputs)
    np.testing.assert_array_equal(got, [[0.5, 0.0, 1.0 / 3.0, 0.5], [1.0, 0.0, 1.0, 1.0]])


def test_normalised_outputs_of_no_neurons_are_empty():
    got = normalized_outputs(np.zeros((0, 2)))
    assert got.shape == (0, 2)


@pytest.mark.parametrize("value, expected", [(0.49, 4), (0.5, 0), (0.51, 0)])
def test_a_neuron_is_low_only_strictly_below_delta(value, expected):
    # delta = 0.5: (15) counts a neuron whose every normalised output is < delta
    assert update_low_counts(np.array([3]), np.array([[value, 0.1]]), 0.5)[0] == expected


def test_a_neuron_is_low_only_when_every_output_is():
    counts = update_low_counts(np.array([2, 2, 2]), np.array([[0.1, 0.2], [0.1, 0.9],
                                                             [0.9, 0.9]]), 0.5)
    np.testing.assert_array_equal(counts, [3, 0, 0])


def test_neurons_are_pruned_at_xi_consecutive_lows():
    np.testing.assert_array_equal(neurons_to_prune(np.array([4, 5, 6, 0]), 5), [1, 2])


def test_parameter_blocks_by_hand_with_and_without_a_linear_part():
    # n_inputs = 2, n_outputs = 1: a block is [lambda_z (1), c_z (2), beta_z (1)] = 4 entries
    np.testing.assert_array_equal(parameter_indices(np.array([0, 2]), 4, 1),
                                  [1, 2, 3, 4, 9, 10, 11, 12])  # after lambda_0 (1)
    # with a linear tail lambda_0 + A (1 + 2 = 3 linear parameters) the blocks start at 3
    np.testing.assert_array_equal(parameter_indices(np.array([0, 2]), 4, 3),
                                  [3, 4, 5, 6, 11, 12, 13, 14])
    # n = 2 outputs, m = 1 input: blocks of 4 after lambda_0 (2)
    np.testing.assert_array_equal(parameter_indices(np.array([1]), 4, 2),
                                  [2 + 4, 2 + 5, 2 + 6, 2 + 7])
    # the joint output block (PAPER-NOTES 22): lambda_z (n = 2) of neuron 1 after the linear
    # part of n (1 + m) = 4 with m = 1
    np.testing.assert_array_equal(parameter_indices(np.array([1]), 2, 4), [6, 7])


def test_removing_blocks_keeps_every_other_entry_in_place():
    P = np.arange(25.0).reshape(5, 5)
    got = remove_parameters(P, np.array([1, 3]))
    np.testing.assert_array_equal(got, P[np.ix_([0, 2, 4], [0, 2, 4])])
