"""The compiled EMRAN step (the C of ``export/c/emran_net.c``) against the numpy reference,
branch by branch.

Each case drives a C-backend learner and a numpy-backend learner over a short seeded stream
chosen to take some branches of the step, and starts every step of both from the same state, so
that rounding cannot accumulate: the step's result and the whole state after it (every buffer
entry) must agree to a relative 1e-9. The streams revisit a
few places, so growth is decided by the error (4), the rms window (5) and the distance (6) in
turn; with them: the first neuron's width gamma E3, the width floor, the cap, pruning by (15)
and its xi counter, the AEKF windows (20)-(21) as they wrap, the "vb" estimator, the innovation
gate, the linear tail, relative thresholds, the input scale, LMS; then learn_many /
predict_many against the one-row calls, and the error paths (nothing changed).
``tools/mutation.sh c-learner`` runs it for each mutant of the C it tries.
"""

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import _state

TIGHT = dict(prune_window=3, prune_threshold=0.2, rms_window=5, measurement_noise_window=3,
             process_noise_window=4)
SCALE = (2.0, 0.5)

# name: (config, inputs m, outputs n)
CASES = {
    # winner EMRAN with short windows that wrap, a width floor that binds, a cap, input scale
    "winner-floor-cap": (EMRANConfig.paper(width_floor=0.25, overlap=0.1, max_neurons=3,
                                           input_scale=SCALE, **TIGHT), 2, 2),
    "winner-ekf": (EMRANConfig.paper(adaptive=False, input_scale=SCALE, **TIGHT), 2, 1),
    "winner-vb-tail": (EMRANConfig.paper(noise_estimator="vb", linear_tail=True,
                                         input_scale=SCALE, **TIGHT), 2, 2),
    "full-aekf-floor": (EMRANConfig.mran(adaptive=True, width_floor=0.25, overlap=0.1,
                                         max_neurons=4, input_scale=SCALE, **TIGHT), 2, 2),
    "full-vb-tail-relative": (EMRANConfig.mran(adaptive=True, noise_estimator="vb",
                                               linear_tail=True, relative_thresholds=True,
                                               scale_window=10, error_threshold=0.5,
                                               rms_threshold=0.3, distance_min=0.05,
                                               **TIGHT), 2, 2),
    "winner-relative-windowed": (EMRANConfig.paper(relative_thresholds=True, scale_window=8,
                                                   error_threshold=0.5, rms_threshold=0.3,
                                                   distance_decay=0.98, distance_max=0.6,
                                                   distance_min=0.1, **TIGHT), 1, 2),
    "winner-gated": (EMRANConfig.paper(gate_probability=0.6, gate_patience=2, **TIGHT), 2, 2),
    "full-gated-tail": (EMRANConfig.mran(adaptive=True, gate_probability=0.6, gate_patience=2,
                                         linear_tail=True, **TIGHT), 2, 1),
    "vb-gated": (EMRANConfig.paper(noise_estimator="vb", gate_probability=0.6,
                                   gate_patience=3, **TIGHT), 1, 1),
    "lms-tail": (EMRANConfig.ran(linear_tail=True, input_scale=SCALE, max_neurons=4,
                                 pruning=True, **TIGHT), 2, 2),
    "lms-winner": (EMRANConfig.ran(winner_only=True, input_scale=SCALE, **TIGHT), 2, 1),
    # three outputs: a 3 x 3 S, whose Cholesky factor has a row below the first two (with
    # n <= 2 the factor's inner sums over earlier columns never run)
    "winner-aekf-three": (EMRANConfig.paper(input_scale=SCALE, **TIGHT), 2, 3),
    "vb-gated-three": (EMRANConfig.paper(noise_estimator="vb", gate_probability=0.6,
                                         gate_patience=2, **TIGHT), 2, 3),
    "full-aekf-three": (EMRANConfig.mran(adaptive=True, max_neurons=4, **TIGHT), 2, 3),
    # the quadratic tail (PAPER-NOTES 38): its products in H, in the prediction and in every
    # covariance layout of the tail (one block, the joint output block, one block per output,
    # the full P), with three inputs so that f has products of distinct inputs on the scale
    "quadratic-winner-vb": (EMRANConfig.paper(noise_estimator="vb", linear_tail=True,
                                              tail_degree=2, **TIGHT), 3, 2),
    "quadratic-trajectory": (EMRANConfig.trajectory(tail_degree=2, max_neurons=6,
                                                    input_scale=(2.0, 0.5, 1.5), **TIGHT), 3, 1),
    "quadratic-per-output": (EMRANConfig.online(tail_per_output=True, tail_degree=2,
                                                **TIGHT), 3, 3),
    "quadratic-full-gated": (EMRANConfig.mran(adaptive=True, linear_tail=True, tail_degree=2,
                                              gate_probability=0.6, gate_patience=2,
                                              max_neurons=4, **TIGHT), 3, 2),
    "quadratic-lms": (EMRANConfig.ran(linear_tail=True, tail_degree=2, max_neurons=4,
                                      learning_rate=0.01, **TIGHT), 3, 1),
}


