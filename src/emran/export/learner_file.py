"""Read and write learner files in the formats of ``EMRAN.save`` (format_version 2 to 5), as
arrays.

The exporter reads a saved learner's state as arrays (to write them into a C header) and writes
a C learner's state back as a file that ``EMRAN.load`` accepts (the round trip). The format, as
``EMRAN.save`` writes it: an ``.npz`` (no pickle) with ``format_version``, ``meta`` (JSON:
config, n_inputs, n_outputs, seed), the state arrays of :data:`STATE_KEYS` (and, from format 3,
:data:`LATER_KEYS`) and ``checksum``, the SHA-256 over every other entry in sorted key order,
each as key, dtype, shape and bytes.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from emran.network import EMRAN, EMRANConfig, state_checksum
from emran.network.emran import format_version

__all__ = ["LATER_KEYS", "STATE_KEYS", "linear_part", "read_learner", "state_keys",
           "write_learner"]

STATE_KEYS = ("counters", "bias", "weights", "centers", "widths", "P_lambda0", "P_blocks",
              "P_full", "error_window", "measurement_noise_window", "process_noise_window",
              "low_counts", "vb_state")
"""The state arrays of format 2."""
LATER_KEYS = ("tail", "input_stats")
"""The arrays formats 3-5 add: the linear tail A (n, m or 0) and the running input statistics."""


def state_keys(config) -> tuple[str, ...]:
    """The state arrays of the file a learner of ``config`` is saved as."""
    return STATE_KEYS + (LATER_KEYS if format_version(config) > 2 else ())


def linear_part(arrays) -> np.ndarray:
    """The C learner's ``linear`` segment of a file's arrays: lambda_0, then A row by row."""
    tail = arrays.get("tail")
    bias = np.asarray(arrays["bias"], dtype=np.float64)
    return bias if tail is None else np.r_[bias, np.asarray(tail, dtype=np.float64).ravel()]


def read_learner(path):
    """``(meta, config, arrays)`` of a learner file; ValueError if it is not a valid one.

    The file is read by ``EMRAN.load`` (which checks its version, checksum and every array, and
    reads older versions) and written again in the current version of its format, so
    ``arrays`` always has the :func:`state_keys` of its config. ``meta`` is the decoded JSON
    (n_inputs, n_outputs, seed, config), ``config`` the :class:`~emran.network.EMRANConfig`.
    """
    net = EMRAN.load(path, backend="numpy")
    with tempfile.TemporaryDirectory() as tmp:
        current = Path(tmp) / "learner.npz"
        net.save(current)
        with open(current, "rb") as fh, np.load(fh, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
    stored = str(arrays.pop("checksum"))
    if state_checksum(arrays) != stored:  # the writer below must agree with EMRAN.save
        raise ValueError("the exporter's checksum disagrees with EMRAN.save's")
    meta = json.loads(str(arrays["meta"]))
    return meta, net.config, {k: arrays[k] for k in state_keys(net.config)}


def write_learner(path, meta, arrays) -> Path:
    """Write ``arrays`` (the :func:`state_keys` of ``meta``'s config) and ``meta`` as a learner
    file in its config's format, whole (a temporary name in the same folder, then
    ``os.replace``)."""
    path = Path(path)
    config = EMRANConfig.from_json(json.dumps(meta["config"]))
    content = {"format_version": np.array(format_version(config)),
               "meta": np.array(json.dumps(meta)),
               **{k: np.asarray(arrays[k]) for k in state_keys(config)}}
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
