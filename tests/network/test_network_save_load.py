"""A saved learner by its file's contract, and the learner's capacity as it grows.

Every refusal of :meth:`EMRAN.load` names the file; every array's shape, finiteness and sign
rule is checked one by one, on its edge (a zero width refused, a zero variance taken); format 1
files read as documented; a loaded learner has the original's capacity and goes on
bit-identically; a failed save leaves nothing behind. A learner that grows past its initial
capacity, in every mode, is the same as one with a larger capacity, and a compiled
caller that calls ``make_room`` leaves the learner as ``learn_one`` does.
"""

import json
import re

import numpy as np
import pytest

import legacy_learners
from emran import EMRAN, EMRANConfig
from emran.network import state_checksum
from emran.network.emran import FIELDS_SINCE, FORMAT_VERSION
from emran.network.kernels import CAPACITY, N_NEURONS, learn

VB = EMRANConfig.paper(noise_estimator="vb")
# thresholds that grow a neuron for nearly every sample of a sweep (the capacity tests)
GROW = dict(error_threshold=0.0, rms_threshold=0.0, distance_threshold=0.04, pruning=False)


def stream(seed, N, m=1, n=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (N, m))
    Y = np.sin(2 * X.sum(1, keepdims=True)) * np.arange(1, n + 1)
    return X, Y


def sweep(N, m=1):
    """Inputs moving steadily across [-3, 3]: a new neuron every few samples."""
    X = np.linspace(-3, 3, N)[:, None] * np.ones(m)
    return X, np.sin(X.sum(1, keepdims=True))


def read(path):
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def write(path, arrays, checksum=True):
    """An archive of ``arrays``, with the checksum recomputed over them unless told not to."""
    arrays = {k: v for k, v in arrays.items() if k != "checksum"}
    if checksum:
        arrays["checksum"] = np.array(state_checksum(arrays))
    np.savez(path, **arrays)
    return path


def state_of(net, folder, name):
    """The learner's state as its saved file holds it (header and checksum aside)."""
    path = folder / f"{name}.npz"
    net.save(path)
    return {k: v for k, v in read(path).items() if k not in ("meta", "checksum")}


def assert_same_arrays(a, b):
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def assert_goes_on_alike(a, b, X, Y):
    for x, y in zip(X, Y, strict=True):
        sa, sb = a.learn_one(x, y), b.learn_one(x, y)
        np.testing.assert_array_equal(sa.prediction, sb.prediction)
        assert (sa.grew, sa.pruned, sa.n_neurons) == (sb.grew, sb.pruned, sb.n_neurons)


@pytest.fixture
def saved(tmp_path):
    net = EMRAN(2, 1, VB, seed=3).partial_fit(*stream(0, 150, m=2))
    net.save(tmp_path / "good.npz")
    return net, tmp_path / "good.npz"


# ------------------------------------------------------------------ refusals name the file
@pytest.mark.parametrize("missing", ["format_version", "checksum"])
def test_a_file_without_its_version_or_its_checksum_is_not_a_learner_file(saved, missing):
    _, good = saved
    arrays = read(good)
    del arrays[missing]
    bad = write(good.with_name("bad.npz"), arrays, checksum=False)
    with pytest.raises(ValueError, match=re.escape(f"{bad} is not an emran learner file")):
        EMRAN.load(bad)


def _bad_version(arrays):
    arrays["format_version"] = np.array("four")


def _bad_header(arrays):
    arrays["meta"] = np.array("{not json")


def _no_widths(arrays):
    del arrays["widths"]


def _no_counters(arrays):
    del arrays["counters"]


def _float_counters(arrays):
    arrays["counters"] = arrays["counters"].astype(float)


@pytest.mark.parametrize("change, message", [
    (_bad_version, "format_version must be an integer"),
    (_bad_header, "has an invalid header"),
    (_no_widths, "has no array 'widths'"),
    (_no_counters, "counters must be 7 non-negative integers"),
    (_float_counters, "counters must be 7 non-negative integers"),
])
def test_each_refusal_names_the_file_and_what_is_wrong(saved, change, message):
    _, good = saved
    arrays = read(good)
    change(arrays)
    bad = write(good.with_name("bad.npz"), arrays)
    with pytest.raises(ValueError, match=re.escape(f"{bad}") + ".*" + re.escape(message)):
        EMRAN.load(bad)


