"""ctypes bindings of the C library: the learner and the controller driven from Python.

Used by the equivalence tests (the C state and voltages against the Python's) and by the bench.
The structs mirror ``emran.h`` field by field (the library is built with
``EMRAN_MAX_JOINTS = build.MAX_JOINTS``); every array the C side uses lives in numpy buffers
this module keeps alive.

Examples
--------
>>> import tempfile
>>> import numpy as np
>>> from emran.network import EMRANConfig
>>> from emran.export import build
>>> lib = CLibrary(build.compile_shared(tempfile.mkdtemp()))
>>> net = CNetwork(lib, 1, 1, EMRANConfig.paper(max_neurons=8))
>>> net.learn_one(np.array([0.5]), np.array([1.0]))  # grew
1
>>> net.n_neurons, net.predict_one(np.array([0.5]))
(1, array([1.]))
"""

from __future__ import annotations

import ctypes as ct

import numpy as np

from emran.control.deployed import ESTIMATOR_KINDS
from emran.control.smc import OUTSIDE_RULES
from emran.export.build import MAX_JOINTS
from emran.export.learner_file import linear_part
from emran.network import EMRANConfig
from emran.network.backends import FLOAT_FIELDS, INT_FIELDS, c_settings
from emran.network.emran import held_arrays
from emran.network.rbf import tail_width

__all__ = ["CController", "CLibrary", "CNetwork", "net_config_struct"]

_D, _I = ct.c_double, ct.c_int64
_PD, _PI = ct.POINTER(ct.c_double), ct.POINTER(ct.c_int64)

class NetConfig(ct.Structure):
    _fields_ = [*((f, _I) for f in INT_FIELDS), *((f, _D) for f in FLOAT_FIELDS),
                ("input_scale", _PD)]


class Net(ct.Structure):
    _fields_ = [("cfg", NetConfig), *((f, _I) for f in ("n_neurons", "n_seen", "n_errors",
                                                          "n_r", "n_q", "n_gated", "n_gate_run")),
                *((f, _PD) for f in ("linear", "weights", "centers", "widths", "P0", "Pb", "Pf",
                                     "err_ring", "r_ring", "q_ring", "vb", "stats", "scale")),
                ("counts", _PI), ("work", _PD), ("keep", _PI)]


_J = MAX_JOINTS


class SMCSettings(ct.Structure):
    _fields_ = [("n_joints", _I), ("dt", _D), ("lambda_", _D * (_J * _J)), ("alpha", _D),
                ("theta", _D * _J), ("rho_s", _D), ("g_norm", _D), ("voltage_limit", _D * _J),
                ("outside", _I), ("estimator", _I), ("guarded", _I)]


class SMC(ct.Structure):
    _fields_ = [("set", SMCSettings), ("net", ct.POINTER(Net)), ("started", _I),
                ("have_chi_prev", _I),
                ("history", _D * (5 * _J)),
                ("g_prev", _D * (_J * _J)), ("chi_prev", _D * (3 * _J)),
                ("guard", _D * (_J + 3)),
                *((f, _D * _J) for f in ("s", "sigma", "sigma_tilde", "n_meas", "n_hat", "u_eq",
                                        "u_n", "u")),
                ("chi", _D * (3 * _J)), ("sigma_tilde_norm", _D), ("inside", _I),
                ("saturated", _I), ("fault", _I), ("scratch", _D * (_J * (_J + 3)))]


