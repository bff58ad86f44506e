"""The compiled step with three to seven outputs against the numpy reference: the C sums each
row of P H and of H^T U four columns at a time and then the last one to three side by side,
updates the per-output tail blocks (PAPER-NOTES 31) four rows at a time and packed as upper
triangles, and none of that is reached with the one or two outputs of the other comparisons."""

import copy

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import _state
from learner_states import step_both

PER_OUTPUT_VB = EMRANConfig.online(tail_per_output=True)
PER_OUTPUT_WINDOWED = EMRANConfig.online(tail_per_output=True, noise_estimator="windowed")
FULL = EMRANConfig.paper(winner_only=False, max_neurons=12)
FULL_TAIL_VB = EMRANConfig.paper(winner_only=False, linear_tail=True, noise_estimator="vb",
                                 max_neurons=12)
WINNER = EMRANConfig.paper()
WINNER_VB_GATE = EMRANConfig.paper(noise_estimator="vb", gate_probability=0.99, linear_tail=True)

# (config, n_inputs, n_outputs): every remainder of n modulo 4, and tail blocks of m + 1 = 3 to
# 8 rows (none, one or two groups of four rows, with and without a remainder)
CASES = {
    "per-output-vb-3x3": (PER_OUTPUT_VB, 3, 3),
    "per-output-vb-2x4": (PER_OUTPUT_VB, 2, 4),
    "per-output-vb-5x5": (PER_OUTPUT_VB, 5, 5),
    "per-output-vb-7x7": (PER_OUTPUT_VB, 7, 7),
    "per-output-windowed-3x5": (PER_OUTPUT_WINDOWED, 3, 5),
    "per-output-windowed-4x6": (PER_OUTPUT_WINDOWED, 4, 6),
    "per-output-windowed-6x3": (PER_OUTPUT_WINDOWED, 6, 3),
    "full-2x1": (FULL, 2, 1),
    "full-2x3": (FULL, 2, 3),
    "full-2x4": (FULL, 2, 4),
    "full-2x5": (FULL, 2, 5),
    "full-2x7": (FULL, 2, 7),
    "full-tail-vb-3x6": (FULL_TAIL_VB, 3, 6),
    "winner-2x1": (WINNER, 2, 1),
    "winner-2x3": (WINNER, 2, 3),
    "winner-2x5": (WINNER, 2, 5),
    "winner-vb-gate-3x7": (WINNER_VB_GATE, 3, 7),
}


def stream(seed, N, m, n):
    """Outputs that differ (each its own mix of the inputs), a few outliers."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (N, m))
    mix = rng.normal(size=(m, n))
    Y = np.sin(X @ mix) + 0.3 * X @ rng.normal(size=(m, n)) + 0.02 * rng.normal(size=(N, n))
    Y[rng.random(N) < 0.02] += 6.0
    return X, Y


@pytest.mark.parametrize("name", CASES)
def test_the_c_step_with_many_outputs_is_the_numpy_reference(name):
    config, m, n = CASES[name]
    X, Y = stream(sum(map(ord, name)), 150, m, n)
    c, ref = (EMRAN(m, n, config, backend=b) for b in ("c", "numpy"))
    grew = 0
    for x, y in zip(X, Y, strict=True):
        grew += step_both(c, ref, x, y, rtol_prediction=1e-11, rtol_state=1e-9).grew
    assert grew > 0 and c.n_neurons > 0


@pytest.mark.parametrize("m", [3, 7])
def test_the_per_output_gate_statistic_is_the_reference_at_the_bound(m):
    """The gate's S (its P- H with this step's q, which the update's P+ H does not add) on
    per-output tail blocks of m + 1 = 4 and 8 rows, summed four rows at a time: errors a
    millionth inside and outside the chi-square bound of the reference's e^T S^-1 e are passed
    and gated by the C."""
    n = 3
    config = EMRANConfig.online(tail_per_output=True, gate_probability=0.99)
    assert config.input_scale is None  # xs = x
    X, Y = stream(40 + m, 130, m, n)
    ref = EMRAN(m, n, config, backend="numpy").partial_fit(X[:120], Y[:120])
    assert ref.n_neurons > 0 and ref.process_noise > 0.0
    c = EMRAN(m, n, config, backend="c")
    c._reallocate(ref._capacity)
    c._fs[: ref._fs.size] = ref._fs
    c._is[:] = ref._is
    bound = ref._cfg_f[_state.GATE]
    rng = np.random.default_rng(m)
    for x in X[120:]:
        direction = rng.normal(size=n)
        r = int(np.argmin(((ref._active()[3] - x) ** 2).sum(axis=1)))  # the winner
        nis = ref._innovation_statistic(x, direction, r)
        y_hat = ref.predict_one(x)
        for factor, gated in ((1 - 1e-6, False), (1 + 1e-6, True)):
            for net in (copy.deepcopy(c), copy.deepcopy(ref)):
                step = net.learn_one(x, y_hat + np.sqrt(factor * bound / nis) * direction)
                assert step.gated == gated, (net.backend, factor)
