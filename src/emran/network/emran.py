"""EMRAN: the online RBF learner of the paper's section II (growth, pruning, (A)EKF update).

The class holds the state in two flat buffers (see ``_state``) and runs one observation
through the compiled step (:mod:`emran.network.backends`: the C library that ``emran export``
ships) or the pure numpy functions of ``rbf``, ``growth``, ``pruning`` and ``kalman`` (the
reference; ``backend="numpy"``).
"""

import hashlib
import io
import json
import math
import os
import zipfile
import zlib
from typing import NamedTuple

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from emran.network import _state, backends, parts, rbf
from emran.network import growth as gr
from emran.network import kalman as kf
from emran.network._state import N_ERRORS, N_GATE_RUN, N_GATED, N_NEURONS, N_Q, N_R, N_SEEN
from emran.network._validation import LearnerRefusal, as_matrix, as_vector, check_finite
from emran.network.config import EMRANConfig
from emran.network.parts.update import Dims

FORMAT_VERSION = 6
"""Version of the files :meth:`EMRAN.save` writes: ``meta`` records the learner's parts (slot ->
kind and parameters, :meth:`emran.network.parts.Part.to_dict`) and the file holds the state
arrays those parts own (:func:`saved_arrays`); an array no part of the learner owns is not
saved and starts as in a new learner when read. Files of formats 1 to 5 (``meta`` holds the
flat config, each format the arrays of :data:`FIELDS_SINCE`) still load."""
V3_FIELDS = ("linear_tail", "relative_thresholds", "scale_window")
V4_FIELDS = ("joint_output_weights", "process_noise_ratio")
V5_FIELDS = ("tail_per_output",)
FIELDS_SINCE = {3: V3_FIELDS, 4: V4_FIELDS, 5: V5_FIELDS}
"""The config fields formats 3 to 5 added: a file of an older format holds a config that sets
none of a later one's fields away from its default (format 3 also added the ``tail`` and
``input_stats`` arrays, format 2 the gate counters and ``vb_state``)."""
LATER_FIELDS = tuple(f for fields in FIELDS_SINCE.values() for f in fields)
_LATER_ARRAYS = {"tail": 3, "input_stats": 3, "vb_state": 2}  # the format that added each


def _legacy_format(config) -> int:
    """The format, 2 to 5, that emran before format 6 wrote for a learner of ``config``: the
    oldest whose fields (:data:`FIELDS_SINCE`) hold it."""
    defaults = EMRANConfig()
    changed = {f for f in LATER_FIELDS if getattr(config, f) != getattr(defaults, f)}
    return max((version for version, fields in FIELDS_SINCE.items()
                if changed.intersection(fields)), default=_V2)


def saved_arrays(config) -> tuple[str, ...]:
    """The state arrays a learner file of ``config`` holds: those its parts own
    (:attr:`emran.network.parts.Part.STATE`), in slot order."""
    return tuple(dict.fromkeys(key for part in config.parts.values() if part is not None
                               for key in part.state()))


def held_arrays(views, L, no, nu) -> dict:
    """The float and per-neuron arrays of a learner file (:data:`_state.FILE_ARRAYS`), copied
    from ``views`` (a learner's named views, or the C learner's) at L neurons, ``no`` and
    ``nu`` the sides of the output block and of the full covariance there."""
    return {key: views[view][_state.held_part(rule, L, no, nu)].copy()
            for key, view, rule in _state.FILE_ARRAYS}


def learner_meta(config, n_inputs, n_outputs, seed) -> str:
    """The ``meta`` JSON of a learner file: the parts by slot, the sizes and the seed."""
    parts = {slot: None if part is None else part.to_dict()
             for slot, part in config.parts.items()}
    return json.dumps({"parts": parts, "n_inputs": n_inputs, "n_outputs": n_outputs,
                       "seed": seed})


def config_of_meta(meta: dict, version: int) -> EMRANConfig:
    """The configuration a learner file's decoded ``meta`` describes: its parts (format 6) or
    its flat config (formats 1 to 5); ValueError if it is not a valid one."""
    if version < FORMAT_VERSION:
        return EMRANConfig.from_json(json.dumps(meta["config"]))
    recorded = meta["parts"]
    if not isinstance(recorded, dict):
        raise ValueError("parts must be an object")
    return EMRANConfig.compose(**{slot: parts.part_from_dict(slot, data)
                                  for slot, data in recorded.items()})


_V2 = 2
_COUNTERS = (N_NEURONS, N_SEEN, N_ERRORS, N_R, N_Q, N_GATED, N_GATE_RUN)
_COUNTERS_V1 = 5  # format 1 saved the first five (no gate, no "vb" state)
_INITIAL_CAPACITY = 16
_F64 = np.dtype(np.float64)
MAX_STATE_BYTES = 2**31  # a configuration needing more state than this is refused
WIDTH_MIN = float(np.sqrt(np.finfo(np.float64).tiny))
"""The smallest width a file may hold whatever its width_floor: beta^2 is then a normal double,
so that d^2 / beta^2 of (3) is a number (a subnormal beta, 1e-320, squares to 0)."""
_NPY_OVERHEAD = 4096  # bytes of an .npy member beyond its data: the magic and its header
_META_BYTES = 2**20  # the JSON header: a config and three sizes, a few kB
_CHECKSUM_CHARS = 64  # a SHA-256 in hex
_MEMBERS = frozenset(("format_version", "meta", "checksum", "counters", "bias", "weights",
                      "centers", "widths", "tail", "input_stats", "P_lambda0", "P_blocks",
                      "P_full", "error_window", "measurement_noise_window",
                      "process_noise_window", "low_counts", "vb_state"))
_UNREADABLE = (zipfile.BadZipFile, EOFError, ValueError, zlib.error, NotImplementedError)
Q_MIN_RELATIVE = 1e-12  # the "vb" estimator keeps q in [max(q_floor, 1e-12 p0), p0]
_FAILED = ("the update failed (innovation covariance S not positive definite, or a non-finite "
           "result); the learner's state is unchanged")
_OVERFLOW = ("y is too far from the prediction (||y - y_hat||^2 overflows); the learner's state "
             "is unchanged")
