"""The compiled step an :class:`~emran.network.EMRAN` runs on its state buffers.

A backend is an object with ``bind(fs, ist, views)`` (called whenever the buffers are new),
``learn(x, y, out)``, ``learn_many(X, Y, start, out, codes, can_grow)``, ``predict(x, out)`` and
``predict_many(X, out)``, with the result codes of :mod:`emran.network.kernels`. It reads and
writes the learner's own buffers (``emran.network._state``), so a learner's state is one thing
whichever runs it.

- :class:`CBackend` (``"c"``): the C library that ``emran export`` ships to a robot
  (``emran/export/c``), compiled at install as ``emran._clib``; the compiled closed loop of
  ``emran.study.compiled`` runs the same step inside the C controller, and
  :mod:`emran.network.kernels` hands it to a user's compiled code. It is the one compiled
  implementation of the learner (PAPER-NOTES 35).
- ``"numpy"``: the per-equation reference (``rbf``, ``growth``, ``pruning``, ``kalman``),
  run by ``EMRAN`` itself; no object here. The tests compare the C against it.

``backend=None`` (the default) chooses :func:`default_backend`: the C, or the numpy reference
on an install that could not build the extension (no C compiler).
"""

from __future__ import annotations

import math

import numpy as np

from emran import clib
from emran.network import _state

__all__ = ["BACKENDS", "FLOAT_FIELDS", "INT_FIELDS", "CBackend", "c_settings", "default_backend",
           "make", "memory_bytes"]

BACKENDS = ("c", "numpy")

INT_FIELDS = ("n_inputs", "n_outputs", "max_neurons", "rms_window", "prune_window",
              "measurement_noise_window", "process_noise_window", "winner_only", "adaptive",
              "lms", "pruning", "schedule", "vb", "gated", "gate_patience", "linear_tail",
              "relative_thresholds", "scale_window", "joint_output_weights", "tail_per_output",
              "tail_degree")
FLOAT_FIELDS = ("error_threshold", "rms_threshold", "distance_threshold", "distance_max",
                "distance_min", "distance_decay", "prune_threshold", "overlap", "p0",
                "measurement_noise0", "process_noise0", "measurement_noise_floor",
                "process_noise_floor", "width_floor", "learning_rate", "noise_forgetting",
                "drift_gain", "drift_smoothing", "gate_threshold", "process_noise_ratio")
"""The fields of the C ``emran_net_config`` (``emran.h``) in its order, but ``input_scale``."""

_WHERE = np.array([_state.N_NEURONS, _state.N_SEEN, _state.N_ERRORS, _state.N_R, _state.N_Q,
                   _state.N_GATED, _state.N_GATE_RUN, _state.CAPACITY], dtype=np.int64)
"""The int buffer's slots of the C learner's seven counters and of the buffers' capacity
(``_clib.c`` copies them in and out around a step)."""


def c_settings(config, n_inputs: int, n_outputs: int, capacity: int) -> dict:
    """The fields of the C ``emran_net_config`` for ``config`` (the one mapping, used here and
    by the exporter's bindings), without ``input_scale``; ``capacity`` is C's max_neurons."""
    from emran.network.emran import gate_bound

    gate = gate_bound(config, n_outputs)
    values = dict(
        n_inputs=n_inputs, n_outputs=n_outputs, max_neurons=capacity,
        rms_window=config.rms_window, prune_window=config.prune_window,
        measurement_noise_window=config.measurement_noise_window,
        process_noise_window=config.process_noise_window, winner_only=int(config.winner_only),
        adaptive=int(config.adaptive), lms=int(config.update_rule == "lms"),
        pruning=int(config.pruning), schedule=int(config.distance_decay is not None),
        vb=int(config.noise_estimator == "vb"), gated=int(config.gate_probability is not None),
        gate_patience=config.gate_patience, error_threshold=config.error_threshold,
        rms_threshold=config.rms_threshold, distance_threshold=config.distance_threshold,
        distance_max=config.distance_max, distance_min=config.distance_min,
        distance_decay=1.0 if config.distance_decay is None else config.distance_decay,
        prune_threshold=config.prune_threshold, overlap=config.overlap, p0=config.p0,
        measurement_noise0=config.measurement_noise0, process_noise0=config.process_noise0,
        measurement_noise_floor=config.measurement_noise_floor,
        process_noise_floor=config.process_noise_floor, width_floor=config.width_floor,
        learning_rate=config.learning_rate, noise_forgetting=config.noise_forgetting,
        drift_gain=config.drift_gain, drift_smoothing=config.drift_smoothing,
        # the C wants a positive bound even without the gate (unused there)
        gate_threshold=gate if math.isfinite(gate) else 1.0,
        linear_tail=int(config.linear_tail), relative_thresholds=int(config.relative_thresholds),
        scale_window=config.scale_window,
        joint_output_weights=int(config.joint_output_weights),
        tail_per_output=int(config.tail_per_output), tail_degree=int(config.tail_degree),
        process_noise_ratio=(math.inf if config.process_noise_ratio is None
                             else config.process_noise_ratio))
    return {**{k: int(values[k]) for k in INT_FIELDS},
            **{k: float(values[k]) for k in FLOAT_FIELDS}}


