"""The C entry points the Python learner never calls, through the exported library:
emran_net_load (an exported program's start-up) refuses a state with a non-finite entry in any
of its arrays, whichever array it is and whatever the others hold, with nothing changed, and
reads the seven counters its header names, no more; emran_net_init takes a NULL input_scale
as ones (emran.h); emran_net_init_scratch refuses memory that is misaligned or too small,
either alone."""

import ctypes as ct

import numpy as np
import pytest

from emran.export import binding
from emran.export.learner_file import linear_part, read_learner
from emran.network import EMRAN, EMRANConfig


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """(config, arrays) of a trained winner learner with the tail and neurons."""
    cfg = EMRANConfig.paper(max_neurons=8, linear_tail=True, distance_threshold=0.5)
    rng = np.random.default_rng(3)
    X = rng.uniform(-2, 2, (300, 2))
    Y = np.c_[np.sin(X[:, 0]) * X[:, 1], np.cos(X[:, 1])]
    py = EMRAN(2, 2, cfg).partial_fit(X, Y)
    assert py.n_neurons > 2
    path = tmp_path_factory.mktemp("saved") / "py.npz"
    py.save(path)
    return cfg, read_learner(path)[2]


def same(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("key", ["bias", "tail", "weights", "centers", "error_window",
                                 "measurement_noise_window", "process_noise_window",
                                 "vb_state"])
def test_a_non_finite_entry_in_any_array_is_refused_with_nothing_changed(lib, saved, key):
    """One NaN in one array, every other array finite: each check stands alone."""
    cfg, arrays = saved
    c = binding.CNetwork(lib, 2, 2, cfg)
    c.load_arrays(arrays)
    before = c.arrays()
    bad = np.array(arrays[key], dtype=np.float64, copy=True)
    bad.flat[bad.size // 2] = np.nan
    with pytest.raises(ValueError, match="inconsistent"):
        c.load_arrays({**arrays, key: bad})
    assert same(before, c.arrays())


def test_the_load_reads_seven_counters(lib, saved):
    """A value after the seven counters (here -1, a count no state has) is not read."""
    cfg, arrays = saved
    c = binding.CNetwork(lib, 2, 2, cfg)
    counters = np.asarray(arrays["counters"], dtype=np.int64)
    assert counters.shape == (7,)
    c.load_arrays({**arrays, "counters": np.r_[counters, -1]})
    np.testing.assert_array_equal(c.arrays()["counters"], counters)


def test_a_null_input_scale_is_ones(lib):
    """emran.h: input_scale NULL means ones. A learner initialised so learns as one given ones."""
    cfg = EMRANConfig.paper(max_neurons=6)
    rng = np.random.default_rng(4)
    X = rng.uniform(-2, 2, (200, 3))
    Y = np.c_[np.sin(X[:, 0]) + X[:, 2], X[:, 1] * X[:, 0]]
    ones, null = binding.CNetwork(lib, 3, 2, cfg), binding.CNetwork(lib, 3, 2, cfg)
    settings, _ = binding.net_config_struct(cfg, 3, 2)
    settings.input_scale = None
    field = ct.c_char_p()
    assert lib.lib.emran_net_init(ct.byref(null.struct), ct.byref(settings),
                                  null._mem.ctypes.data, null._mem.nbytes, ct.byref(field)) == 0
    for x, y in zip(X, Y, strict=True):
        assert null.learn_one(x, y) == ones.learn_one(x, y)
    np.testing.assert_array_equal(null.predict_one(X[0]), ones.predict_one(X[0]))
    assert same(null.arrays(), ones.arrays())


def test_init_scratch_refuses_misaligned_or_short_memory(lib):
    f = lib.lib.emran_net_init_scratch
    f.restype = ct.c_int
    f.argtypes = [ct.POINTER(binding.Net), ct.POINTER(binding.NetConfig), ct.c_void_p,
                  ct.c_size_t, ct.POINTER(ct.c_char_p)]
    g = lib.lib.emran_net_scratch_memory
    g.restype, g.argtypes = ct.c_size_t, [ct.POINTER(binding.NetConfig)]
    settings, _ = binding.net_config_struct(EMRANConfig.paper(max_neurons=6), 3, 2)
    need = int(g(ct.byref(settings)))
    assert need > 0
    mem = np.zeros(need // 8 + 2)
    net, field = binding.Net(), ct.c_char_p()
    base = mem.ctypes.data
    assert f(ct.byref(net), ct.byref(settings), base, need, ct.byref(field)) == 0
    assert f(ct.byref(net), ct.byref(settings), base, need - 1, ct.byref(field)) == -4
    assert f(ct.byref(net), ct.byref(settings), base + 4, need, ct.byref(field)) == -4


@pytest.mark.parametrize("which", [7, 8, 9], ids=["error", "measurement-noise", "process-noise"])
def test_a_null_window_is_refused_not_read(lib, saved, which):
    """emran_net_load with one of the three noise windows NULL, the other two given: refused
    (an error code) before anything is read or changed."""
    cfg, arrays = saved
    c = binding.CNetwork(lib, 2, 2, cfg)
    c.load_arrays(arrays)
    before = c.arrays()
    floats = [np.ascontiguousarray(a, dtype=np.float64) for a in (
        linear_part(arrays), arrays["weights"], arrays["centers"], arrays["widths"],
        arrays["P_lambda0"], arrays["P_blocks"], arrays["P_full"], arrays["error_window"],
        arrays["measurement_noise_window"], arrays["process_noise_window"],
        arrays["vb_state"], arrays.get("input_stats", np.zeros(0)))]
    ints = [np.ascontiguousarray(arrays[k], dtype=np.int64) for k in ("counters", "low_counts")]
    pointers = [a.ctypes.data_as(ct.POINTER(ct.c_double)) for a in floats]
    pointers[which] = None  # the argument after linear, ..., P_full
    code = lib.lib.emran_net_load(ct.byref(c.struct),
                                  ints[0].ctypes.data_as(ct.POINTER(ct.c_int64)), *pointers,
                                  ints[1].ctypes.data_as(ct.POINTER(ct.c_int64)))
    assert code < 0
    assert same(before, c.arrays())


def test_with_no_neuron_the_neuron_arrays_may_be_null(lib):
    """A state trimmed to L = 0 neurons has no weights, centres, widths or pruning counters to
    read: emran_net_load takes NULL for each and loads the rest (the winner mode's P_z, an
    empty array, is still asked for)."""
    cfg = EMRANConfig.paper(max_neurons=4)
    c = binding.CNetwork(lib, 2, 2, cfg)
    arrays = c.arrays()
    assert arrays["counters"][0] == 0
    arrays["bias"] = np.array([0.25, -0.5])
    floats = [np.ascontiguousarray(a, dtype=np.float64) for a in (
        linear_part(arrays), arrays["P_lambda0"], np.zeros(1), arrays["error_window"],
        arrays["measurement_noise_window"], arrays["process_noise_window"], arrays["vb_state"])]
    d = [a.ctypes.data_as(ct.POINTER(ct.c_double)) for a in floats]
    counters = np.ascontiguousarray(arrays["counters"], dtype=np.int64)
    code = lib.lib.emran_net_load(ct.byref(c.struct),
                                  counters.ctypes.data_as(ct.POINTER(ct.c_int64)), d[0],
                                  None, None, None, d[1], d[2], None, d[3], d[4], d[5], d[6],
                                  None, None)
    assert code == 0
    np.testing.assert_array_equal(c.predict_one(np.zeros(2)), [0.25, -0.5])


def test_a_per_output_tail_block_not_exactly_symmetric_is_refused(lib):
    """With tail_per_output a failed step restores each tail block from its upper triangle
    (export/c/emran_net.c), so emran_net_load refuses a block whose two triangles differ by
    one entry, by as little as one rounding, with nothing changed; the entries between two
    outputs' blocks are never read and are not checked."""
    cfg = EMRANConfig.paper(max_neurons=4, linear_tail=True, tail_per_output=True)
    rng = np.random.default_rng(5)
    X = rng.uniform(-2, 2, (200, 2))
    net = EMRAN(2, 2, cfg).partial_fit(X, np.c_[np.sin(X[:, 0]), X[:, 1] * X[:, 0]])
    arrays = net.state_arrays()
    c = binding.CNetwork(lib, 2, 2, cfg)
    c.load_arrays(arrays)
    before = c.arrays()
    P = arrays["P_lambda0"]  # lambda_0 (0, 1), then A_0 (2, 3) and A_1 (4, 5)
    assert P[1, 4] == P[4, 1] != 0.0  # output 1's block: lambda_01 and A_1's first entry
    skewed = P.copy()
    skewed[1, 4] = np.nextafter(P[1, 4], np.inf)
    with pytest.raises(ValueError, match="inconsistent"):
        c.load_arrays({**arrays, "P_lambda0": skewed})
    assert same(before, c.arrays())
    between = P.copy()
    between[0, 4] = 1.0  # lambda_00 against A_1: two outputs' blocks, never read
    c.load_arrays({**arrays, "P_lambda0": between})