_RANGE = ("x is beyond the learner's range (x / input_scale, its squared distance to every "
          "centre, the inputs' running variance or the new neuron's width overflows); the "
          "learner's state is unchanged")


class LearnStep(NamedTuple):
    """What one :meth:`EMRAN.learn_one` call did.

    ``prediction`` and ``error`` (n,) are y_hat(k) = h(chi(k)) before the update and
    e(k) = y(k) - y_hat(k); ``grew`` says whether a neuron was allocated, ``pruned`` how many
    were removed, ``n_neurons`` the count L afterwards, ``gated`` whether the innovation gate
    (``EMRANConfig.gate_probability``) rejected the sample (then nothing was learned).
    """

    prediction: np.ndarray
    error: np.ndarray
    grew: bool
    pruned: int
    n_neurons: int
    gated: bool = False


class LearnBatch(NamedTuple):
    """What one :meth:`EMRAN.learn_many` call did, a row per sample (as :class:`LearnStep`):
    ``predictions``, ``errors`` (N, n); ``grew``, ``gated`` (N,) bool; ``pruned``,
    ``n_neurons`` (N,) int."""

    predictions: np.ndarray
    errors: np.ndarray
    grew: np.ndarray
    pruned: np.ndarray
    n_neurons: np.ndarray
    gated: np.ndarray


_new_tuple = tuple.__new__


def write_npz(path, arrays: dict) -> None:
    """``arrays`` as an ``.npz`` archive at ``path`` (no pickle), written whole under a
    temporary name, then renamed over the target: a reader never sees half a file."""
    path = os.fspath(path)
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