def test_an_archive_holding_a_pickled_object_is_refused_unread(saved):
    """np.load with allow_pickle=False: an object array is never unpickled (it could run
    code); the file is refused as unreadable, not read and then found altered."""
    _, good = saved
    arrays = read(good)
    arrays["extra"] = np.array([{"a": 1}], dtype=object)
    bad = good.with_name("bad.npz")
    np.savez(bad, **arrays)  # numpy pickles object arrays when it writes them
    with pytest.raises(ValueError, match=re.escape(f"{bad} is not a readable emran learner")):
        EMRAN.load(bad)


def test_a_file_with_more_neurons_than_max_neurons_is_refused_and_one_at_it_loads(tmp_path):
    config = EMRANConfig.paper(max_neurons=3, **GROW)
    net = EMRAN(1, 1, config).partial_fit(*sweep(30))
    assert net.n_neurons == 3
    net.save(tmp_path / "full.npz")
    loaded = EMRAN.load(tmp_path / "full.npz")
    assert loaded.n_neurons == 3
    arrays = read(tmp_path / "full.npz")
    meta = json.loads(str(arrays["meta"]))
    meta["parts"]["network"]["max_neurons"] = 2
    arrays["meta"] = np.array(json.dumps(meta))
    bad = write(tmp_path / "bad.npz", arrays)
    with pytest.raises(ValueError, match=re.escape(f"{bad}: 3 neurons exceed the config's "
                                                   "max_neurons 2")):
        EMRAN.load(bad)


# ------------------------------------------------------------------ each array's rules
def _vb_learner(tmp_path):
    return EMRAN(1, 1, VB).partial_fit(*stream(1, 120))


def _windowed_learner(tmp_path):  # the paper's AEKF: its state is the windows of (20)-(21)
    return EMRAN(1, 1, EMRANConfig.paper()).partial_fit(*stream(1, 120))


def _relative_learner(tmp_path):
    return EMRAN(2, 1, EMRANConfig.online()).partial_fit(*stream(2, 200, m=2))


def _mran_learner(tmp_path):
    return EMRAN(1, 2, EMRANConfig.mran(max_neurons=6)).partial_fit(*stream(3, 120, n=2))


def _tail_learner(tmp_path):
    return EMRAN(2, 2, EMRANConfig.paper(linear_tail=True)).partial_fit(*stream(4, 120, 2, 2))