def stream(seed, N, m, n, outliers=True):
    """Inputs that revisit a few places (growth refused by distance, low neurons pruned) with a
    smooth target, a run of one repeated input, and (optionally) a few large outliers for the
    gate."""
    rng = np.random.default_rng(seed)
    anchors = rng.uniform(-1.5, 1.5, (5, m))
    X = anchors[rng.integers(0, 5, N)] + 0.05 * rng.normal(size=(N, m))
    X[N // 3 : N // 3 + 8] = X[N // 3]
    phase = np.arange(n)
    Y = np.sin(X.sum(axis=1)[:, None] + phase) + 0.02 * rng.normal(size=(N, n))
    if outliers:
        Y[rng.choice(np.arange(10, N), 4, replace=False)] += 30.0
    return X, Y


def assert_step_agrees(fast, ref, x, y):
    """One step of both learners from ref's state: equal results and equal state after it."""
    fs, ist = fast.kernel_buffers()
    fs_ref, ist_ref = ref.kernel_buffers()
    fs[:], ist[:] = fs_ref, ist_ref
    s_ref, s_fast = ref.learn_one(x, y), fast.learn_one(x, y)
    assert (s_fast.grew, s_fast.pruned, s_fast.n_neurons, s_fast.gated) == (
        s_ref.grew, s_ref.pruned, s_ref.n_neurons, s_ref.gated)
    np.testing.assert_allclose(s_fast.prediction, s_ref.prediction, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(s_fast.error, s_ref.error, rtol=1e-9, atol=1e-12)
    fs, ist = fast.kernel_buffers()
    fs_ref, ist_ref = ref.kernel_buffers()
    np.testing.assert_array_equal(ist, ist_ref)
    end = fs_ref.size  # the whole state
    np.testing.assert_allclose(fs[:end], fs_ref[:end], rtol=1e-9, atol=1e-12)
    probe = x + 0.1
    np.testing.assert_allclose(fast.predict_one(probe), ref.predict_one(probe), rtol=1e-9,
                               atol=1e-12)
    return s_ref


@pytest.mark.parametrize("name", list(CASES))
def test_the_compiled_step_equals_the_reference_step_by_step(name):
    cfg, m, n = CASES[name]
    fast, ref = EMRAN(m, n, cfg, backend="c"), EMRAN(m, n, cfg, backend="numpy")
    X, Y = stream(sum(map(ord, name)), 70, m, n, outliers=cfg.gate_probability is not None)
    grew = pruned = gated = updates = 0
    for x, y in zip(X, Y, strict=True):
        step = assert_step_agrees(fast, ref, x, y)
        grew += step.grew
        pruned += step.pruned
        gated += step.gated
        updates += not (step.grew or step.gated)
    # the stream took the branches it is there for
    assert grew >= 2 and updates >= 10
    assert pruned >= 1 or not cfg.pruning
    assert gated >= 1 or cfg.gate_probability is None
    if cfg.max_neurons is not None:
        assert ref.n_neurons <= cfg.max_neurons


def test_unbounded_growth_past_the_initial_capacity_agrees():
    """Inputs that never repeat grow a neuron every sample, past the 16 allocated at first."""
    cfg = EMRANConfig.paper(distance_threshold=0.05, pruning=False, **TIGHT)
    fast, ref = EMRAN(1, 1, cfg, backend="c"), EMRAN(1, 1, cfg, backend="numpy")
    X = np.linspace(-3, 3, 40)[:, None]
    Y = 5.0 * np.sin(3 * X)
    for x, y in zip(X, Y, strict=True):
        assert_step_agrees(fast, ref, x, y)
    assert ref.n_neurons > 16


@pytest.mark.parametrize("name", ["winner-floor-cap", "full-vb-tail-relative", "winner-gated",
                                  "lms-tail"])
def test_learn_many_and_predict_many_equal_the_one_row_calls(name):
    cfg, m, n = CASES[name]
    X, Y = stream(5, 60, m, n)
    loop, batch = EMRAN(m, n, cfg), EMRAN(m, n, cfg)
    steps = [loop.learn_one(x, y) for x, y in zip(X, Y, strict=True)]
    result = batch.learn_many(X, Y)
    np.testing.assert_array_equal(result.predictions, [s.prediction for s in steps])
    np.testing.assert_array_equal(result.errors, [s.error for s in steps])
    for field in ("grew", "pruned", "n_neurons", "gated"):
        np.testing.assert_array_equal(getattr(result, field), [getattr(s, field) for s in steps])
    for a, b in zip(loop.kernel_buffers(), batch.kernel_buffers(), strict=True):
        np.testing.assert_array_equal(a, b)
    probes = X[:7] + 0.1
    np.testing.assert_array_equal(batch.predict_many(probes),
                                  [loop.predict_one(p) for p in probes])


def test_learn_many_grows_past_the_initial_capacity_as_the_loop_does():
    cfg = EMRANConfig.paper(distance_threshold=0.05, pruning=False)
    X = np.linspace(-3, 3, 40)[:, None]
    Y = 5.0 * np.sin(3 * X)
    loop, batch = EMRAN(1, 1, cfg), EMRAN(1, 1, cfg)
    for x, y in zip(X, Y, strict=True):
        loop.learn_one(x, y)
    result = batch.learn_many(X, Y)
    assert result.n_neurons[-1] == loop.n_neurons > 16
    np.testing.assert_array_equal(batch.weights, loop.weights)
    np.testing.assert_array_equal(batch.predict_many(X), loop.predict_many(X))


def _poisoned(cfg, backend):
    """A learner whose covariance is made indefinite, so that the next update's S cannot be
    factored (S = R + H^T P H < 0)."""
    X, Y = stream(2, 40, 2, 2, outliers=False)
    net = EMRAN(2, 2, cfg, backend=backend).partial_fit(X, Y)
    fs, ist = net.kernel_buffers()
    start, end = int(ist[_state.OFF_P0]), int(ist[_state.OFF_ERR])  # P_lambda0, blocks, full P
    fs[start:end] = -100.0 * np.abs(fs[start:end])
    return net


@pytest.mark.parametrize("name", ["winner-floor-cap", "winner-ekf", "winner-vb-tail",
                                  "full-aekf-floor", "full-vb-tail-relative", "winner-gated"])
def test_a_step_that_cannot_factor_S_changes_nothing_on_either_backend(name):
    cfg, _, _ = CASES[name]
    cfg = cfg.replace(input_scale=None, gate_probability=None)
    for backend in ("c", "numpy"):
        net = _poisoned(cfg, backend)
        fs, ist = net.kernel_buffers()
        before = fs[: fs.size].copy(), ist.copy()
        x = net.centers[0] * np.ones(2)  # on a centre: an update, not a growth
        with pytest.raises(ArithmeticError, match="state is unchanged"):
            net.learn_one(x, net.predict_one(x) + 1e-3)
        np.testing.assert_array_equal(fs[: fs.size], before[0])
        np.testing.assert_array_equal(ist, before[1])
        # learn_many stops at the row, names it, and keeps the rows before it
        X = np.stack([x + 5.0, x])  # the first row grows a neuron (far from every centre)
        with pytest.raises(ArithmeticError, match="row 1"):
            net.learn_many(X, np.zeros((2, 2)))
        assert net.n_neurons == before[1][_state.N_NEURONS] + 1


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_an_error_whose_square_overflows_changes_nothing(backend):
    cfg, m, n = CASES["winner-floor-cap"]
    X, Y = stream(3, 30, m, n, outliers=False)
    net = EMRAN(m, n, cfg, backend=backend).partial_fit(X, Y)
    fs, ist = net.kernel_buffers()
    before = fs[: fs.size].copy(), ist.copy()
    with pytest.raises(ValueError, match="overflows"):
        net.learn_one(X[0], np.array([1e160, 0.0]))
    np.testing.assert_array_equal(fs[: fs.size], before[0])
    np.testing.assert_array_equal(ist, before[1])
    with pytest.raises(ValueError, match="y must contain only finite"):
        net.learn_one(X[0], np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="x must contain only finite"):
        net.learn_one(np.array([np.inf, 0.0]), Y[0])
    with pytest.raises(ValueError, match="x must contain only finite"):
        net.predict_one(np.array([0.0, np.nan]))
    np.testing.assert_array_equal(ist, before[1])


@pytest.mark.parametrize("winner_only", [True, False])
def test_inputs_far_from_every_centre_leave_every_neuron_low(winner_only):
    """Far from every centre every phi_z underflows to 0, so every output's peak |o_zi| is 0:
    by (15) read as 0 / 0 := 0 every neuron is low, and at the cap (no growth) all of them are
    pruned after xi such samples."""
    cfg = EMRANConfig.paper(max_neurons=3, winner_only=winner_only, **TIGHT)
    fast, ref = EMRAN(2, 1, cfg, backend="c"), EMRAN(2, 1, cfg, backend="numpy")
    X, Y = stream(11, 30, 2, 1, outliers=False)
    X[20:] = 50.0
    for x, y in zip(X[:20], Y[:20], strict=True):
        assert_step_agrees(fast, ref, x, y)
    assert ref.n_neurons == 3
    pruned = sum(assert_step_agrees(fast, ref, x, y).pruned for x, y in zip(X[20:], Y[20:],
                                                                            strict=True))
    assert pruned == 3


def test_many_neurons_and_inputs_cross_the_groups_the_c_forms_activations_in():
    """The C forms the activations of (3) four neurons at a time, and a prediction's in groups
    of 32 neurons from its inputs scaled 32 at a time (export/c/emran_net.c): 37 inputs, on
    scales of their own, and a cap of 39 neurons, grown one a sample, cross every group's
    edge and leave a remainder of three. Each step and each prediction is the reference's."""
    rng = np.random.default_rng(11)
    m, n = 37, 2
    X = rng.uniform(-1, 1, (45, m))
    Y = 3 * np.c_[np.sin(X.sum(axis=1)), np.cos(X[:, :5].sum(axis=1))]
    config = EMRANConfig.paper(max_neurons=39, input_scale=tuple(np.linspace(0.5, 2.0, m)))
    fast, ref = EMRAN(m, n, config, backend="c"), EMRAN(m, n, config, backend="numpy")
    for x, y in zip(X, Y, strict=True):
        assert_step_agrees(fast, ref, x, y)
    assert ref.n_neurons == 39