def memory_bytes(config, n_inputs: int, n_outputs: int, capacity: int) -> int:
    """What ``emran_net_memory`` of the C library returns for ``config`` at ``capacity``
    neurons: the learner's state and one step's scratch, in bytes (0: settings it refuses).

    >>> from emran.network import EMRANConfig
    >>> memory_bytes(EMRANConfig.paper(), 6, 2, 12)
    13520
    """
    core = clib.extension()
    if core is None:
        raise ValueError("memory_bytes needs the compiled extension emran._clib")
    return core.memory(*_vectors(c_settings(config, n_inputs, n_outputs, capacity)))


def _vectors(settings):
    """``settings`` (:func:`c_settings`) as the int and float vectors of the extension."""
    return (np.array([settings[k] for k in INT_FIELDS], dtype=np.int64),
            np.array([settings[k] for k in FLOAT_FIELDS]))


def default_backend(config) -> str:
    """``"c"`` if the extension is built, else the numpy reference ``"numpy"``."""
    return "c" if clib.extension() is not None else "numpy"


class CBackend:
    """The C learner ``emran_net`` of ``emran/export/c`` over the learner's own buffers
    (``emran._clib``): its pointers are bound to the buffers' segments (the same
    layout, ``emran.h``), its counters copied from and to the int buffer around each call."""

    name = "c"

    def __init__(self, config, n_inputs, n_outputs):
        core = clib.extension()
        if core is None:
            raise ValueError("backend='c' needs the compiled extension emran._clib: "
                             "install emran with pip (it builds the C library)")
        self._core, self._config, self._m, self._n = core, config, int(n_inputs), int(n_outputs)
        self.handle = np.zeros(core.HANDLE_FLOATS)

    def bind(self, fs, ist, views):
        ints, floats = _vectors(c_settings(self._config, self._m, self._n,
                                           int(ist[_state.CAPACITY])))
        at = int(ist[_state.OFF_CFGF]) + _state.CFG_F  # the m input scales, PAPER-NOTES 14
        segments = np.array([int(ist[o]) if views[v].size else -1 for o, v in _SEGMENTS],
                            dtype=np.int64)
        # the C gets its scratch (work, keep) only; its state pointers are the buffers' segments
        self._mem = np.zeros(self._core.scratch_memory(ints, floats) // 8 + 1)
        self._core.bind(self.handle, ints, floats, fs[at : at + self._m], self._mem, fs,
                        segments, views["counts"], _WHERE)
        self._fs, self._is = fs, ist  # kept alive: the handle points into them

    def learn_one(self, x, y):
        """The fields of a LearnStep, the result code where the step failed, or None where x
        or y is not exactly the vector the step takes (``_clib.learn_one``)."""
        return self._core.learn_one(self.handle, self._is, x, y)

    def learn_many(self, X, Y, start, out, codes, can_grow):
        return self._core.learn_many(self.handle, self._is, X, Y, start, out, codes, can_grow)

    def predict(self, x, out):
        return self._core.predict(self.handle, self._is, x, out)

    def predict_many(self, X, out):
        return self._core.predict(self.handle, self._is, X, out)


_SEGMENTS = ((_state.OFF_BIAS, "linear"), (_state.OFF_WEIGHTS, "weights"),
             (_state.OFF_CENTERS, "centers"), (_state.OFF_WIDTHS, "widths"),
             (_state.OFF_P0, "P0"), (_state.OFF_PB, "Pb"), (_state.OFF_PF, "Pf"),
             (_state.OFF_ERR, "err_ring"), (_state.OFF_R, "r_ring"), (_state.OFF_Q, "q_ring"),
             (_state.OFF_VB, "vb"), (_state.OFF_STATS, "stats"))
"""The state segments the C learner points at, in ``_clib.bind``'s order: the int buffer's
offset slot and the view's name."""


def make(name, config, n_inputs, n_outputs):
    """The backend object of ``name`` ("c"; "numpy" has none: None)."""
    if name not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {name!r}")
    return None if name == "numpy" else CBackend(config, n_inputs, n_outputs)