# (learner, array, index of the changed entry, new value, accepted?): each rule on its edge.
# vb_state is [alpha, beta (n), u (n), c0, c1, q]: alpha, beta, c0 and q are positive, the
# innovation u and the lag-one moment c1 any sign; input_stats is [count, mean (m), var (m)].
# A width is at least the config's width_floor (1e-6 here, what the learner keeps), so 1e-300
# (whose square underflows: phi = exp(-0 / 0) is NaN) and the subnormal 1e-320 are refused; a
# covariance is symmetric positive definite (issue 26 (4)), so a zero variance is refused too.
WIDTH_FLOOR = EMRANConfig.paper().width_floor
RULES = [
    (_vb_learner, "widths", 0, 0.0, False),
    (_vb_learner, "widths", 0, 1e-300, False),
    (_vb_learner, "widths", 0, 1e-320, False),
    (_vb_learner, "widths", 0, np.nextafter(WIDTH_FLOOR, 0.0), False),
    (_vb_learner, "widths", 0, WIDTH_FLOOR, True),
    (_vb_learner, "low_counts", 0, -1, False),
    (_vb_learner, "low_counts", 0, 0, True),
    (_vb_learner, "error_window", 0, -1e-9, False),
    (_vb_learner, "error_window", 0, 0.0, True),
    (_windowed_learner, "measurement_noise_window", 0, 0.0, False),
    (_windowed_learner, "process_noise_window", 0, -1e-9, False),
    (_windowed_learner, "process_noise_window", 0, 0.0, True),
    (_vb_learner, "vb_state", 0, 0.0, False),
    (_vb_learner, "vb_state", 1, 0.0, False),
    (_vb_learner, "vb_state", 2, -0.5, True),
    (_vb_learner, "vb_state", 3, 0.0, False),
    (_vb_learner, "vb_state", 4, -0.5, True),
    (_vb_learner, "vb_state", 5, 0.0, False),
    (_vb_learner, "P_lambda0", (0, 0), 1e-300, True),
    (_vb_learner, "P_lambda0", (0, 0), 0.0, False),
    (_vb_learner, "P_lambda0", (0, 0), -1e-9, False),
    (_vb_learner, "P_blocks", (0, 1, 1), 0.0, False),
    (_vb_learner, "P_blocks", (0, 2, 2), -1e-9, False),
    (_vb_learner, "P_blocks", (0, 1, 2), 1e-9, True),
    (_vb_learner, "P_blocks", (0, 1, 2), -0.5, False),
    (_mran_learner, "P_full", (3, 3), 0.0, False),
    (_mran_learner, "P_full", (4, 4), -1e-9, False),
    (_mran_learner, "P_full", (3, 3), 1.0, True),  # a larger variance keeps P definite
    (_mran_learner, "P_full", (3, 4), -0.5, False),
    (_tail_learner, "P_lambda0", (0, 1), 1e-9, True),
    (_tail_learner, "P_lambda0", (0, 1), -0.5, False),
    (_vb_learner, "P_blocks", (0, 1, 2), "one side", False),
    (_mran_learner, "P_full", (3, 4), "one side", False),
    (_tail_learner, "tail", (1, 1), -3.0, True),
    (_relative_learner, "input_stats", 0, -1.0, False),
    (_relative_learner, "input_stats", 1, -1.0, True),
    (_relative_learner, "input_stats", 3, -1e-9, False),
    (_relative_learner, "input_stats", 4, -1e-9, False),
    (_relative_learner, "input_stats", 3, 0.0, True),
]


@pytest.mark.parametrize("make, key, index, value, accepted", RULES,
                         ids=[f"{r[1]}{r[2]}={r[3]}" for r in RULES])
def test_each_array_is_held_to_its_sign_rule_on_its_edge(tmp_path, make, key, index, value,
                                                        accepted):
    net = make(tmp_path)
    net.save(tmp_path / "good.npz")
    arrays = read(tmp_path / "good.npz")
    arrays[key] = arrays[key].copy()
    if value == "one side":  # P[i, j] changed, P[j, i] not: not symmetric
        arrays[key][index] *= 1.0 + 1e-12
    else:
        arrays[key][index] = value
    if (key.startswith("P_") and len(np.shape(index)) and index[-2] != index[-1]
            and value != "one side"):
        # an off-diagonal entry of a symmetric matrix (of one block of P_blocks)
        arrays[key][(*index[:-2], index[-1], index[-2])] = value
    bad = write(tmp_path / "changed.npz", arrays)
    if accepted:
        loaded = EMRAN.load(bad)
        np.testing.assert_array_equal(state_of(loaded, tmp_path, "again")[key], arrays[key])
    else:
        kind = {"measurement_noise_window": "positive",
                "vb_state": "positive"}.get(key, "non-negative")
        message = {"widths": f"widths must hold values >= {WIDTH_FLOOR:g}",
                   "P_lambda0": "P_lambda0 must be a symmetric positive semi-definite covariance",
                   "P_blocks": "P_blocks (block 0) must be a symmetric positive semi-definite",
                   "P_full": "P_full must be a symmetric positive semi-definite covariance",
                   }.get(key, f"{key} must hold {kind} values")
        with pytest.raises(ValueError, match=re.escape(f"{bad}: {message}")):
            EMRAN.load(bad)


@pytest.mark.parametrize("key, change, message", [
    ("tail", lambda a: a[:, :1], "tail must be a numeric array of shape (2, 2)"),
    ("input_stats", lambda a: np.r_[a[:1] * np.nan, a[1:]],
     "input_stats must contain only finite values"),
    ("P_blocks", lambda a: a.astype(str), "P_blocks must be a numeric array"),
])
def test_the_later_formats_arrays_are_checked_too(tmp_path, key, change, message):
    make = _tail_learner if key == "tail" else (
        _relative_learner if key == "input_stats" else _vb_learner)
    net = make(tmp_path)
    net.save(tmp_path / "good.npz")
    arrays = read(tmp_path / "good.npz")
    arrays[key] = change(arrays[key])
    bad = write(tmp_path / "bad.npz", arrays)
    with pytest.raises(ValueError, match=re.escape(f"{bad}: {message}")):
        EMRAN.load(bad)