class CLibrary:
    """The shared object built by :func:`emran.export.build.compile_shared`, typed."""

    def __init__(self, path):
        self.path = str(path)
        lib = self.lib = ct.CDLL(self.path)
        err = ct.POINTER(ct.c_char_p)
        sig = {
            "emran_strerror": (ct.c_char_p, [ct.c_int]),
            "emran_net_memory": (ct.c_size_t, [ct.POINTER(NetConfig)]),
            "emran_net_config_check": (ct.c_int, [ct.POINTER(NetConfig), err]),
            "emran_net_init": (ct.c_int, [ct.POINTER(Net), ct.POINTER(NetConfig), ct.c_void_p,
                                          ct.c_size_t, err]),
            "emran_net_predict": (ct.c_int, [ct.POINTER(Net), _PD, _PD]),
            "emran_net_learn": (ct.c_int, [ct.POINTER(Net), _PD, _PD, _PD, _PD]),
            "emran_net_load": (ct.c_int, [ct.POINTER(Net), _PI, *[_PD] * 12, _PI]),
            "emran_smc_init": (ct.c_int, [ct.POINTER(SMC), ct.POINTER(SMCSettings),
                                          ct.POINTER(Net), err]),
            "emran_smc_step": (ct.c_int, [ct.POINTER(SMC), _PD, _PD, _PD, _PD, _PD, _PD]),
            "emran_smc_reset": (None, [ct.POINTER(SMC)]),
        }
        for name, (res, args) in sig.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args

    def error(self, code: int) -> str:
        return self.lib.emran_strerror(code).decode()


def _ptr(a: np.ndarray, kind=_PD):
    return a.ctypes.data_as(kind)


def net_config_struct(config: EMRANConfig, n_inputs: int, n_outputs: int,
                      max_neurons: int | None = None) -> tuple[NetConfig, np.ndarray]:
    """The C settings of ``config`` and the input-scale buffer they point at.

    ``max_neurons`` (the C learner's fixed capacity) defaults to ``config.max_neurons``; one of
    the two must be set.
    """
    capacity = config.max_neurons if max_neurons is None else max_neurons
    if capacity is None:
        raise ValueError("max_neurons must be given when config.max_neurons is None (the C "
                         "learner has a fixed capacity)")
    scale = np.ascontiguousarray(config.input_scale or np.ones(n_inputs), dtype=np.float64)
    c = NetConfig(**c_settings(config, n_inputs, n_outputs, capacity), input_scale=_ptr(scale))
    return c, scale


