"""The controller's settings file of ``emran export``: JSON, versioned, validated.

Format (``"format": "emran-smc-settings"``, ``"version": 2``); symbols as the paper's::

    {
      "format": "emran-smc-settings", "version": 2,
      "T": 0.01,                       sampling time, s (> 0)
      "Lambda": [0.92, 0.91],          Lambda of (27): eigenvalues of a diagonal matrix, or the
                                       n x n matrix as a list of rows; |eigenvalues| < 1
      "alpha": 0.95,                   alpha of (29), 0 < |alpha| < 1
      "theta": [0.1624, 0.5019],       Theta = diag(theta) of (31), each in (0, 1) (PAPER-NOTES 2)
      "rho_s": 0.0859,                 sector width of (32), V (> 0)
      "g_M": 30.0, "rho_g": 5.0,       the bounds of (32): sigma~ = sigma / (T^2 (g_M + rho_g))
                                       (g_M > 0, rho_g >= 0)
      "U_M": 10.0,                     voltage limit per joint (a number or n numbers), V (> 0)
      "estimator": "nn",               "none" (DT-SMC), "tde" (n_hat = n(k-1)), "nn" (EMRAN,
                                       the NN-SMC) or "tde+nn" (n(k-1) + EMRAN)
      "outside": "paper",              u_n outside the sector: "paper" (31) or "zero"
      "guarded": false                 "nn" and "tde+nn": the network's output only where it
                                       has earned it (GuardedEstimator, PAPER-NOTES 25)
    }

The number of joints n is the length of ``theta`` (at most :data:`MAX_JOINTS`). ``outside``
(default "paper") and ``guarded`` (default false) are optional. Version 1 (the same without
``guarded``) is read too.

Besides each value, what the law derives from them is checked, since it is written into C and
divided by: g_M + rho_g must be finite, and T^2 (30) and T^2 (g_M + rho_g) (32) finite normal
doubles (neither 0 nor subnormal, whose reciprocals overflow), so that every accepted file
exports a header that builds and a controller that ``emran_smc_init`` accepts.

Examples
--------
>>> s = ControllerSettings.from_json(
...     '{"format": "emran-smc-settings", "version": 2, "T": 0.01, "Lambda": [0.92, 0.91],'
...     ' "alpha": 0.95, "theta": [0.16, 0.5], "rho_s": 0.5, "g_M": 30.0, "rho_g": 5.0,'
...     ' "U_M": 10.0, "estimator": "tde"}')
>>> s.n_joints, s.g_norm, s.voltage_limit
(2, 35.0, (10.0, 10.0))
>>> ControllerSettings.from_json(s.to_json()) == s
True
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict, dataclass

import numpy as np

from emran.control.deployed import ESTIMATOR_KINDS
from emran.control.smc import OUTSIDE_RULES

__all__ = ["ESTIMATOR_KINDS", "FORMAT", "MAX_JOINTS", "ControllerSettings"]

FORMAT, VERSION = "emran-smc-settings", 2
READS = (1, 2)
"""Versions read: 1 had no ``guarded`` (every version-1 file is unguarded)."""
_KEYS = ("T", "Lambda", "alpha", "theta", "rho_s", "g_M", "rho_g", "U_M", "estimator", "outside",
         "guarded")
_OPTIONAL = ("outside", "guarded")
MAX_JOINTS = 64
"""Most joints an exported controller takes. The export sizes the C library for the joint count
(``EMRAN_MAX_JOINTS``); its controller keeps n x n arrays in its struct and checks Lambda with
2 n^2 doubles on the stack (64 KB at 64 joints, which desktop and most embedded stacks hold)."""
_NORMAL = sys.float_info.min  # the smallest normal double: 1 / _NORMAL is finite


def _number(name, value):
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _check_derived(dt, g_M, rho_g):
    """The divisors of the law, computed as the C computes them (dt * dt, then times g_norm):
    ValueError naming the settings when one is not a finite normal double."""
    g_norm = g_M + rho_g
    if not math.isfinite(g_norm):
        raise ValueError(f"g_M + rho_g must be finite ((32) divides by it), got {g_M!r} + "
                         f"{rho_g!r} = {g_norm!r}")
    square = dt * dt
    if not (math.isfinite(square) and square >= _NORMAL):
        raise ValueError(f"T = {dt!r} gives T^2 = {square!r}, which (30) divides by: T^2 must "
                         f"be a finite normal double (T between about 1.5e-154 and 1.3e154)")
    divisor = square * g_norm
    if not (math.isfinite(divisor) and divisor >= _NORMAL):
        raise ValueError(f"T = {dt!r} and g_M + rho_g = {g_norm!r} give T^2 (g_M + rho_g) = "
                         f"{divisor!r}, which (32) divides by: it must be a finite normal double")


def _numbers(name, value, n=None):
    values = value if isinstance(value, list | tuple) else [value]
    out = tuple(_number(name, v) for v in values)
    if n is not None and len(out) == 1:
        out = out * n
    if not out or (n is not None and len(out) != n):
        raise ValueError(f"{name} must have one value per joint ({n}), got {value!r}")
    return out


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the C controller (``emran_smc_settings``); see the module's format.

    ``Lambda`` is stored as the n x n matrix (rows), ``voltage_limit`` per joint.
    """

    dt: float
    Lambda: tuple[tuple[float, ...], ...]
    alpha: float
    theta: tuple[float, ...]
    rho_s: float
    g_M: float
    rho_g: float
    voltage_limit: tuple[float, ...]
    estimator: str
    outside: str = "paper"
    guarded: bool = False

    def __post_init__(self):
        if _number("T", self.dt) <= 0.0:
            raise ValueError(f"T must be > 0, got {self.dt!r}")
        theta = _numbers("theta", list(self.theta))
        n = len(theta)
        if n > MAX_JOINTS:
            raise ValueError(f"theta has {n} joints; an exported controller takes at most "
                             f"{MAX_JOINTS}")
        if not all(0.0 < t < 1.0 for t in theta):
            raise ValueError(f"theta must lie in (0, 1) for every joint (31), got {theta}")
        lam = np.array(self.Lambda, dtype=np.float64)
        if lam.shape != (n, n) or not np.isfinite(lam).all():
            raise ValueError(f"Lambda must be {n} eigenvalues or an {n} x {n} matrix of finite "
                             f"numbers, got {self.Lambda!r}")
        eig = np.linalg.eigvals(lam)
        if np.any(np.abs(eig) >= 1.0):
            raise ValueError(f"Lambda must have eigenvalues |lambda_i| < 1 (27), got {eig}")
        if not 0.0 < abs(_number("alpha", self.alpha)) < 1.0:
            raise ValueError(f"alpha must satisfy 0 < |alpha| < 1 (29), got {self.alpha!r}")
        for name in ("rho_s", "g_M"):
            if _number(name, getattr(self, name)) <= 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if _number("rho_g", self.rho_g) < 0.0:
            raise ValueError(f"rho_g must be >= 0, got {self.rho_g!r}")
        _check_derived(float(self.dt), float(self.g_M), float(self.rho_g))
        limit = _numbers("U_M", list(self.voltage_limit), n)
        if not all(v > 0.0 for v in limit):
            raise ValueError(f"U_M must be > 0, got {limit}")
        if self.estimator not in ESTIMATOR_KINDS:
            raise ValueError(f"estimator must be one of {ESTIMATOR_KINDS}, got {self.estimator!r}")
        if self.outside not in OUTSIDE_RULES:
            raise ValueError(f"outside must be one of {OUTSIDE_RULES}, got {self.outside!r}")
        if not isinstance(self.guarded, bool):
            raise ValueError(f"guarded must be true or false, got {self.guarded!r}")
        if self.guarded and not self.uses_network:
            raise ValueError(f"guarded needs a network's estimate (estimator 'nn' or "
                             f"'tde+nn'), got estimator {self.estimator!r}")
        for name, value in (("dt", float(self.dt)), ("alpha", float(self.alpha)),
                            ("theta", theta), ("voltage_limit", limit),
                            ("rho_s", float(self.rho_s)), ("g_M", float(self.g_M)),
                            ("rho_g", float(self.rho_g)),
                            ("Lambda", tuple(tuple(float(v) for v in row) for row in lam))):
            object.__setattr__(self, name, value)

    @property
    def n_joints(self) -> int:
        return len(self.theta)

    @property
    def g_norm(self) -> float:
        """g_M + rho_g of (32)."""
        return self.g_M + self.rho_g

    @property
    def uses_network(self) -> bool:
        return self.estimator in ("nn", "tde+nn")

    @classmethod
    def from_dict(cls, data) -> ControllerSettings:
        if not isinstance(data, dict):
            raise ValueError("settings must be a JSON object")
        version = data.get("version")
        if data.get("format") != FORMAT or isinstance(version, bool) or version not in READS:
            raise ValueError(f'settings must have "format": "{FORMAT}" and "version" one of '
                             f"{READS}, got {data.get('format')!r}, {version!r}")
        keys = _KEYS if version >= 2 else tuple(k for k in _KEYS if k != "guarded")
        unknown = set(data) - {*keys, "format", "version"}
        if unknown:
            raise ValueError(f"settings (version {version}) have unknown keys "
                             f"{sorted(unknown)}")
        missing = [k for k in keys if k not in data and k not in _OPTIONAL]
        if missing:
            raise ValueError(f"settings lack the keys {missing}")
        theta = _numbers("theta", data["theta"])
        lam = data["Lambda"]
        if isinstance(lam, list) and lam and not isinstance(lam[0], list):
            lam = np.diag(_numbers("Lambda", lam, len(theta))).tolist()
        return cls(dt=data["T"], Lambda=lam, alpha=data["alpha"], theta=theta,
                   rho_s=data["rho_s"], g_M=data["g_M"], rho_g=data["rho_g"],
                   voltage_limit=_numbers("U_M", data["U_M"], len(theta)),
                   estimator=data["estimator"], outside=data.get("outside", "paper"),
                   guarded=data.get("guarded", False))

    @classmethod
    def from_json(cls, text: str) -> ControllerSettings:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"settings are not valid JSON: {err}") from err
        return cls.from_dict(data)

    @classmethod
    def read(cls, path) -> ControllerSettings:
        with open(path, encoding="utf-8") as fh:
            return cls.from_json(fh.read())

    @classmethod
    def from_controller(cls, controller, bounds, estimator: str,
                        guarded: bool = False) -> ControllerSettings:
        """The settings of a :class:`~emran.control.SlidingModeController` built from ``bounds``
        (a ModelBounds: its g_M and rho_g give the controller's g_norm), its estimate of kind
        ``estimator``, ``guarded`` or not (:func:`emran.export.deployable.c_estimator`)."""
        return cls(dt=controller.dt, Lambda=controller.Lambda.tolist(), alpha=controller.alpha,
                   theta=tuple(controller.theta), rho_s=controller.rho_s,
                   g_M=float(bounds.g_M), rho_g=float(bounds.rho_g),
                   voltage_limit=tuple(controller.voltage_limit), estimator=estimator,
                   outside=controller.outside, guarded=guarded)

    def to_json(self) -> str:
        d = asdict(self)
        data = {"format": FORMAT, "version": VERSION, "T": d["dt"],
                "Lambda": [list(r) for r in d["Lambda"]], "alpha": d["alpha"],
                "theta": list(d["theta"]), "rho_s": d["rho_s"], "g_M": d["g_M"],
                "rho_g": d["rho_g"], "U_M": list(d["voltage_limit"]),
                "estimator": d["estimator"], "outside": d["outside"], "guarded": d["guarded"]}
        return json.dumps(data, indent=1)