def test_the_checksum_covers_names_dtypes_shapes_and_bytes():
    a = np.arange(6, dtype=np.float64)
    base = state_checksum({"x": a})
    assert state_checksum({"x": a.copy()}) == base
    assert state_checksum({"x": a.view(np.int64)}) != base  # the same bytes, another dtype
    assert state_checksum({"x": a.reshape(2, 3)}) != base  # the same bytes, another shape
    assert state_checksum({"y": a}) != base
    b = a.copy()
    b[5] = np.nextafter(b[5], 10.0)
    assert state_checksum({"x": b}) != base
    assert state_checksum({"x": a, "y": a}) == state_checksum({"y": a, "x": a})


# ------------------------------------------------------------------ formats
@pytest.mark.parametrize("q0, q", [(1e-3, 1e-3), (1e-20, 1e-12 * 0.5), (2.0, 0.5)])
def test_a_new_learner_starts_the_vb_estimator_at_its_prior(tmp_path, q0, q):
    """[alpha, beta (n), u (n), c0, c1, q] of a new learner, as its file holds it: alpha = 1
    and beta = sigma_v^2(0), so that R = beta / alpha starts at sigma_v^2(0); no last
    whitened innovation (u = 0); the drift test's means c0 = 1, c1 = 0 (no correlation
    yet); q = sigma_eta^2(0) held in [max(floor, 1e-12 p0), p0] (PAPER-NOTES 20)."""
    config = VB.replace(measurement_noise0=0.3, process_noise0=q0, p0=0.5,
                        process_noise_floor=0.0)
    net = EMRAN(2, 3, config)
    np.testing.assert_array_equal(net.measurement_noise, [0.3] * 3)
    assert net.process_noise == q
    net.save(tmp_path / "net.npz")
    np.testing.assert_array_equal(read(tmp_path / "net.npz")["vb_state"],
                                  [1.0, 0.3, 0.3, 0.3, 0.0, 0.0, 0.0, 1.0, 0.0, q])


def test_a_format_1_file_reads_with_fresh_gate_counters_and_vb_state(tmp_path):
    """Format 1 saved five counters and no "vb" state (a format 2 file of before format 6,
    cut back): they read as a new learner's, and the learner goes on as the one saved."""
    arrays = read(legacy_learners.FOLDER / "paper.npz")
    assert int(arrays["format_version"]) == 2
    arrays["format_version"] = np.array(1)
    arrays["counters"] = arrays["counters"][:5]
    arrays.pop("vb_state")
    v1 = write(tmp_path / "v1.npz", arrays)
    loaded, v2 = EMRAN.load(v1), EMRAN.load(legacy_learners.FOLDER / "paper.npz")
    again = loaded.state_arrays()
    assert again["counters"].dtype == np.int64
    np.testing.assert_array_equal(again["counters"][5:], [0, 0])
    fresh = EMRAN(2, 1, EMRANConfig.paper()).state_arrays()["vb_state"]
    np.testing.assert_array_equal(again["vb_state"], fresh)  # never used by this config
    assert_same_arrays(v2.state_arrays(), again)
    assert_goes_on_alike(v2, loaded, *stream(9, 100, m=2))


def test_a_file_of_an_older_format_holds_only_that_formats_fields():
    """The files emran wrote before format 6: each format's config names no later field."""
    for case, (version, *_) in legacy_learners.CASES.items():
        arrays = read(legacy_learners.FOLDER / f"{case}.npz")
        assert int(arrays["format_version"]) == version, case
        fields = set(json.loads(str(arrays["meta"]))["config"])
        for since, added in FIELDS_SINCE.items():
            assert fields.isdisjoint(added) == (version < since), (case, since)
    assert {v for v, *_ in legacy_learners.CASES.values()} == set(range(2, FORMAT_VERSION))


