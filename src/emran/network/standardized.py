"""A learner that sees its data standardised, so that its priors and thresholds hold at any
scale (issue 25, part 2; PAPER-NOTES 29).

The presets' numbers (the initial measurement noise R(0), the error thresholds E1 and E2,
the distance thresholds E3 and the widths they give) are set for data of about unit scale:
targets of 1e-3 or inputs of 1e3 break them (PAPER-NOTES 29 has the figures).
:class:`Standardized` puts a learner behind the affine maps

    z_x = (x - c_x) / s_x,        z_y = (y - c_y) / s_y,        y_hat = c_y + s_y z_hat,

with the centres c and scales s either declared (``x_range``, ``y_range``: each feature's
[low, high] is mapped onto [-1, 1]) or, for what is not declared, the mean and standard
deviation of the first ``warmup`` samples. Those samples are kept (``warmup`` rows, a bounded
buffer) and learned, in their order, as soon as the statistics are fixed; until then the
prediction is the running mean of the targets, the best estimate a learner that cannot yet
tell the stream's scale can make. The statistics stay fixed afterwards, so the learned map
does not move under the learner's feet.

Scaling a stream by any factor scales c and s by the same factor, so the inner learner sees
the same numbers (to rounding) and reaches the same normalised accuracy whatever the units.

Examples
--------
>>> import numpy as np
>>> from emran import EMRAN, EMRANConfig
>>> rng = np.random.default_rng(0)
>>> X = rng.uniform(-4, 4, size=(600, 1))
>>> Y = 1e-3 * np.sin(X)                     # a target of 1e-3, as n(k) in rad/s
>>> net = Standardized(EMRAN(1, 1, config=EMRANConfig.online(), seed=0), warmup=100)
>>> batch = net.learn_many(X, Y)
>>> net.ready, bool(abs(net.predict_one(np.array([1.0]))[0] - 1e-3 * np.sin(1.0)) < 5e-5)
(True, True)
>>> plain = EMRAN(1, 1, config=EMRANConfig.online(), seed=0)
>>> _ = plain.learn_many(X, Y)                # the same learner on the raw 1e-3 target
>>> bool(abs(plain.predict_one(np.array([1.0]))[0] - 1e-3 * np.sin(1.0)) < 5e-5)
False
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile

import numpy as np

from emran.network._validation import LearnerRefusal, as_matrix, as_vector, check_finite
from emran.network.emran import (
    EMRAN,
    MAX_STATE_BYTES,
    LearnBatch,
    LearnStep,
    read_member,
    write_npz,
)

__all__ = ["FORMAT", "FORMAT_VERSION", "Standardized"]

FORMAT = "emran-standardized"
FORMAT_VERSION = 1
_META_BYTES = 1 << 16
"""The largest ``meta`` member :meth:`Standardized.load` reads."""


def _checked_range(value, size: int, name: str):
    """A declared range as a (2, size) array [low, high], or None."""
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (2, size) or not np.isfinite(arr).all() or \
            not (arr[1] > arr[0]).all():
        raise ValueError(f"{name} must be None or [low, high] of shape (2, {size}), finite, "
                         f"with high > low, got {value!r}")
    return arr


def _affine(declared):
    """(centre, scale) mapping a declared [low, high] onto [-1, 1], or None."""
    return None if declared is None else ((declared[0] + declared[1]) / 2.0,
                                          (declared[1] - declared[0]) / 2.0)


def _statistics(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mean, scale) of ``rows`` (N, d): the standard deviation, or where a feature did not
    vary its |mean| (a relative scale still), or 1 where it was 0 throughout."""
    mean = rows.mean(axis=0)
    scale = rows.std(axis=0)
    flat = ~(scale > 1e-12 * np.abs(mean))
    scale[flat] = np.abs(mean[flat])
    scale[scale == 0.0] = 1.0
    return mean, scale


