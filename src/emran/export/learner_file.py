"""Read and write learner files in the format of ``EMRAN.save`` (format_version 1), from arrays.

The exporter reads a saved learner's state as arrays (to write them into a C header) and writes
a C learner's state back as a file that ``EMRAN.load`` accepts (the round trip). The format, as
``EMRAN.save`` writes it: an ``.npz`` (no pickle) with ``format_version``, ``meta`` (JSON:
config, n_inputs, n_outputs, seed), the state arrays of :data:`STATE_KEYS` and ``checksum``, the
SHA-256 over every other entry in sorted key order, each as key, dtype, shape and bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from emran.network import EMRANConfig

__all__ = ["FORMAT_VERSION", "STATE_KEYS", "read_learner", "write_learner"]

FORMAT_VERSION = 1
STATE_KEYS = ("counters", "bias", "weights", "centers", "widths", "P_lambda0", "P_blocks",
              "P_full", "error_window", "measurement_noise_window", "process_noise_window",
              "low_counts")


def _checksum(arrays) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def read_learner(path):
    """``(meta, config, arrays)`` of a learner file; ValueError if it is not a valid one.

    ``meta`` is the decoded JSON (n_inputs, n_outputs, seed, config), ``config`` the
    :class:`~emran.network.EMRANConfig`, ``arrays`` the state arrays of :data:`STATE_KEYS`.
    """
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
    except OSError:
        raise
    except Exception as err:  # BadZipFile, EOFError, ValueError from a corrupt archive
        raise ValueError(f"{path!s} is not a readable emran learner file: {err}") from err
    if "format_version" not in arrays or "checksum" not in arrays:
        raise ValueError(f"{path!s} is not an emran learner file (no format_version)")
    if int(arrays["format_version"]) != FORMAT_VERSION:
        raise ValueError(f"{path!s} has format_version {int(arrays['format_version'])}; the "
                         f"exporter reads version {FORMAT_VERSION}")
    stored = str(arrays.pop("checksum"))
    if _checksum(arrays) != stored:
        raise ValueError(f"{path!s} is corrupt or was altered (checksum mismatch)")
    missing = [k for k in (*STATE_KEYS, "meta") if k not in arrays]
    if missing:
        raise ValueError(f"{path!s} lacks the entries {missing}")
    meta = json.loads(str(arrays["meta"]))
    config = EMRANConfig.from_json(json.dumps(meta["config"]))
    return meta, config, {k: arrays[k] for k in STATE_KEYS}


def write_learner(path, meta, arrays) -> Path:
    """Write ``arrays`` (the :data:`STATE_KEYS`) and ``meta`` as a learner file, whole (a
    temporary name in the same folder, then ``os.replace``)."""
    path = Path(path)
    content = {"format_version": np.array(FORMAT_VERSION), "meta": np.array(json.dumps(meta)),
               **{k: np.asarray(arrays[k]) for k in STATE_KEYS}}
    content["checksum"] = np.array(_checksum(content))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **content)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
