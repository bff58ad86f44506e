"""Read and write learner files in the format of ``EMRAN.save`` (format_version 6), as
arrays.

The exporter reads a saved learner's state as arrays (to write them into a C header) and writes
a C learner's state back as a file that ``EMRAN.load`` accepts (the round trip). The format, as
``EMRAN.save`` writes it: an ``.npz`` (no pickle) with ``format_version``, ``meta`` (JSON: the
learner's parts, n_inputs, n_outputs, seed; ``emran.network.emran.learner_meta``), the state
arrays its parts own (``emran.network.emran.saved_arrays``) and ``checksum``, the SHA-256 over
every other entry in sorted key order, each as key, dtype, shape and bytes.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from emran.network import EMRAN, state_checksum
from emran.network.emran import FORMAT_VERSION, learner_meta, saved_arrays

__all__ = ["linear_part", "read_learner", "write_learner"]


def linear_part(arrays) -> np.ndarray:
    """The C learner's ``linear`` segment of a file's arrays: lambda_0, then A row by row."""
    tail = arrays.get("tail")
    bias = np.asarray(arrays["bias"], dtype=np.float64)
    return bias if tail is None else np.r_[bias, np.asarray(tail, dtype=np.float64).ravel()]


def read_learner(path):
    """``(meta, config, arrays)`` of a learner file; ValueError if it is not a valid one.

    The file is read by ``EMRAN.load`` (which checks its version, checksum and every array, and
    reads older versions); ``arrays`` is every state array (``EMRAN.state_arrays``, those the
    file holds and, for the parts the learner does not have, a new learner's), ``meta`` its
    sizes and seed (n_inputs, n_outputs, seed), ``config`` the
    :class:`~emran.network.EMRANConfig` its parts compose.
    """
    net = EMRAN.load(path, backend="numpy")
    meta = {"n_inputs": net.n_inputs, "n_outputs": net.n_outputs, "seed": net.seed}
    return meta, net.config, net.state_arrays()


def write_learner(path, meta, config, arrays) -> Path:
    """Write ``arrays`` (at least the :func:`~emran.network.emran.saved_arrays` of ``config``)
    of a learner of ``meta``'s sizes and seed (:func:`read_learner`) as a learner file of the
    current format, whole (a temporary name in the same folder, then
    ``os.replace``)."""
    path = Path(path)
    content = {"format_version": np.array(FORMAT_VERSION),
               "meta": np.array(learner_meta(config, meta["n_inputs"], meta["n_outputs"],
                                             meta["seed"])),
               **{k: np.asarray(arrays[k]) for k in saved_arrays(config)}}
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