class Standardized:
    """``learner`` behind online standardisation (module docstring).

    Parameters
    ----------
    learner : EMRAN
        The learner that sees the standardised data (fresh: it has learned nothing yet).
    warmup : int
        >= 2, samples whose mean and standard deviation fix what ``x_range`` and ``y_range``
        do not declare (unused when both are declared).
    x_range, y_range : array (2, n_inputs) / (2, n_outputs) or None
        Each feature's declared [low, high], mapped onto [-1, 1].
    """

    def __init__(self, learner, warmup: int = 100, x_range=None, y_range=None):
        if not isinstance(learner, EMRAN):
            raise ValueError(f"learner: expected an EMRAN, got {type(learner).__name__}")
        if learner.n_neurons or np.any(learner.bias):
            raise ValueError("learner: expected a fresh learner (it would be fed the "
                             "standardised data from its first sample)")
        if isinstance(warmup, bool) or not isinstance(warmup, int | np.integer) or warmup < 2:
            raise ValueError(f"warmup: expected an integer >= 2, got {warmup!r}")
        self.learner = learner
        self.warmup = int(warmup)
        self.x_range = _checked_range(x_range, learner.n_inputs, "x_range")
        self.y_range = _checked_range(y_range, learner.n_outputs, "y_range")
        m, n = learner.n_inputs, learner.n_outputs
        self._buffer = np.empty((self.warmup, m + n))
        self._count = 0
        self._map = None
        if self.x_range is not None and self.y_range is not None:
            self._map = (*_affine(self.x_range), *_affine(self.y_range))
        self._y_sum = np.zeros(n)

    # ------------------------------------------------------------------ what it knows
    @property
    def n_inputs(self) -> int:
        return self.learner.n_inputs

    @property
    def n_outputs(self) -> int:
        return self.learner.n_outputs

    @property
    def n_neurons(self) -> int:
        return self.learner.n_neurons

    @property
    def ready(self) -> bool:
        """Whether the maps are fixed (declared, or ``warmup`` samples seen)."""
        return self._map is not None

    @property
    def centers_and_scales(self) -> tuple:
        """(c_x, s_x, c_y, s_y), or None while warming up."""
        return None if self._map is None else tuple(a.copy() for a in self._map)

    # ------------------------------------------------------------------ data entry points
    def predict_one(self, x) -> np.ndarray:
        """y_hat for one input ``x`` (m,): the learner's, mapped back; while warming up, the
        mean of the targets seen (zeros before the first)."""
        x = as_vector(x, self.n_inputs, "x")
        check_finite(x, "x")
        if self._map is None:
            return self._y_sum / max(self._count, 1)
        cx, sx, cy, sy = self._map
        return cy + sy * self.learner.predict_one((x - cx) / sx)

    def predict_many(self, X) -> np.ndarray:
        """Predictions for the rows of X (N, m), shape (N, n)."""
        X = as_matrix(X, self.n_inputs, "X")
        if self._map is None:
            return np.tile(self._y_sum / max(self._count, 1), (X.shape[0], 1))
        cx, sx, cy, sy = self._map
        return cy + sy * self.learner.predict_many((X - cx) / sx)

    def learn_one(self, x, y) -> LearnStep:
        """Learn (x, y); the :class:`~emran.network.LearnStep` in the data's units (while
        warming up: the running-mean prediction, nothing grown)."""
        x = as_vector(x, self.n_inputs, "x")
        y = as_vector(y, self.n_outputs, "y")
        check_finite(x, "x")
        check_finite(y, "y")
        if self._map is not None:
            cx, sx, cy, sy = self._map
            step = self.learner.learn_one((x - cx) / sx, (y - cy) / sy)
            prediction = cy + sy * step.prediction
            return step._replace(prediction=prediction, error=y - prediction)
        prediction = self._y_sum / max(self._count, 1)
        self._buffer[self._count] = np.r_[x, y]
        self._count += 1
        self._y_sum += y
        grew = pruned = 0
        if self._count == self.warmup:
            steps = self._fix_and_replay()
            grew, pruned = any(st.grew for st in steps), sum(st.pruned for st in steps)
        return LearnStep(prediction, y - prediction, grew, pruned, self.n_neurons)

    def learn_many(self, X, Y) -> LearnBatch:
        """Learn the rows of X (N, m) and Y (N, n) in order: the same state as a
        :meth:`learn_one` loop (the rows after the warm-up in one compiled call)."""
        X = as_matrix(X, self.n_inputs, "X")
        Y = as_matrix(Y, self.n_outputs, "Y")
        steps = []
        k = 0
        while self._map is None and k < X.shape[0]:
            steps.append(self.learn_one(X[k], Y[k]))
            k += 1
        parts = [LearnBatch(*(np.array(column) for column in zip(*steps, strict=True)))] \
            if steps else []
        if k < X.shape[0]:
            cx, sx, cy, sy = self._map
            batch = self.learner.learn_many((X[k:] - cx) / sx, (Y[k:] - cy) / sy)
            predictions = cy + sy * batch.predictions
            parts.append(batch._replace(predictions=predictions, errors=Y[k:] - predictions))
        return LearnBatch(*(np.concatenate(column) for column in zip(*parts, strict=True)))

    def forget(self, amount) -> None:
        """The learner's :meth:`EMRAN.forget`: its output weights' posterior widened by
        ``amount`` I, in the standardised units of the targets (their variance there is 1 at
        the declared or the warm-up's scale; PAPER-NOTES 33). While warming up it widens the
        prior that the buffered samples are replayed from.

        >>> from emran import EMRAN, EMRANConfig
        >>> net = Standardized(EMRAN(1, 1, EMRANConfig(p0=1.0)), y_range=[[0], [4]],
        ...                    x_range=[[-1], [1]])
        >>> net.forget(0.5)
        >>> float(net.learner.covariance[0, 0])
        1.5
        """
        self.learner.forget(amount)

    def _fix_and_replay(self) -> list:
        """Fix the maps and learn the kept samples in their order; a sample the learner
        refuses (its error overflows, its filter fails) is skipped, as the controller skips
        it, so that one bad row does not lose the others."""
        m = self.n_inputs
        rows = self._buffer[: self._count]
        cx, sx = _affine(self.x_range) or _statistics(rows[:, :m])
        cy, sy = _affine(self.y_range) or _statistics(rows[:, m:])
        self._map = (cx, sx, cy, sy)
        self._buffer = np.empty((0, rows.shape[1]))
        steps = []
        for row in rows:
            try:
                steps.append(self.learner.learn_one((row[:m] - cx) / sx, (row[m:] - cy) / sy))
            except (LearnerRefusal, ArithmeticError):
                continue
        return steps

    # ------------------------------------------------------------------ files
    def save(self, path) -> None:
        """Write the wrapper and its learner to ``path`` (an ``.npz``, no pickle, written
        whole then renamed): ``format``, ``meta`` (JSON: version, warm-up, what is declared,
        samples seen), the maps or the warm-up buffer, and ``learner``, the bytes of the
        learner's own file (:meth:`EMRAN.save`)."""
        with tempfile.TemporaryDirectory() as tmp:
            inner = os.path.join(tmp, "learner.npz")
            self.learner.save(inner)
            with open(inner, "rb") as fh:
                learner_bytes = np.frombuffer(fh.read(), dtype=np.uint8)
        meta = {"version": FORMAT_VERSION, "warmup": self.warmup, "count": self._count,
                "x_range": self.x_range is not None, "y_range": self.y_range is not None,
                "ready": self.ready}
        arrays = {"format": np.array(FORMAT), "meta": np.array(json.dumps(meta)),
                  "buffer": self._buffer[: self._count].copy(), "y_sum": self._y_sum,
                  "learner": learner_bytes}
        for name, declared in (("x_range", self.x_range), ("y_range", self.y_range)):
            if declared is not None:
                arrays[name] = declared
        if self._map is not None:
            arrays["map"] = np.stack([np.r_[self._map[0], self._map[2]],
                                      np.r_[self._map[1], self._map[3]]])
        write_npz(path, arrays)

    @classmethod
    def load(cls, path, backend: str | None = None) -> Standardized:
        """Read a file of :meth:`save`; feeding it data continues as the saved one would.
        Each member is read with a size limit the header implies; the learner's own file is
        read by :meth:`EMRAN.load`, with its limits."""
        try:
            with zipfile.ZipFile(path) as archive:
                meta = json.loads(_member(archive, "meta", _META_BYTES, path).item())
                if meta.get("version") != FORMAT_VERSION or \
                        _member(archive, "format", 256, path).item() != FORMAT:
                    raise ValueError(f"{path}: not an {FORMAT} file of version "
                                     f"{FORMAT_VERSION} (got {meta.get('version')!r})")
                with tempfile.TemporaryDirectory() as tmp:
                    inner = os.path.join(tmp, "learner.npz")
                    with open(inner, "wb") as fh:
                        fh.write(_member(archive, "learner", MAX_STATE_BYTES, path).tobytes())
                    learner = EMRAN.load(inner, backend=backend)
                m, n = learner.n_inputs, learner.n_outputs
                small = 1024 + 8 * 4 * (m + n)
                declared = {name: _member(archive, name, small, path) for name in
                            ("x_range", "y_range") if meta[name]}
                buffer = _member(archive, "buffer",
                                 1024 + 8 * int(meta["warmup"]) * (m + n), path)
                y_sum = _member(archive, "y_sum", small, path)
                mapped = _member(archive, "map", small, path) if meta["ready"] else None
        except (KeyError, zipfile.BadZipFile, json.JSONDecodeError, TypeError) as err:
            raise ValueError(f"{path}: not a readable {FORMAT} file ({err})") from err

        # the learner has learned already: the constructor's freshness check does not apply
        net = cls.__new__(cls)
        net.learner, net.warmup = learner, int(meta["warmup"])
        rows = 0 if meta["ready"] else int(meta["count"])
        if not net.warmup >= 2 or buffer.shape[1:] != (m + n,) or buffer.shape[0] != rows \
                or rows > net.warmup or y_sum.shape != (n,) or not np.isfinite(buffer).all():
            raise ValueError(f"{path}: its warm-up state does not match its learner")
        net.x_range = _checked_range(declared.get("x_range"), m, f"{path}: x_range")
        net.y_range = _checked_range(declared.get("y_range"), n, f"{path}: y_range")
        net._count, net._y_sum = int(meta["count"]), y_sum
        if mapped is not None:
            if mapped.shape != (2, m + n) or not np.isfinite(mapped).all() or \
                    not (mapped[1] > 0).all():
                raise ValueError(f"{path}: its maps must be finite with scales > 0")
            net._map = (mapped[0, :m], mapped[1, :m], mapped[0, m:], mapped[1, m:])
            net._buffer = np.empty((0, m + n))
        else:
            net._map = None
            net._buffer = np.empty((net.warmup, m + n))
            net._buffer[: net._count] = buffer
        return net


def _member(archive: zipfile.ZipFile, name: str, limit: int, path) -> np.ndarray:
    """The array ``name`` of ``archive``, read within ``limit`` bytes by the learner file's own
    bounded reader (:func:`emran.network.emran.read_member`: no object arrays, nothing
    allocated for a member refused)."""
    return read_member(archive, archive.getinfo(f"{name}.npy"), limit, path)