class CNetwork:
    """A C learner (``emran_net``) with the settings of an :class:`EMRANConfig`.

    ``max_neurons`` is the fixed capacity (default ``config.max_neurons``).
    """

    def __init__(self, lib: CLibrary, n_inputs: int, n_outputs: int, config: EMRANConfig,
                 max_neurons: int | None = None):
        self.lib, self.config = lib, config
        self.n_inputs, self.n_outputs = int(n_inputs), int(n_outputs)
        cfg, self._scale = net_config_struct(config, self.n_inputs, self.n_outputs, max_neurons)
        self.capacity = int(cfg.max_neurons)
        field = ct.c_char_p()
        if lib.lib.emran_net_config_check(ct.byref(cfg), ct.byref(field)):
            raise ValueError(f"emran_net_config_check: {field.value.decode()} is out of range")
        self.memory_bytes = int(lib.lib.emran_net_memory(ct.byref(cfg)))
        if self.memory_bytes == 0:
            raise ValueError("the C library rejected the configuration")
        self._mem = np.zeros(self.memory_bytes // 8 + 1)
        self.struct = Net()
        field = ct.c_char_p()
        code = lib.lib.emran_net_init(ct.byref(self.struct), ct.byref(cfg),
                                      self._mem.ctypes.data, self._mem.nbytes, ct.byref(field))
        if code:
            raise ValueError(f"emran_net_init: {lib.error(code)} ({field.value})")
        self._yhat, self._e = np.empty(n_outputs), np.empty(n_outputs)

    @classmethod
    def attach(cls, lib: CLibrary, struct: Net, config: EMRANConfig) -> CNetwork:
        """Wrap a learner that C code set up itself (e.g. ``emran_model_init`` of an exported
        header, whose memory is the header's static buffer)."""
        net = cls.__new__(cls)
        net.lib, net.config, net.struct = lib, config, struct
        net.n_inputs, net.n_outputs = int(struct.cfg.n_inputs), int(struct.cfg.n_outputs)
        net.capacity = int(struct.cfg.max_neurons)
        net._yhat, net._e = np.empty(net.n_outputs), np.empty(net.n_outputs)
        return net

    @property
    def n_neurons(self) -> int:
        return int(self.struct.n_neurons)

    def predict_one(self, x) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=np.float64)
        out = np.empty(self.n_outputs)
        code = self.lib.lib.emran_net_predict(ct.byref(self.struct), _ptr(x), _ptr(out))
        if code:
            raise ValueError(self.lib.error(code))
        return out

    def learn_one(self, x, y) -> int:
        """One step; returns grew + 4 pruned (the C return code), raises on an error code."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        y = np.ascontiguousarray(y, dtype=np.float64)
        code = self.lib.lib.emran_net_learn(ct.byref(self.struct), _ptr(x), _ptr(y),
                                            _ptr(self._yhat), _ptr(self._e))
        if code < 0:
            raise ValueError(self.lib.error(code))
        return code

    def _array(self, name, shape, kind=np.float64):
        size = int(np.prod(shape))
        p = getattr(self.struct, name)
        if size == 0 or not p:
            return np.zeros(shape, dtype=kind)
        return np.ctypeslib.as_array(p, shape=(size,)).reshape(shape).copy()

    def arrays(self) -> dict[str, np.ndarray]:
        """The state as every array of a learner file (``EMRAN.state_arrays``)."""
        s, n, m, L = self.struct, self.n_outputs, self.n_inputs, self.n_neurons
        cfg, C = s.cfg, self.capacity
        b, joint = n + m + 1, bool(cfg.joint_output_weights)
        nl = n * (1 + tail_width(cfg, m))
        winner = bool(cfg.winner_only)
        bu = m + 1 if joint else b
        NO, no = nl + (C * n if joint else 0), nl + (L * n if joint else 0)
        NU, nu = nl + C * b, nl + L * b
        linear = self._array("linear", (nl,))
        views = {"linear": linear, "bias": linear[:n], "tail": linear[n:].reshape(n, nl // n - 1),
                 "weights": self._array("weights", (C, n)),
                 "centers": self._array("centers", (C, m)), "widths": self._array("widths", (C,)),
                 "P0": self._array("P0", (NO, NO) if winner else (0, 0)),
                 "Pb": self._array("Pb", (C, bu, bu) if winner else (0, b, b)),
                 "Pf": self._array("Pf", (0, 0) if winner else (NU, NU)),
                 "err_ring": self._array("err_ring", (int(cfg.rms_window),)),
                 "r_ring": self._array("r_ring", (int(cfg.measurement_noise_window), n)),
                 "q_ring": self._array("q_ring", (int(cfg.process_noise_window),)),
                 "vb": self._array("vb", (2 * n + 4,)),
                 "counts": self._array("counts", (C,), np.int64),
                 "stats": self._array("stats", (1 + 2 * m if cfg.relative_thresholds else 0,))}
        counters = np.array([s.n_neurons, s.n_seen, s.n_errors, s.n_r, s.n_q, s.n_gated,
                             s.n_gate_run], dtype=np.int64)
        return {"counters": counters, **held_arrays(views, L, no, nu)}

    def load_arrays(self, arrays) -> None:
        """Replace the state by saved arrays (``emran_net_load``); ValueError if rejected."""
        floats = {k: np.ascontiguousarray(arrays[k], dtype=np.float64) for k in
                  ("weights", "centers", "widths", "P_lambda0", "P_blocks", "P_full",
                   "error_window", "measurement_noise_window", "process_noise_window",
                   "vb_state")}
        floats["linear"] = np.ascontiguousarray(linear_part(arrays))
        floats["stats"] = np.ascontiguousarray(arrays.get("input_stats", np.zeros(0)),
                                               dtype=np.float64)
        ints = {k: np.ascontiguousarray(arrays[k], dtype=np.int64) for k in ("counters",
                                                                             "low_counts")}
        f = self.lib.lib.emran_net_load
        code = f(ct.byref(self.struct), _ptr(ints["counters"], _PI),
                 *(_ptr(floats[k]) for k in ("linear", "weights", "centers", "widths",
                                             "P_lambda0", "P_blocks", "P_full", "error_window",
                                             "measurement_noise_window",
                                             "process_noise_window", "vb_state", "stats")),
                 _ptr(ints["low_counts"], _PI))
        if code:
            raise ValueError(f"emran_net_load: {self.lib.error(code)}")


def smc_settings_struct(n_joints, dt, lambda_, alpha, theta, rho_s, g_norm, voltage_limit,
                        outside="paper", estimator="none", guarded=False) -> SMCSettings:
    """The C controller's settings; ``lambda_`` (n,) eigenvalues of a diagonal Lambda or (n, n);
    ``guarded``: the network's estimate behind the guard (GuardedEstimator)."""
    n = int(n_joints)
    if not 1 <= n <= MAX_JOINTS:
        raise ValueError(f"n_joints must be in 1..{MAX_JOINTS}, got {n_joints!r}")
    lam = np.asarray(lambda_, dtype=np.float64)
    lam = np.diag(lam) if lam.ndim == 1 else lam
    if lam.shape != (n, n):
        raise ValueError(f"lambda_ must be (n,) or (n, n) with n = {n}, got {lam.shape}")
    if outside not in OUTSIDE_RULES:
        raise ValueError(f"outside must be one of {OUTSIDE_RULES}, got {outside!r}")
    if estimator not in ESTIMATOR_KINDS:
        raise ValueError(f"estimator must be one of {ESTIMATOR_KINDS}, got {estimator!r}")
    s = SMCSettings(n_joints=n, dt=dt, alpha=alpha, rho_s=rho_s, g_norm=g_norm,
                    outside=OUTSIDE_RULES.index(outside),
                    estimator=ESTIMATOR_KINDS.index(estimator),
                    guarded=int(bool(guarded)))
    flat = lam.ravel()
    for i in range(n * n):
        s.lambda_[i] = flat[i]
    for name, value in (("theta", theta), ("voltage_limit", voltage_limit)):
        v = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,))
        arr = getattr(s, name)
        for i in range(n):
            arr[i] = v[i]
    return s


