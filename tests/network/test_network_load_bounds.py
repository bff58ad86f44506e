"""Loading at a bounded cost (issue 26 (4)): the header is read first and alone, the learner it
describes is checked against the memory limit before anything is allocated, and each member
is read only within the size the header implies; every preset's saved learner still loads."""

import io
import json
import re
import tracemalloc
import zipfile

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.network import state_checksum


def stream(seed, N, m, n=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (N, m))
    return X, np.sin(2 * X.sum(1, keepdims=True)) * np.arange(1, n + 1)


def read(path):
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def write(path, arrays, compressed=False):
    arrays = {k: v for k, v in arrays.items() if k != "checksum"}
    arrays["checksum"] = np.array(state_checksum(arrays))
    (np.savez_compressed if compressed else np.savez)(path, **arrays)
    return path


def peak_bytes_of_load(path):
    """(the error load raised, the peak of the memory Python and numpy allocated meanwhile)."""
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as refused:
            EMRAN.load(path)
        return refused.value, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.fixture
def saved(tmp_path):
    net = EMRAN(2, 1, EMRANConfig.paper(noise_estimator="vb"), seed=3)
    net.partial_fit(*stream(0, 150, 2))
    net.save(tmp_path / "good.npz")
    return net, tmp_path / "good.npz"


def test_a_header_declaring_an_absurd_size_is_refused_before_allocating(saved, tmp_path):
    """n_inputs = 3e7: 48 GB of state at the capacity; the old load built the configuration
    vector (m floats, twice) before the check, here nothing of that size is allocated."""
    _, good = saved
    arrays = read(good)
    meta = json.loads(str(arrays["meta"]))
    meta["n_inputs"] = 3 * 10**7
    arrays["meta"] = np.array(json.dumps(meta))
    bad = write(tmp_path / "huge.npz", arrays)
    error, peak = peak_bytes_of_load(bad)
    assert re.search(r"has an invalid header: config\.max_neurons=200 would need .* GiB of "
                     r"state for n_inputs=30000000", str(error))
    assert peak < 2**24


def test_a_member_larger_than_its_header_implies_is_refused_unread(saved, tmp_path):
    """A compressed member of 8 MB (a few kB in the file): its .npy header is read, its data
    never."""
    _, good = saved
    arrays = read(good)
    arrays["error_window"] = np.zeros(10**6)
    bad = write(tmp_path / "bomb.npz", arrays, compressed=True)
    assert bad.stat().st_size < 10**5
    error, peak = peak_bytes_of_load(bad)
    assert str(error) == (f"{bad}: error_window must be a numeric array of shape (48,) for the "
                          "header's sizes, got float64 (1000000,)")
    assert peak < 2**22


def test_a_member_whose_data_exceeds_its_own_npy_header_is_refused_by_its_size(saved,
                                                                              tmp_path):
    """The .npy header says (48,), the member holds 8 MB more: its uncompressed size, known
    before reading, is beyond what the header's sizes allow."""
    _, good = saved
    arrays = read(good)
    bad = tmp_path / "padded.npz"
    with zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as archive:
        for key, a in {**arrays}.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, a)
            data = member.getvalue() + (bytes(8 * 10**6) if key == "error_window" else b"")
            archive.writestr(f"{key}.npy", data)
    error, peak = peak_bytes_of_load(bad)
    assert re.fullmatch(re.escape(f"{bad}: error_window holds ") + r"\d+ bytes uncompressed, "
                        r"more than the \d+ its header's sizes allow", str(error))
    assert peak < 2**22


def test_a_header_member_beyond_its_own_limit_is_refused_unread(saved, tmp_path):
    _, good = saved
    arrays = read(good)
    arrays["meta"] = np.array(str(arrays["meta"]) + " " * 2**19)  # 4 bytes a character
    bad = write(tmp_path / "long.npz", arrays)
    error, _ = peak_bytes_of_load(bad)
    assert re.fullmatch(re.escape(f"{bad}: meta holds ") + r"\d+ bytes uncompressed, more "
                        r"than the 1048576 its header's sizes allow", str(error))


def test_a_member_no_format_has_is_refused(saved, tmp_path):
    _, good = saved
    arrays = read(good)
    arrays["notes"] = np.zeros(3)
    bad = write(tmp_path / "extra.npz", arrays)
    with pytest.raises(ValueError, match=re.escape(f"{bad} is not a readable emran learner "
                                                   "file: unexpected member 'notes.npy'")):
        EMRAN.load(bad)


def test_an_uncapped_file_with_more_neurons_than_memory_allows_is_refused(tmp_path,
                                                                        monkeypatch):
    import emran.network.emran as module

    net = EMRAN(2, 1, EMRANConfig.mran(max_neurons=None, distance_decay=None,
                                       distance_threshold=0.05))
    net.partial_fit(*stream(1, 200, 2))
    net.save(tmp_path / "net.npz")
    monkeypatch.setattr(module, "MAX_STATE_BYTES", 2**17)  # a few neurons fit, not these
    capacity = EMRAN(2, 1, net.config).capacity
    assert capacity < net.n_neurons
    with pytest.raises(ValueError, match=re.escape(
            f"{tmp_path / 'net.npz'}: {net.n_neurons} neurons exceed the capacity {capacity}")):
        EMRAN.load(tmp_path / "net.npz")


@pytest.mark.parametrize("config", [
    EMRANConfig.paper(), EMRANConfig.online(), EMRANConfig.mran(), EMRANConfig.ran(),
    EMRANConfig.paper(joint_output_weights=True, linear_tail=True),
    EMRANConfig.paper(max_neurons=None, distance_threshold=0.05), EMRANConfig.trajectory(),
], ids=["paper", "online", "mran", "ran", "joint-tail", "uncapped", "trajectory"])
def test_every_presets_saved_learner_loads_and_goes_on_alike(tmp_path, config):
    X, Y = stream(2, 400, 3, 2)
    net = EMRAN(3, 2, config, seed=1).partial_fit(X[:300], Y[:300])
    net.save(tmp_path / "net.npz")
    loaded = EMRAN.load(tmp_path / "net.npz")
    assert loaded.n_neurons == net.n_neurons > 0
    np.testing.assert_array_equal(loaded.learn_many(X[300:], Y[300:]).predictions,
                                  net.learn_many(X[300:], Y[300:]).predictions)