class EMRAN:
    """Extended minimal resource allocating network with an (adaptive) EKF.

    Starts with no neurons and lambda_0 = 0 (covariance p0 I); each observation either grows a
    neuron (4)-(9), (14) or updates the parameters (the winner's with ``winner_only``, all of
    them otherwise) and then applies the pruning rule (15). See :class:`EMRANConfig`.

    Parameters
    ----------
    n_inputs, n_outputs : int
        m and n of the paper, >= 1.
    config : EMRANConfig, optional
        Defaults to ``EMRANConfig.paper()``.
    seed : int, optional
        Stored and saved for reproducibility bookkeeping; the algorithm itself makes no random
        choice, so two learners fed the same data are identical whatever their seeds.
    backend : {None, "c", "numpy"}
        The compiled step ("c": the C library that ``emran export`` ships,
        :mod:`emran.network.backends`) or the pure numpy reference; both compute the same
        maths. None chooses the C, or the reference on an install without the extension.

    Examples
    --------
    >>> import numpy as np
    >>> from emran import EMRAN, EMRANConfig
    >>> net = EMRAN(n_inputs=1, n_outputs=1, config=EMRANConfig.paper(), seed=0)
    >>> rng = np.random.default_rng(0)
    >>> for x in rng.uniform(-4, 4, size=(300, 1)):
    ...     step = net.learn_one(x, np.sin(x))
    >>> 0 < net.n_neurons <= 40
    True
    >>> float(abs(net.predict_one(np.array([1.0]))[0] - np.sin(1.0))) < 0.1
    True
    """

    def __init__(self, n_inputs, n_outputs, config=None, seed=None, backend=None):
        for name, v in (("n_inputs", n_inputs), ("n_outputs", n_outputs)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        config = EMRANConfig.paper() if config is None else config
        if not isinstance(config, EMRANConfig):
            raise ValueError(f"config must be an EMRANConfig, got {type(config).__name__}")
        if config.input_scale is not None and len(config.input_scale) != n_inputs:
            raise ValueError(
                f"config.input_scale must have n_inputs={n_inputs} entries, "
                f"got {len(config.input_scale)}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                                 or seed < 0):
            raise ValueError(f"seed must be None or an integer >= 0, got {seed!r}")
        if backend is not None and backend not in backends.BACKENDS:
            raise ValueError(f"backend must be None or one of {backends.BACKENDS}, "
                             f"got {backend!r}")
        backend = backends.default_backend(config) if backend is None else backend
        self._m, self._n = int(n_inputs), int(n_outputs)
        self._config = config
        self.seed = None if seed is None else int(seed)
        self._backend = backend
        self._kernel = backends.make(backend, config, n_inputs, n_outputs)  # None: numpy
        self._xshape = (self._m,)
        # the tail's width mt (0: no tail), PAPER-NOTES 19, 38
        self._tail = rbf.tail_width(config, self._m)
        self._relative = config.relative_thresholds
        self._joint = config.joint_output_weights
        parts = config.parts  # the parts whose reference steps the numpy path runs
        self._noise, self._update = parts["noise"], parts["update"]
        self._thresholds = parts["thresholds"]
        self._prune, self._gate = parts["prune"], parts["gate"]
        self._dims = Dims(self._m, self._n, _state.linear_size(self._n, self._tail),
                          self._tail)
        self._nl = self._dims.nl
        # the most neurons the buffers may ever hold: max_neurons, whose state is checked
        # against the memory limit now, or without one the most that fit in that limit
        need = self._state_bytes(config.max_neurons or _INITIAL_CAPACITY)
        if need > MAX_STATE_BYTES:
            raise ValueError(
                f"config.max_neurons={config.max_neurons} would need {need / 2**30:.3g} GiB of "
                f"state for n_inputs={self._m}, n_outputs={self._n}"
                f"{'' if config.winner_only else ' with the full covariance'} (limit "
                f"{MAX_STATE_BYTES / 2**30:.3g} GiB): lower max_neurons"
                f"{'' if config.winner_only else ' or set winner_only=True'}")
        self._limit = config.max_neurons or self._largest_capacity()
        self._cfg_f, self._cfg_i = _pack_config(config, self._m, self._n)  # m + 23 floats
        self._scale = self._cfg_f[_state.CFG_F:].copy()
        # the buffers start small and double up to the limit (make_room), so that a large
        # capacity costs memory only once the network has grown into it
        capacity = min(self._limit, _INITIAL_CAPACITY)
        self._segments = self._layout(capacity)
        self._fs, self._is = _state.allocate(self._segments, self._cfg_f, self._cfg_i)
        self._capacity = capacity
        self._bind()
        self._v["r_ring"][:] = config.measurement_noise0  # window seeds, PAPER-NOTES 4
        self._v["q_ring"][:] = config.process_noise0
        vb = self._v["vb"]  # alpha = 1, beta = sigma_v^2(0): the prior R is sigma_v^2(0)
        vb[0], vb[1 : 1 + self._n], vb[1 + 2 * self._n] = 1.0, config.measurement_noise0, 1.0
        vb[3 + 2 * self._n] = min(max(config.process_noise0, self._cfg_f[_state.Q_MIN]),
                                  self._cfg_f[_state.Q_MAX])
        nl = self._nl  # lambda_0 (and A) start at 0 with covariance p0 I, PAPER-NOTES 7, 19
        if config.winner_only:
            self._v["P0"][:nl, :nl] = config.p0 * np.eye(nl)
        else:
            self._v["Pf"][:nl, :nl] = config.p0 * np.eye(nl)

    # ------------------------------------------------------------------ read-only state
    @property
    def config(self):
        """The :class:`EMRANConfig` (fixed for the learner's life)."""
        return self._config

    @property
    def backend(self):
        """"c" (the compiled step) or "numpy" (the reference)."""
        return self._backend

    @property
    def n_inputs(self):
        return self._m

    @property
    def n_outputs(self):
        return self._n

    @property
    def n_neurons(self):
        """L, the number of hidden neurons."""
        return int(self._is[N_NEURONS])

    @property
    def centers(self):
        """c_z, shape (L, m), in the scaled input space (``config.input_scale``)."""
        return self._v["centers"][: self.n_neurons].copy()

    @property
    def widths(self):
        """beta_z, shape (L,)."""
        return self._v["widths"][: self.n_neurons].copy()

    @property
    def weights(self):
        """lambda_z, shape (L, n)."""
        return self._v["weights"][: self.n_neurons].copy()

    @property
    def bias(self):
        """lambda_0, shape (n,)."""
        return self._v["bias"].copy()

    @property
    def tail(self):
        """A of the linear tail, shape (n, m) (PAPER-NOTES 19), or None without it."""
        return self._v["tail"].copy() if self._tail else None

    @property
    def process_noise(self):
        """Current sigma_eta^2: the mean of the process-noise window (20), or the "vb"
        estimator's q."""
        return self._noise.held_process(self._v)

    @property
    def measurement_noise(self):
        """Current diagonal of R, shape (n,): the means of the measurement-noise windows (21),
        or beta / alpha of the "vb" estimator."""
        return self._current_noise()

    @property
    def n_gated(self):
        """How many samples the innovation gate rejected so far."""
        return int(self._is[N_GATED])

    @property
    def covariance(self):
        """The posterior P over w of (10) (the linear part first, PAPER-NOTES 19), shape
        (nu, nu); block-diagonal in winner mode."""
        return self._update.covariance(self._v, self._dims, self.n_neurons)

    # ------------------------------------------------------------------ data entry points
    def predict_one(self, x):
        """y_hat = h(chi) of (1) for one input ``x`` (m,), shape (n,)."""
        if (type(x) is not np.ndarray or x.dtype is not _F64 or x.shape != self._xshape
                or not x.flags.c_contiguous):
            x = as_vector(x, self._m, "x")
        out = np.empty(self._n)
        if self._kernel is not None:
            if not self._kernel.predict(x, out):
                raise LearnerRefusal("x must contain only finite values (no NaN or inf)")
            return out
        check_finite(x, "x")
        return self._predict_numpy(x / self._scale)

    def learn_one(self, x, y):
        """Learn one observation (chi(k), y(k)): x (m,), y (n,) -> :class:`LearnStep`.

        ``prediction`` and ``error`` of the result are fresh arrays owned by the caller.
        A sample the learner refuses (x or y not finite, or ||y - y_hat||^2 overflowing)
        raises :class:`~emran.network.LearnerRefusal` (a ValueError), a failed filter update
        ArithmeticError; either way the state is unchanged.
        """
        if self._kernel is not None:
            fields = self._kernel.learn_one(x, y)
            if fields is None:  # not exactly float64 vectors of the sizes: converted (copies)
                fields = self._kernel.learn_one(np.array(as_vector(x, self._m, "x")),
                                                np.array(as_vector(y, self._n, "y")))
            if type(fields) is int:
                _raise_for(fields)
            if fields[4] == self._capacity:
                self._room_after(fields[4])  # so that the next step has room to grow
            # tuple.__new__ builds the same LearnStep at about half the cost of its __new__
            return _new_tuple(LearnStep, fields)
        x, y = as_vector(x, self._m, "x"), as_vector(y, self._n, "y")
        check_finite(x, "x")
        check_finite(y, "y")
        out = np.empty((2, self._n))  # rows y_hat, e
        code = self._learn_numpy(x / self._scale, y, out)
        if code < 0:
            _raise_for(code)
        L = code >> 32  # the result code: grew + 2 gated + 4 pruned + 2^32 L
        if L == self._capacity:
            self._room_after(L)
        return _new_tuple(LearnStep, (out[0], out[1], code & 1 == 1,
                                      (code >> 2) & 0x3FFFFFFF, L, code & 2 == 2))

    def learn_many(self, X, Y):
        """Learn the rows of X (N, m) and Y (N, n) in order in one compiled call; the state
        afterwards is bit-identical to a :meth:`learn_one` loop. Returns a :class:`LearnBatch`.

        X and Y are validated whole before anything is learned. If a row's update fails
        (ArithmeticError) or its error overflows (LearnerRefusal), the rows before it stay
        learned, the state is as after the last of them, and the message names the row.

        >>> import numpy as np
        >>> net = EMRAN(1, 1)
        >>> X = np.linspace(-1, 1, 50)[:, None]
        >>> batch = net.learn_many(X, np.sin(X))
        >>> batch.predictions.shape, int(batch.n_neurons[-1]) == net.n_neurons
        ((50, 1), True)
        """
        X, Y = self._rows(X, Y)
        N = X.shape[0]
        out = np.empty((N, 2, self._n))
        codes = np.zeros(N, dtype=np.int64)
        k = 0
        while k < N:
            if self._kernel is not None:  # returns after a row that fills growable buffers
                k = self._kernel.learn_many(X, Y, k, out, codes, self.buffers_can_grow)
            else:
                codes[k] = self._learn_numpy(X[k] / self._scale, Y[k], out[k])
                k += 1 if codes[k] >= 0 else 0
            if k < N and codes[k] < 0:
                _raise_for(codes[k], f"row {k}: ")
            self._room_after(int(codes[k - 1] >> 32))
        return LearnBatch(out[:, 0], out[:, 1], (codes & 1).astype(bool),
                          (codes >> 2) & 0x3FFFFFFF, codes >> 32, (codes & 2).astype(bool))

    def predict_many(self, X):
        """Predictions for the rows of X (N, m) in one compiled call, shape (N, n)."""
        X = as_matrix(X, self._m, "X")
        out = np.empty((X.shape[0], self._n))
        if self._kernel is not None:
            self._kernel.predict_many(X, out)
        else:
            for k, x in enumerate(X):
                out[k] = self._predict_numpy(x / self._scale)
        return out

    def forget(self, amount):
        """Widen the posterior of every output weight: P+ <- P+ + ``amount`` I on the rows of
        lambda_0, A and each lambda_z, the sigma_eta^2 I term of (13) applied once to the
        output layer (PAPER-NOTES 33), so that what follows outweighs what was learned
        before. The centres, widths and their covariance are kept. ``amount`` is in the
        units of the weights' variance (the prior is ``p0``). Call it when the function is
        known to have changed (a robot that grasps a payload): no test in the library finds
        such a change unaided (PAPER-NOTES 33).

        >>> net = EMRAN(1, 1, EMRANConfig(p0=1.0))
        >>> net.forget(0.5)
        >>> float(net.covariance[0, 0])
        1.5
        """
        if isinstance(amount, bool) or not isinstance(amount, int | float | np.floating) \
                or not math.isfinite(amount) or amount < 0:
            raise ValueError(f"amount: expected a finite number >= 0, got {amount!r}")
        if self.config.update_rule != "ekf":
            raise ValueError("forget: the 'lms' update rule keeps no covariance to widen")
        self._update.forget(self._v, self._dims, self.n_neurons, amount)

    def partial_fit(self, X, Y):
        """Learn the rows of X (N, m) and Y (N, n) in order (:meth:`learn_many`); returns self."""
        self.learn_many(X, Y)
        return self

    def predict(self, X):
        """Predictions for the rows of X (N, m), shape (N, n) (:meth:`predict_many`)."""
        return self.predict_many(X)

    def _rows(self, X, Y):
        X = as_matrix(X, self._m, "X")
        Y = as_matrix(Y, self._n, "Y")
        if X.shape[0] != Y.shape[0]:
            raise ValueError(f"X and Y must have the same number of rows, got {X.shape[0]} "
                             f"and {Y.shape[0]}")
        return X, Y

    # ------------------------------------------------------------------ numpy reference path
    def _active(self):
        L = self.n_neurons
        v = self._v
        return L, v["bias"], v["weights"][:L], v["centers"][:L], v["widths"][:L]

    def _tail_or_none(self):
        return self._v["tail"] if self._tail else None

    def _predict_numpy(self, xs):
        _, bias, W, C, S = self._active()
        return rbf.predict(xs, bias, W, C, S, self._tail_or_none())

    def _learn_numpy(self, xs, y, out):
        """The reference step; returns the kernel's result code (negative: state unchanged)."""
        if not np.isfinite(xs).all():  # x / input_scale overflows
            return -5
        cfg, v, ist = self.config, self._v, self._is
        L, bias, W, C, S = self._active()
        with np.errstate(over="ignore"):  # a d^2 that overflows gives phi = 0, as in the C
            y_hat = rbf.predict(xs, bias, W, C, S, self._tail_or_none())  # (1)
        e = y - y_hat
        out[0] = y_hat
        out[1] = e
        with np.errstate(over="ignore"):
            e2 = e @ e
        if not np.isfinite(e2):
            return -4
        with np.errstate(over="ignore", invalid="ignore"):
            r, d = gr.nearest_center(xs, C)  # (6), also the winner
        if L and not np.isfinite(d):  # x so far from every centre that each d^2 overflows
            return -5
        if not self._thresholds.admits(v, xs):
            return -5
        saved = self._fs.copy(), self._is.copy()  # the reference path restores by copy
        ist[N_ERRORS] = kf.push(v["err_ring"], ist[N_ERRORS], e2)
        with np.errstate(over="ignore"):  # two errors near the overflow: inf, as compiled
            e_rms = gr.rms_error(v["err_ring"], int(ist[N_ERRORS]))  # (5)
        if self._gate is not None:
            if self._gate.rejects(self._innovation_statistic(xs, e, r), self._cfg_f[_state.GATE],
                                  ist[N_GATE_RUN]):
                self._fs[:], self._is[:] = saved
                ist[N_SEEN] += 1
                ist[N_GATE_RUN] += 1
                ist[N_GATED] += 1
                return 2 + (L << 32)
            ist[N_GATE_RUN] = 0
        E1, E2, E3 = self._thresholds.at(int(ist[N_SEEN]), self._noise, v)  # before this sample
        ist[N_SEEN] += 1
        room = L < ist[_state.CAPACITY] and E3 > 0.0  # relative E3 needs a spread first
        grew = room and gr.is_novel(np.sqrt(e2), e_rms, d, E1, E2, E3)
        if grew:
            self._grow_numpy(xs, e, d, E3)
        elif self._update.FILTERED:
            try:
                with np.errstate(over="ignore", invalid="ignore"):
                    self._ekf_numpy(xs, e, r)
            except (np.linalg.LinAlgError, FloatingPointError):
                self._fs[:], self._is[:] = saved
                return -3
        else:
            self._update.step(self._v, self._dims, xs, e, r, L, cfg.width_floor)
        pruned = 0 if self._prune is None else self._prune_numpy(xs)
        self._thresholds.observe(v, xs)  # finite: checked before the step
        return int(grew) + 4 * pruned + (self.n_neurons << 32)  # the kernel's result code

    def _innovation_statistic(self, xs, e, r):
        """e^T S^-1 e of the gate, S = R + H^T P- H with R and q before this sample."""
        w, P_post, H = self._update.subproblem(self._v, self._dims, xs, r, self.n_neurons)
        P_prior = kf.prior_covariance(P_post, self.process_noise)
        S = np.diag(self._current_noise()) + H.T @ P_prior @ H
        try:
            return float(e @ cho_solve(cho_factor(S, lower=True), e))
        except (np.linalg.LinAlgError, ValueError):  # ValueError: an S that is not finite
            return np.inf

    def _current_noise(self):
        """Diagonal of R held now: beta / alpha of the "vb" state, else the window means."""
        return self._noise.held(self._v)

    def _grow_numpy(self, xs, e, d, E3):
        cfg, v = self.config, self._v
        L = self.n_neurons
        lam, c, beta = gr.allocate(xs, e, d, cfg.overlap, E3, cfg.width_floor)  # (7)-(9)
        v["weights"][L], v["centers"][L], v["widths"][L] = lam, c, beta
        v["counts"][L] = 0
        self._update.enlarge(v, self._dims, L, cfg.p0)  # (14)
        self._is[N_NEURONS] = L + 1

    def _output_size(self, L):
        """Side of the output block of P at L neurons (0 in full mode)."""
        return self._update.output_size(self._dims, L)

    def _ekf_numpy(self, xs, e, r):
        """(A)EKF step; raises LinAlgError or FloatingPointError (the caller restores)."""
        v, d, L = self._v, self._dims, self.n_neurons
        w, P_post, H = self._update.subproblem(v, d, xs, r, L)
        q = self.process_noise  # this step's q: last step's estimate
        P_prior = kf.prior_covariance(P_post, q)
        q_bounds = self._cfg_f[_state.Q_MIN], self._cfg_f[_state.Q_MAX]
        R = self._noise.estimate(v, self._is, e, H, P_prior, P_post, q, q_bounds)  # its part's
        if not np.isfinite(R).all():  # an overflowed window: refused before S, as compiled
            raise FloatingPointError("non-finite measurement noise")
        w, P_post = kf.ekf_update(w, P_prior, H, e, R)  # (11)-(13) or (16)-(19)
        if not (np.isfinite(w).all() and np.isfinite(P_post).all()
                and np.isfinite(v["q_ring"]).all()):
            raise FloatingPointError("non-finite update")
        self._update.store(v, d, w, r, L, self.config.width_floor)
        self._update.commit(v, d, P_post, r, L, self.config.tail_per_output)

    def _prune_numpy(self, xs):
        """(15) by the pruning part; the neurons removed."""
        L = self.n_neurons
        if L == 0:
            return 0
        kept = self._prune.step(self._v, self._dims, xs, L, self._update)
        self._is[N_NEURONS] = kept
        return L - kept

    # ------------------------------------------------------------------ compiled callers
    def kernel_buffers(self):
        """(fs, ist): the state as the two flat buffers every backend reads and writes in
        place (this learner's own memory, not copies; ``emran.network._state``)."""
        return self._fs, self._is

    def kernel_handle(self):
        """(handle, ist): what the C entry points of :mod:`emran.network.kernels` take, the
        C learner bound to this learner's buffers (its own memory; the contract is in that
        module). Only a learner on the ``"c"`` backend has one (ValueError otherwise)."""
        if self._backend != "c":
            raise ValueError(f"kernel_handle: a learner on the 'c' backend has one, this one "
                             f"runs on {self._backend!r}")
        return self._kernel.handle, self._is

    @property
    def capacity(self):
        """The most neurons this learner ever holds: ``config.max_neurons``, or without one the
        most whose state fits in :data:`MAX_STATE_BYTES`. At the capacity a novel sample
        updates the existing neurons instead of growing one."""
        return self._limit

    @property
    def buffers_can_grow(self):
        """Whether the buffers hold fewer neurons than :attr:`capacity`, so that a step that
        fills them needs :meth:`make_room` (the contract of :mod:`emran.network.kernels`)."""
        return self._capacity < self._limit

    def make_room(self) -> bool:
        """Enlarge the buffers if the network fills them and they are below :attr:`capacity`
        (double them, up to it), as :meth:`learn_one` does after a step that fills them; True
        if it did (the buffers of :meth:`kernel_buffers` are then new ones)."""
        return self._room_after(self.n_neurons)

    def _room_after(self, L):
        """Double the buffers, up to the capacity, when a step left them full; True if it
        did."""
        if L == self._capacity and self._capacity < self._limit:
            self._reallocate(min(2 * L, self._limit))
            return True
        return False

    def _layout(self, capacity):
        """This learner's float buffer for ``capacity`` neurons: ``_state.layout``'s table."""
        cfg = self.config
        return _state.layout(self._n, self._m, capacity, cfg.rms_window,
                             cfg.measurement_noise_window, cfg.process_noise_window,
                             cfg.winner_only, _state.CFG_F + self._m, self._tail, self._relative,
                             self._joint)

    def _state_bytes(self, capacity):
        """Bytes of the state buffers for ``capacity`` neurons (this learner's sizes)."""
        return 8 * sum(math.prod(shape) for _, shape in self._layout(capacity))

    def _largest_capacity(self):
        """The most neurons whose state fits in :data:`MAX_STATE_BYTES` (the size of the state
        grows with the capacity, so a bisection finds it); >= the initial capacity, which the
        constructor checked."""
        low, high = _INITIAL_CAPACITY, 2 * _INITIAL_CAPACITY
        while self._state_bytes(high) <= MAX_STATE_BYTES:
            low, high = high, 2 * high
        while high - low > 1:  # state_bytes(low) fits, state_bytes(high) does not
            mid = (low + high) // 2
            low, high = (mid, high) if self._state_bytes(mid) <= MAX_STATE_BYTES else (low, mid)
        return low

    # ------------------------------------------------------------------ storage
    def _bind(self):
        self._v = _state.views(self._fs, self._is, self._segments, self._n)
        if self._kernel is not None:
            self._kernel.bind(self._fs, self._is, self._v)

    def __getstate__(self):
        # The named views point into the two flat buffers; a copy (copy.deepcopy, or the
        # in-memory pickling that multiprocessing and river's clone use) must rebuild them
        # over its own buffers instead of keeping views into the original's.
        # The compiled backend holds pointers into them too: it is made again.
        state = self.__dict__.copy()
        del state["_v"], state["_kernel"]
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        # buffers unpickled read-only (a memory map) are copied, so that the learner learns
        self._fs, self._is = (b if b.flags.writeable else b.copy() for b in (self._fs, self._is))
        self._kernel = backends.make(self._backend, self._config, self._m, self._n)
        self._bind()

    def _reallocate(self, capacity):
        old, L = self._v, self.n_neurons
        self._segments = self._layout(capacity)
        fs, ist = _state.allocate(self._segments, self._cfg_f, self._cfg_i)
        ist[list(_COUNTERS)] = self._is[list(_COUNTERS)]
        self._fs, self._is = fs, ist
        self._bind()
        self._capacity = capacity
        no, nu = self._held_sides(L)
        for _, view, rule in _state.FILE_ARRAYS:
            index = _state.held_part(rule, L, no, nu)
            self._v[view][index] = old[view][index]

    def state_arrays(self) -> dict:
        """Every piece of state as named arrays, trimmed to the active neurons (copies): the
        arrays of a learner file (:data:`emran.network._state.FILE_ARRAYS`), whether or not
        this learner's parts use them (a file holds those of :func:`saved_arrays`; the
        exporter's C learner takes them all)."""
        L = self.n_neurons
        return {"counters": self._is[list(_COUNTERS)].copy(),
                **held_arrays(self._v, L, *self._held_sides(L))}

    def _held_sides(self, L):
        """(no, nu): the sides of the output block and of the full covariance at L neurons."""
        return self._output_size(L), self._nl + L * rbf.block_size(self._m, self._n)

    def save(self, path):
        """Write the learner to ``path`` as an ``.npz`` archive (no pickle), whole (a
        temporary name, then a rename).

        Contents: ``format_version`` (:data:`FORMAT_VERSION`), ``meta`` (JSON: the parts by
        slot, n_inputs, n_outputs, seed; :func:`learner_meta`), the state arrays its parts own
        (:func:`saved_arrays`) and ``checksum``, a SHA-256 over all of them; :meth:`load`
        refuses a file whose version or checksum does not match.
        """
        state = self.state_arrays()
        arrays = {"format_version": np.array(FORMAT_VERSION),
                  "meta": np.array(learner_meta(self.config, self._m, self._n, self.seed)),
                  **{key: state[key] for key in saved_arrays(self.config)}}
        arrays["checksum"] = np.array(state_checksum(arrays))
        write_npz(path, arrays)

    @classmethod
    def load(cls, path, backend=None):
        """Read a learner written by :meth:`save`; feeding it data continues bit-identically.

        The cost is bounded by the header before anything else is read: ``format_version``
        and ``meta`` are read first, each with a size limit; the learner the header describes
        is checked against :data:`MAX_STATE_BYTES` (the constructor's check) before it is
        allocated; then every member is read only if its uncompressed size is within what the
        header's sizes imply. Values a learner could not learn from are refused by name: any
        non-finite entry, a width below the config's ``width_floor``, a covariance that is
        not symmetric positive semi-definite to rounding (:data:`COVARIANCE_ROUNDING`).
        """
        with open(path, "rb") as fh:
            try:
                archive = zipfile.ZipFile(fh)
            except _UNREADABLE as err:  # not a zip archive, or a corrupt one
                raise _unreadable(path, err) from err
            with archive:
                return cls._read(archive, path, backend)

    @classmethod
    def _read(cls, archive, path, backend):
        """load's body on the open archive: header first, then each member within its limit."""
        members = {}
        for info in archive.infolist():
            key = info.filename.removesuffix(".npy")
            if key not in _MEMBERS or key + ".npy" != info.filename:
                raise _unreadable(path, f"unexpected member {info.filename!r}")
            members[key] = info

        def member(key, limit):
            return read_member(archive, members[key], limit, path)

        if "format_version" not in members or "checksum" not in members:
            raise ValueError(f"{path!s} is not an emran learner file (no format_version)")
        arrays = {"format_version": member("format_version", _NPY_OVERHEAD + 8)}
        try:
            version = int(arrays["format_version"])
        except (TypeError, ValueError) as err:
            raise ValueError(f"{path!s}: format_version must be an integer") from err
        if version not in range(1, FORMAT_VERSION + 1):
            raise ValueError(f"{path!s} has format_version {version}; this emran reads "
                             f"versions 1 to {FORMAT_VERSION}")
        if "meta" not in members:
            raise ValueError(f"{path!s} has an invalid header: no meta")
        arrays["meta"] = member("meta", _META_BYTES)
        try:
            meta = json.loads(str(arrays["meta"]))
            config = config_of_meta(meta, version)
            # the constructor checks the sizes against the memory limit before allocating
            net = cls(meta["n_inputs"], meta["n_outputs"], config, meta["seed"], backend)
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{path!s} has an invalid header: {err}") from err
        if version < FORMAT_VERSION and _legacy_format(config) != max(version, _V2):
            raise ValueError(  # format 1 learners read as format 2 ones
                f"{path!s}: format_version {version} does not match its config "
                f"({', '.join(f'{f}={getattr(config, f)!r}' for f in LATER_FIELDS)})")
        held = (saved_arrays(config) if version == FORMAT_VERSION else
                [k for k in net.state_arrays() if version >= _LATER_ARRAYS.get(k, 1)])
        n_counters = _COUNTERS_V1 if version == 1 else len(_COUNTERS)
        if "counters" in members:
            arrays["counters"] = member("counters", _NPY_OVERHEAD + 8 * n_counters)
        L = net._neurons_in(arrays.get("counters"), n_counters, path)
        shapes = net._shapes(L)
        for key in members.keys() - arrays.keys():
            if key == "checksum":
                arrays[key] = member(key, _NPY_OVERHEAD + 4 * _CHECKSUM_CHARS)
            elif key in held:
                arrays[key] = read_member(archive, members[key],
                                           _NPY_OVERHEAD + 8 * math.prod(shapes[key]), path,
                                           shapes[key])
            else:  # a member this format and config do not have
                raise ValueError(f"{path!s} has an array {key!r} that its header's format "
                                 f"{version} and config do not have")
        stored = str(arrays.pop("checksum"))
        if state_checksum(arrays) != stored:
            raise ValueError(f"{path!s} is corrupt or was altered (checksum mismatch)")
        if version == 1:  # no gate counters: they start at 0
            arrays["counters"] = np.concatenate(
                [arrays["counters"], np.zeros(len(_COUNTERS) - _COUNTERS_V1, dtype=np.int64)])
        missing = [key for key in held if key not in arrays]
        if missing:
            raise ValueError(f"{path!s} has no array {missing[0]!r}")
        # an array the file does not hold (no part of the learner owns it, or its format
        # predates it) starts as in a new learner: the pruning counters of a learner without
        # pruning are zeros, one per neuron
        fresh = net.state_arrays()
        fresh["low_counts"] = np.zeros(L, dtype=np.int64)
        arrays = {**fresh, **arrays}
        net._restore(arrays, L, shapes, path)
        return net

    def _neurons_in(self, counters, size, path):
        """L from the saved counters (``size`` of them), checked against the capacity."""
        if (counters is None or counters.shape != (size,)
                or counters.dtype.kind not in "iu" or (counters < 0).any()):
            raise ValueError(f"{path!s}: counters must be {len(_COUNTERS)} non-negative integers")
        L = int(counters[0])
        if L > self._limit:
            raise ValueError(
                f"{path!s}: {L} neurons exceed the config's max_neurons {self._limit}"
                if self.config.max_neurons is not None else
                f"{path!s}: {L} neurons exceed the capacity {self._limit} (the most whose "
                f"state fits in {MAX_STATE_BYTES / 2**30:.3g} GiB)")
        return L

    def _shapes(self, L):
        """The shape of every state array of this learner at L neurons (:meth:`state_arrays`),
        whatever its buffers hold now."""
        no, nu = self._held_sides(L)
        shapes = _state.view_shapes(self._layout(max(L, 1)), self._n)
        return {key: _state.held_shape(shapes[view], rule, L, no, nu)
                for key, view, rule in _state.FILE_ARRAYS}

    def _restore(self, arrays, L, shapes, path):
        """Check every saved array against the header, then copy it in (load's last part)."""
        cfg, n, m = self.config, self._n, self._m
        for key in shapes:  # their shapes and dtypes were checked as they were read
            a = arrays.get(key)
            if a is None:
                raise ValueError(f"{path!s} has no array {key!r}")
            if not np.isfinite(a).all():
                raise ValueError(f"{path!s}: {key} must contain only finite values")
        vb = arrays["vb_state"]
        signs = {  # name: (values, strictly positive?)
            "low_counts": (arrays["low_counts"], False),
            "error_window": (arrays["error_window"], False),
            "measurement_noise_window": (arrays["measurement_noise_window"], True),
            "process_noise_window": (arrays["process_noise_window"], False),
            "vb_state": (np.r_[vb[: 1 + n], vb[1 + 2 * n], vb[3 + 2 * n]], True),
        }
        if self._relative:  # the count and the variances
            stats = arrays["input_stats"]
            signs["input_stats"] = (np.r_[stats[:1], stats[1 + m :]], False)
        for key, (values, strict) in signs.items():
            if (values <= 0 if strict else values < 0).any():
                kind = "positive" if strict else "non-negative"
                raise ValueError(f"{path!s}: {key} must hold {kind} values")
        # every width the learner makes is >= width_floor ((9) and each update), and one whose
        # square underflows would make phi_z = exp(-d^2 / beta^2) NaN
        floor = max(cfg.width_floor, WIDTH_MIN)
        if (arrays["widths"] < floor).any():
            raise ValueError(f"{path!s}: widths must hold values >= {floor:g} (the config's "
                             f"width_floor, and at least {WIDTH_MIN:.3g})")
        # the filter's covariances: the learner keeps them exactly symmetric and positive
        # semi-definite to rounding; an indefinite one gives an S that is not, or a negative
        # variance
        for key in ("P_lambda0", "P_blocks", "P_full"):
            blocks = arrays[key] if key == "P_blocks" else arrays[key][None]
            for i, P in enumerate(blocks):
                if not _is_covariance(P):
                    where = f" (block {i})" if key == "P_blocks" else ""
                    raise ValueError(f"{path!s}: {key}{where} must be a symmetric positive "
                                     "semi-definite covariance (to rounding)")
        if L >= self._capacity and self.buffers_can_grow:  # room to grow, as in learn_one
            self._reallocate(min(1 << int(L).bit_length(), self._limit))
        self._is[list(_COUNTERS)] = arrays["counters"]
        no, nu = self._held_sides(L)
        for key, view, rule in _state.FILE_ARRAYS:
            self._v[view][_state.held_part(rule, L, no, nu)] = arrays[key]


COVARIANCE_ROUNDING = 1e-9
"""How far below definite, relative to its largest variance, a saved covariance may be: an
update whose H P H^T dwarfs R (a target of 1e6 against R = 1e-3) collapses one direction
of P+ to a rounding error, which can land a few 1e-17 below zero; the next step's q I lifts
it again, so such a state is a learner's and its file must load."""


def _is_covariance(P):
    """Whether P is exactly symmetric and positive semi-definite to rounding: P plus
    :data:`COVARIANCE_ROUNDING` times its largest variance on the diagonal has a Cholesky
    factor."""
    if not np.array_equal(P, P.T):
        return False
    shift = COVARIANCE_ROUNDING * float(np.max(np.diag(P), initial=0.0))
    try:
        np.linalg.cholesky(P + shift * np.eye(P.shape[0]))
    except np.linalg.LinAlgError:
        return False
    return True


def read_member(archive, info, limit, path, shape=None):
    """One .npy member of ``archive``, read only if it is within ``limit`` bytes (what the
    header's sizes allow) and, with ``shape``, only if its own .npy header declares that shape
    and a numeric dtype of at most 8 bytes; nothing is allocated for a member refused."""
    key = info.filename.removesuffix(".npy")
    try:
        with archive.open(info) as fh:
            head = fh.read(_NPY_OVERHEAD)  # the magic and the .npy header, no more
            buffer = io.BytesIO(head)
            version = np.lib.format.read_magic(buffer)
            if version == (1, 0):
                declared, _, dtype = np.lib.format.read_array_header_1_0(buffer)
            elif version == (2, 0):
                declared, _, dtype = np.lib.format.read_array_header_2_0(buffer)
            else:
                raise _unreadable(path, f"{info.filename}: .npy version {version} is not read")
            if dtype.hasobject:  # never unpickled (it could run code)
                raise _unreadable(path, f"{info.filename} holds Python objects")
            if shape is not None and (declared != shape or dtype.kind not in "iuf"
                                      or dtype.itemsize > 8):
                raise _MemberError(_shape_error(path, key, shape, dtype, declared))
            if info.file_size > limit:
                raise _MemberError(f"{path!s}: {key} holds {info.file_size} bytes uncompressed, "
                                   f"more than the {limit} its header's sizes allow")
            data = head + fh.read(limit + 1 - len(head))  # bounded whatever the zip says
        if len(data) > limit:
            raise _MemberError(f"{path!s}: {key} holds more than the {limit} bytes its "
                               "header's sizes allow")
        if math.prod(declared) * dtype.itemsize > len(data) - buffer.tell():
            raise _unreadable(path, f"{info.filename} declares more data than it holds")
        return np.lib.format.read_array(io.BytesIO(data), allow_pickle=False)
    except _MemberError:
        raise
    except _UNREADABLE as err:  # a corrupt member: bad CRC, truncated data or header
        raise _unreadable(path, err) from err


def _shape_error(path, key, shape, dtype, got):
    return (f"{path!s}: {key} must be a numeric array of shape {shape} for the header's sizes, "
            f"got {dtype} {got}")


class _MemberError(ValueError):
    """A refusal of load that names the file and its reason (never wrapped again)."""


def _unreadable(path, reason):
    return _MemberError(f"{path!s} is not a readable emran learner file: {reason}")


def _raise_for(code, where=""):
    """The documented exception of a negative kernel result code (both backends): the
    refusals of a sample (-1, -2, -4, -5) are LearnerRefusal, a failed update ArithmeticError."""
    if code == -1:
        raise LearnerRefusal(f"{where}x must contain only finite values (no NaN or inf)")
    if code == -2:
        raise LearnerRefusal(f"{where}y must contain only finite values (no NaN or inf)")
    if code == -4:
        raise LearnerRefusal(where + _OVERFLOW)
    if code == -5:
        raise LearnerRefusal(where + _RANGE)
    raise ArithmeticError(where + _FAILED)


def state_checksum(arrays) -> str:
    """SHA-256 over a saved learner's arrays (names, dtypes, shapes, bytes, in name order): the
    checksum :meth:`EMRAN.save` stores and :meth:`EMRAN.load` checks."""
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def gate_bound(config, n_outputs) -> float:
    """The innovation gate's bound on e^T S^-1 e: the chi-square quantile of
    ``gate_probability`` with n degrees of freedom; inf without a gate."""
    gate = config.gate
    return math.inf if gate is None else gate.bound(n_outputs)


def _pack_config(cfg, m, n):
    """The configuration as the float and int vectors the kernels read (see ``_state``)."""
    f = np.zeros(_state.CFG_F + m)
    f[_state.E1], f[_state.E2], f[_state.E3] = (cfg.error_threshold, cfg.rms_threshold,
                                               cfg.distance_threshold)
    f[_state.D_MAX], f[_state.D_MIN] = cfg.distance_max, cfg.distance_min
    f[_state.D_DECAY] = 1.0 if cfg.distance_decay is None else cfg.distance_decay
    f[_state.DELTA], f[_state.GAMMA], f[_state.P0] = cfg.prune_threshold, cfg.overlap, cfg.p0
    f[_state.R0], f[_state.Q0] = cfg.measurement_noise0, cfg.process_noise0
    f[_state.R_FLOOR], f[_state.Q_FLOOR] = cfg.measurement_noise_floor, cfg.process_noise_floor
    f[_state.W_FLOOR], f[_state.LR] = cfg.width_floor, cfg.learning_rate
    f[_state.RHO_V], f[_state.DRIFT_GAIN] = cfg.noise_forgetting, cfg.drift_gain
    f[_state.DRIFT_SMOOTH] = cfg.drift_smoothing
    f[_state.GATE] = gate_bound(cfg, n)
    f[_state.Q_MIN] = max(cfg.process_noise_floor, Q_MIN_RELATIVE * cfg.p0)
    f[_state.Q_MAX] = cfg.p0
    f[_state.Q_RATIO] = (np.inf if cfg.process_noise_ratio is None
                         else cfg.process_noise_ratio)
    f[_state.STATS_WEIGHT] = 1.0 / cfg.scale_window
    f[_state.CFG_F :] = 1.0 if cfg.input_scale is None else cfg.input_scale
    i = np.zeros(_state.CFG_I, dtype=np.int64)
    i[_state.C_N], i[_state.C_M], i[_state.C_RMS], i[_state.C_XI] = n, m, cfg.rms_window, \
        cfg.prune_window
    i[_state.C_LV], i[_state.C_LETA] = cfg.measurement_noise_window, cfg.process_noise_window
    i[_state.C_WINNER], i[_state.C_ADAPTIVE] = cfg.winner_only, cfg.adaptive
    i[_state.C_LMS], i[_state.C_PRUNING] = cfg.update_rule == "lms", cfg.pruning
    i[_state.C_SCHEDULE] = cfg.distance_decay is not None
    i[_state.C_VB] = cfg.adaptive and cfg.noise_estimator == "vb"
    i[_state.C_GATED] = cfg.gate_probability is not None
    i[_state.C_PATIENCE] = cfg.gate_patience
    i[_state.C_RELATIVE] = cfg.relative_thresholds
    i[_state.C_JOINT] = cfg.joint_output_weights
    i[_state.C_TAIL_BLOCKS] = cfg.tail_per_output
    return f, i