class CController:
    """A C controller (``emran_smc``); ``network`` (a :class:`CNetwork`) for "nn", "tde+nn"."""

    def __init__(self, lib: CLibrary, settings: SMCSettings, network: CNetwork | None = None):
        self.lib, self.network = lib, network
        self.n = int(settings.n_joints)
        self.struct = SMC()
        field = ct.c_char_p()
        net = ct.byref(network.struct) if network is not None else None
        code = lib.lib.emran_smc_init(ct.byref(self.struct), ct.byref(settings), net,
                                      ct.byref(field))
        if code:
            raise ValueError(f"emran_smc_init: {lib.error(code)} ({field.value})")

    @classmethod
    def attach(cls, lib: CLibrary, struct: SMC, network: CNetwork | None = None) -> CController:
        """Wrap a controller that C code set up itself (``emran_model_init``)."""
        ctrl = cls.__new__(cls)
        ctrl.lib, ctrl.network, ctrl.struct = lib, network, struct
        ctrl.n = int(struct.set.n_joints)
        return ctrl

    def step(self, q, qd, q_ref, f, g) -> np.ndarray:
        """u(k) from the measurements, q_ref (3, n) and the model's f (n,), g (n, n)."""
        code, u = self.try_step(q, qd, q_ref, f, g)
        if code:
            raise ValueError(self.lib.error(code))
        return u

    def try_step(self, q, qd, q_ref, f, g) -> tuple[int, np.ndarray]:
        """(code, u) of ``emran_smc_step``: on an error code u is what C wrote there (the last
        good voltage)."""
        args = [np.ascontiguousarray(a, dtype=np.float64) for a in (q, qd, q_ref, f, g)]
        u = np.full(self.n, np.nan)
        code = self.lib.lib.emran_smc_step(ct.byref(self.struct), *(_ptr(a) for a in args),
                                           _ptr(u))
        return int(code), u

    def state_bytes(self) -> bytes:
        """The controller's state (every field before the step's scratch), as bytes."""
        return bytes(self.struct)[: SMC.scratch.offset]

    def diagnostic(self, name: str) -> np.ndarray:
        """One row of the last step's diagnostics ("s", "sigma", "n_meas", "n_hat", "u_n", ...)."""
        size = 3 * self.n if name == "chi" else self.n
        return np.array(getattr(self.struct, name)[:size])
