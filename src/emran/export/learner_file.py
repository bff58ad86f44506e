"""Read and write learner files in the format of ``EMRAN.save`` (format_version 2), as arrays.

The exporter reads a saved learner's state as arrays (to write them into a C header) and writes
a C learner's state back as a file that ``EMRAN.load`` accepts (the round trip). The format, as
``EMRAN.save`` writes it: an ``.npz`` (no pickle) with ``format_version``, ``meta`` (JSON:
config, n_inputs, n_outputs, seed), the state arrays of :data:`STATE_KEYS` and ``checksum``, the
SHA-256 over every other entry in sorted key order, each as key, dtype, shape and bytes.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from emran.network import EMRAN, state_checksum
from emran.network.emran import later_fields

__all__ = ["FORMAT_VERSION", "STATE_KEYS", "read_learner", "write_learner"]

FORMAT_VERSION = 2
STATE_KEYS = ("counters", "bias", "weights", "centers", "widths", "P_lambda0", "P_blocks",
              "P_full", "error_window", "measurement_noise_window", "process_noise_window",
              "low_counts", "vb_state")


def read_learner(path):
    """``(meta, config, arrays)`` of a learner file; ValueError if it is not a valid one.

    The file is read by ``EMRAN.load`` (which checks its version, checksum and every array, and
    reads older versions) and written again in the current format, so ``arrays`` always has the
    :data:`STATE_KEYS` of :data:`FORMAT_VERSION`. ``meta`` is the decoded JSON (n_inputs,
    n_outputs, seed, config), ``config`` the :class:`~emran.network.EMRANConfig`.
    """
    net = EMRAN.load(path, backend="numpy")
    with tempfile.TemporaryDirectory() as tmp:
        current = Path(tmp) / "learner.npz"
        net.save(current)
        with open(current, "rb") as fh, np.load(fh, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
    if int(arrays["format_version"]) != FORMAT_VERSION:
        later = later_fields(net.config)
        raise ValueError(f"this emran saves format_version {int(arrays['format_version'])}; "
                         f"the exporter reads version {FORMAT_VERSION}: the C learner does "
                         f"not implement {', '.join(later)}")
    stored = str(arrays.pop("checksum"))
    if state_checksum(arrays) != stored:  # the writer below must agree with EMRAN.save
        raise ValueError("the exporter's checksum disagrees with EMRAN.save's")
    meta = json.loads(str(arrays["meta"]))
    return meta, net.config, {k: arrays[k] for k in STATE_KEYS}


def write_learner(path, meta, arrays) -> Path:
    """Write ``arrays`` (the :data:`STATE_KEYS`) and ``meta`` as a learner file, whole (a
    temporary name in the same folder, then ``os.replace``)."""
    path = Path(path)
    content = {"format_version": np.array(FORMAT_VERSION), "meta": np.array(json.dumps(meta)),
               **{k: np.asarray(arrays[k]) for k in STATE_KEYS}}
    content["checksum"] = np.array(state_checksum(content))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **content)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