def test_a_failed_save_leaves_the_old_file_and_no_partial_one(tmp_path, monkeypatch):
    path = tmp_path / "net.npz"
    net = EMRAN(1, 1, VB).partial_fit(*stream(6, 50))
    net.save(path)
    before = path.read_bytes()

    def interrupted(fh, **arrays):
        fh.write(b"PK\x03\x04 half an archive")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", interrupted)
    with pytest.raises(OSError, match="disk full"):
        net.learn_one([0.3], [0.1]) and net.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["net.npz"]


# ------------------------------------------------------------------ capacity
def test_a_loaded_learner_has_the_capacity_of_the_saved_one_and_goes_on_alike(tmp_path):
    """16 neurons exactly, the initial capacity: the learner that reached them doubled its
    buffers after that step, and so must the loaded one (load allocates the next power of
    two above the count), or the next novel sample would find no room."""
    X, Y = sweep(400)
    net = EMRAN(1, 1, EMRANConfig.paper(**GROW), seed=1)
    k = 0
    while net.n_neurons < 16:
        net.learn_one(X[k], Y[k])
        k += 1
    assert net.n_neurons == 16
    net.save(tmp_path / "net.npz")
    loaded = EMRAN.load(tmp_path / "net.npz")
    assert [b.shape for b in loaded.kernel_buffers()] == [b.shape for b in net.kernel_buffers()]
    assert_goes_on_alike(net, loaded, X[k:], Y[k:])
    assert loaded.n_neurons > 16


@pytest.mark.parametrize("bound", [5, 20])
def test_a_loaded_bounded_learner_keeps_its_bound(tmp_path, bound):
    """A bounded learner's buffers grow up to its bound and never past it (5: allocated at
    once; 20: 16, then 20), and the loaded one's hold the same."""
    X, Y = sweep(400)
    net = EMRAN(1, 1, EMRANConfig.paper(max_neurons=bound, **GROW)).partial_fit(X[:200],
                                                                                 Y[:200])
    assert net.n_neurons == bound
    net.save(tmp_path / "net.npz")
    loaded = EMRAN.load(tmp_path / "net.npz")
    assert [b.shape for b in loaded.kernel_buffers()] == [b.shape for b in net.kernel_buffers()]
    assert_goes_on_alike(net, loaded, X[200:], Y[200:])
    assert loaded.n_neurons == bound


MODES = {
    "paper": EMRANConfig.paper(**GROW),
    "vb-tail": EMRANConfig.paper(noise_estimator="vb", linear_tail=True, **GROW),
    "relative": EMRANConfig.paper(relative_thresholds=True, scale_window=5,
                                  **{**GROW, "distance_threshold": 0.02}),
    "joint": EMRANConfig.paper(joint_output_weights=True, **GROW),
    "tail-per-output": EMRANConfig.paper(noise_estimator="vb", linear_tail=True,
                                         tail_per_output=True, **GROW),
    "mran": EMRANConfig.mran(distance_decay=None, **GROW),
}


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("mode", MODES)
def test_growing_past_the_initial_capacity_changes_nothing(tmp_path, mode, backend):
    """A learner doubles its buffers when a step fills them (16 neurons, then 32), up to its
    capacity: the default one (200) and one of 64. Fed the same samples, with fewer than 64
    neurons, both are the same learner, in every mode's buffers (the linear part and tail,
    the input statistics, the joint output block, the full covariance)."""
    X, Y = sweep(48)
    Y2 = np.c_[Y, np.cos(X[:, :1])]
    config = MODES[mode]
    grown = EMRAN(1, 2, config, seed=4, backend=backend)
    large = EMRAN(1, 2, config.replace(max_neurons=64), seed=4, backend=backend)
    assert_goes_on_alike(grown, large, X, Y2)
    assert 32 < grown.n_neurons < 64
    a, b = state_of(grown, tmp_path, "grown"), state_of(large, tmp_path, "large")
    assert_same_arrays(a, b)


def test_a_compiled_caller_that_makes_room_leaves_the_learner_as_learn_one_does(tmp_path):
    """The contract of ``emran.network.kernels``: run the C ``learn`` on the handle and
    buffers and, when a step leaves the network at its capacity, call ``make_room`` (True then,
    and the buffers are new); the learner is the one that learn_one gives."""
    X, Y = sweep(48)
    config = EMRANConfig.paper(**GROW)
    reference = EMRAN(1, 1, config, seed=7)
    for x, y in zip(X, Y, strict=True):
        reference.learn_one(x, y)
    net = EMRAN(1, 1, config, seed=7)
    out = np.empty((2, 1))
    handle, ist = net.kernel_handle()
    made = []
    for x, y in zip(X, Y, strict=True):
        x, y = np.ascontiguousarray(x), np.ascontiguousarray(y)
        assert learn(handle.ctypes.data, ist.ctypes.data, x.ctypes.data, y.ctypes.data,
                     out.ctypes.data) >= 0
        full = ist[N_NEURONS] == ist[CAPACITY]
        assert net.make_room() == full
        if full:
            made.append(int(ist[N_NEURONS]))
            handle, ist = net.kernel_handle()
            assert ist[CAPACITY] == 2 * made[-1]
    assert made == [16, 32]
    assert not net.make_room()
    assert_same_arrays(state_of(reference, tmp_path, "a"), state_of(net, tmp_path, "b"))


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_predict_many_equals_predict_one_with_scaled_inputs(backend):
    config = EMRANConfig.paper(input_scale=(2.0, 0.5))
    net = EMRAN(2, 1, config, backend=backend).partial_fit(*stream(8, 100, m=2))
    X = stream(9, 20, m=2)[0] * 3
    np.testing.assert_array_equal(net.predict_many(X), [net.predict_one(x) for x in X])
    with pytest.raises(ValueError, match="X"):
        net.predict_many(np.zeros((3, 3)))


def _with_smallest_eigenvalue(P, relative):
    """P with its smallest eigenvalue set to ``relative`` times its largest, exactly
    symmetric."""
    values, vectors = np.linalg.eigh(P)
    values[0] = relative * values[-1]
    Q = (vectors * values) @ vectors.T
    return (Q + Q.T) / 2.0


@pytest.mark.parametrize("relative, accepted", [(-1e-15, True), (-1e-7, False)])
def test_a_covariance_a_rounding_below_definite_loads_and_a_clearly_indefinite_one_does_not(
        tmp_path, relative, accepted):
    """COVARIANCE_ROUNDING: an update can leave P+ a few 1e-17 below definite in a collapsed
    direction; such a file is a learner's. One 1e-7 below is not."""
    net = _mran_learner(tmp_path)
    net.save(tmp_path / "good.npz")
    arrays = read(tmp_path / "good.npz")
    arrays["P_full"] = _with_smallest_eigenvalue(arrays["P_full"], relative)
    assert np.linalg.eigvalsh(arrays["P_full"])[0] < 0
    changed = write(tmp_path / "changed.npz", arrays)
    if accepted:
        np.testing.assert_array_equal(EMRAN.load(changed).covariance, arrays["P_full"])
    else:
        with pytest.raises(ValueError, match="P_full must be a symmetric positive semi-definite"):
            EMRAN.load(changed)


def test_a_state_whose_update_collapsed_a_direction_saves_loads_and_goes_on(tmp_path):
    """The case hypothesis found (tests/network/test_network_emran.py's invariants): full MRAN,
    targets of 1e6 against R = 1e-3, 5 units. Its posterior ends a rounding below definite;
    the file loads and the two learners go on bit-identically."""
    rng = np.random.default_rng(143)
    X, Y = rng.uniform(-3, 3, (60, 1)), 1e6 * rng.normal(size=(60, 1))
    net = EMRAN(1, 1, EMRANConfig.mran(prune_threshold=0.05, prune_window=5,
                                       error_threshold=4e-4, rms_threshold=3e-4,
                                       distance_threshold=0.3, max_neurons=5))
    net.partial_fit(X[:18], Y[:18])
    assert np.linalg.eigvalsh(net.covariance)[0] < 0 < np.linalg.eigvalsh(net.covariance)[-1]
    net.save(tmp_path / "collapsed.npz")
    again = EMRAN.load(tmp_path / "collapsed.npz")
    net.partial_fit(X[18:], Y[18:])
    again.partial_fit(X[18:], Y[18:])
    assert_same_arrays(state_of(net, tmp_path, "a"), state_of(again, tmp_path, "b"))
