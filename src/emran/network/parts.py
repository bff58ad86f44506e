"""The parts an EMRAN learner is composed of: each owns its parameters, their constraints and
the state it keeps (issue 23, item 3).

A learner is its network (:class:`Network`: the overlap, the prior p0, the capacity, the width
floor and the input scales) plus one part in each slot:

========== ============================================================================
slot       variants
========== ============================================================================
noise      :class:`FixedNoise` (the EKF), :class:`WindowedNoise` (the paper's AEKF
           (20)-(21)), :class:`VariationalNoise` (the "vb" estimator, PAPER-NOTES 16)
update     :class:`WinnerUpdate` (EMRAN (16)-(19)), :class:`JointOutputUpdate` (PAPER-NOTES
           22), :class:`FullUpdate` (MRAN (10)-(13)), :class:`LMSUpdate` (Platt's RAN)
thresholds :class:`AbsoluteThresholds` (the paper's E1, E2, E3 of (4)-(6)),
           :class:`RelativeThresholds` (PAPER-NOTES 20); E3 is a number or a
           :class:`DistanceSchedule` (MRAN's decaying E3)
prune      :class:`Pruning` of (15), or None
gate       :class:`InnovationGate`, or None (the paper)
tail       :class:`LinearTail` (PAPER-NOTES 19, 31), or None (the paper)
========== ============================================================================

:meth:`EMRANConfig.compose <emran.network.EMRANConfig.compose>` builds a configuration from
parts and :attr:`EMRANConfig.parts <emran.network.EMRANConfig.parts>` gives a configuration's
parts back; a learner file records its parts (``EMRAN.save``, format 6). Every setting is
declared once, with its constraint, in :data:`SETTINGS`: the parts and
:class:`~emran.network.EMRANConfig` both check against it. The compiled step reads the parts
through the configuration vectors ``_pack_config`` encodes (``emran.network._state``).

>>> from emran.network import EMRANConfig
>>> cfg = EMRANConfig.compose(noise=VariationalNoise(), tail=LinearTail())
>>> cfg.noise_estimator, cfg.linear_tail, cfg.noise == VariationalNoise()
('vb', True, True)
>>> WindowedNoise(measurement_window=0)
Traceback (most recent call last):
...
ValueError: WindowedNoise: measurement_window must be an integer >= 1, got 0
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from emran.network import kalman as kf
from emran.network._state import N_Q, N_R

__all__ = ["DEFAULT_CAPACITY", "SETTINGS", "SLOTS", "AbsoluteThresholds", "DistanceSchedule",
           "FixedNoise", "FullUpdate", "InnovationGate", "JointOutputUpdate", "LMSUpdate",
           "LinearTail", "Network", "Part", "Pruning", "RelativeThresholds", "Slot",
           "VariationalNoise", "WindowedNoise", "WinnerUpdate", "check", "part_from_dict",
           "parts_of", "settings_of"]


DEFAULT_CAPACITY = 200
"""The default ``max_neurons`` of :meth:`EMRANConfig.paper` (the dataclass default),
:meth:`~EMRANConfig.mran` and :meth:`~EMRANConfig.ran` (PAPER-NOTES 27). The paper sets no cap;
without one a learner fed pure noise grows a neuron every few samples (RAN: 4156 in 20 000,
6.4 GB) until memory runs out. 200 is ten times what any shipped run holds (the paper's
settings in the reproduction: at most 19 neurons, the paper about 12; the tuned controllers
cap theirs at 5, ``online()`` at 25) and above the 87.6 neurons MRAN needs on Abalone in the
GAP-RBF paper, so a preset reaches it only on data it cannot learn; there the learner keeps
adapting its 200 neurons instead of failing."""


@dataclass(frozen=True)
class Real:
    """A finite number >= ``low`` (> with ``low_open``) and <= ``high`` (< with
    ``high_open``); None allowed with ``optional``."""

    low: float
    low_open: bool = False
    high: float = math.inf
    high_open: bool = False
    optional: bool = False

    def check(self, label, v):
        if v is None and self.optional:
            return v
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{label} must be a finite number, got {v!r}")
        if (v <= self.low if self.low_open else v < self.low) or (
                v >= self.high if self.high_open else v > self.high):
            op = ">" if self.low_open else ">="
            upper = (f" and {'<' if self.high_open else '<='} {self.high:g}"
                     if math.isfinite(self.high) else "")
            none = " (or None)" if self.optional else ""
            raise ValueError(f"{label} must be {op} {self.low:g}{upper}{none}, got {v!r}")
        return v


@dataclass(frozen=True)
class Integer:
    """An integer >= ``low``; None allowed with ``optional``."""

    low: int
    optional: bool = False

    def check(self, label, v):
        if v is None and self.optional:
            return v
        if isinstance(v, bool) or not isinstance(v, int) or v < self.low:
            raise ValueError(f"{label} must be an integer >= {self.low}, got {v!r}")
        return v


@dataclass(frozen=True)
class Flag:
    """A bool."""

    def check(self, label, v):
        if not isinstance(v, bool):
            raise ValueError(f"{label} must be a bool, got {v!r}")
        return v


@dataclass(frozen=True)
class Choice:
    """One of ``options``."""

    options: tuple

    def check(self, label, v):
        if v not in self.options:
            raise ValueError(f"{label} must be one of {self.options}, got {v!r}")
        return v


@dataclass(frozen=True)
class Scales:
    """None or a non-empty tuple of finite numbers > 0 (stored as a tuple of floats)."""

    def check(self, label, v):
        if v is None:
            return v
        try:
            scale = tuple(v)
        except TypeError:
            scale = ()
        if isinstance(v, str) or not scale or not all(
                not isinstance(s, bool) and isinstance(s, int | float) and math.isfinite(s)
                and s > 0 for s in scale):
            raise ValueError(f"{label} must be None or a non-empty tuple of finite numbers > 0, "
                             f"got {v!r}")
        return tuple(float(s) for s in scale)


SETTINGS = {
    "error_threshold": Real(0.0), "rms_threshold": Real(0.0),
    "distance_threshold": Real(0.0, True), "distance_max": Real(0.0, True),
    "distance_min": Real(0.0, True), "distance_decay": Real(0.0, True, 1.0, optional=True),
    "rms_window": Integer(1), "prune_threshold": Real(0.0, high=1.0),
    "prune_window": Integer(1), "overlap": Real(0.0, True), "p0": Real(0.0, True),
    "measurement_noise0": Real(0.0, True), "process_noise0": Real(0.0),
    "adaptive": Flag(), "measurement_noise_window": Integer(1),
    "process_noise_window": Integer(1), "winner_only": Flag(),
    "max_neurons": Integer(1, optional=True), "update_rule": Choice(("ekf", "lms")),
    "learning_rate": Real(0.0, True), "pruning": Flag(),
    "measurement_noise_floor": Real(0.0, True), "process_noise_floor": Real(0.0),
    "width_floor": Real(0.0, True), "input_scale": Scales(),
    "noise_estimator": Choice(("windowed", "vb")), "noise_forgetting": Real(0.0, True, 1.0),
    "drift_gain": Real(0.0), "drift_smoothing": Real(0.0, True, 1.0),
    "gate_probability": Real(0.0, True, 1.0, high_open=True, optional=True),
    "gate_patience": Integer(1), "linear_tail": Flag(), "relative_thresholds": Flag(),
    "scale_window": Integer(2), "joint_output_weights": Flag(),
    "process_noise_ratio": Real(0.0, True, optional=True), "tail_per_output": Flag(),
}
"""Every setting of the learner by its :class:`~emran.network.EMRANConfig` name, with its
constraint: declared once, checked by the configuration and by the part that owns it."""


def check(name, value, label=None):
    """``value`` checked against the constraint of setting ``name`` (:data:`SETTINGS`), or
    ValueError naming ``label`` (default ``name``); returns it (input scales as a float
    tuple)."""
    return SETTINGS[name].check(label or name, value)


@dataclass(frozen=True)
class Part:
    """One part of a learner: a frozen set of parameters, each an :class:`EMRANConfig` setting
    under the name in ``SETTING`` (attribute -> setting), checked against :data:`SETTINGS`.

    ``slot`` is where the part goes, ``kind`` its name in a learner file, ``MODE`` the
    settings that select it (the compiled step reads those), ``STATE`` the learner file's
    arrays that hold its state."""

    slot: ClassVar[str]
    kind: ClassVar[str]
    SETTING: ClassVar[dict[str, str]] = {}
    MODE: ClassVar[dict[str, object]] = {}
    STATE: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self):
        for attr, name in self.SETTING.items():
            object.__setattr__(self, attr, check(name, getattr(self, attr),
                                                 f"{type(self).__name__}: {attr}"))

    def settings(self) -> dict:
        """The :class:`EMRANConfig` settings this part stands for: its mode and parameters."""
        return {**self.MODE, **{name: getattr(self, attr) for attr, name in self.SETTING.items()}}

    @classmethod
    def read(cls, config):
        """This kind of part with the parameters ``config`` holds."""
        return cls(**{attr: getattr(config, name) for attr, name in cls.SETTING.items()})

    def to_dict(self) -> dict:
        """``{"kind": ..., parameter: value, ...}``, as a learner file records it."""
        return {"kind": self.kind, **{f.name: _plain(getattr(self, f.name))
                                      for f in dataclasses.fields(self)}}


def _plain(value):
    return value.to_dict() if isinstance(value, Part) else (
        list(value) if isinstance(value, tuple) else value)


# ---------------------------------------------------------------------------- noise
@dataclass(frozen=True)
class WindowedNoise(Part):
    """The paper's AEKF: R (21) and q (20) as sliding means of one-stage estimates over
    l_v = ``measurement_window`` and l_eta = ``process_window`` samples (PAPER-NOTES 4, 5),
    each one-stage estimate kept above its floor."""

    measurement_noise0: float = 1e-3
    process_noise0: float = 8e-3
    measurement_window: int = 50
    process_window: int = 50
    measurement_floor: float = 1e-8
    process_floor: float = 0.0
    slot: ClassVar[str] = "noise"
    kind: ClassVar[str] = "windowed"
    SETTING: ClassVar[dict[str, str]] = {
        "measurement_noise0": "measurement_noise0", "process_noise0": "process_noise0",
        "measurement_window": "measurement_noise_window",
        "process_window": "process_noise_window",
        "measurement_floor": "measurement_noise_floor", "process_floor": "process_noise_floor"}
    MODE: ClassVar[dict[str, object]] = {"adaptive": True, "noise_estimator": "windowed"}
    STATE: ClassVar[tuple[str, ...]] = ("measurement_noise_window", "process_noise_window")

    # the numpy reference of this part's step; ``state`` is the learner's named views
    # (``_state.views``), ``counters`` its int buffer
    def held(self, state):
        """The diagonal of R held now: the windows' means (21)."""
        return kf.window_mean(state["r_ring"])

    def held_process(self, state):
        """The q held now: the process-noise window's mean (20)."""
        return float(kf.window_mean(state["q_ring"]))

    def estimate(self, state, counters, e, H, P_prior, P_post, q, q_bounds):
        """This step's R: the one-stage estimates pushed into the windows, R their mean (21),
        and q of the next step (20) (PAPER-NOTES 5, steps 1 and 2)."""
        r_hat = kf.measurement_noise_one_stage(e, H, P_prior, self.measurement_floor)
        counters[N_R] = kf.push(state["r_ring"], counters[N_R], r_hat)  # (21)
        R = kf.window_mean(state["r_ring"])
        q_hat = kf.process_noise_one_stage(e, H, P_post, R, self.process_floor)
        counters[N_Q] = kf.push(state["q_ring"], counters[N_Q], q_hat)  # (20)
        return R


@dataclass(frozen=True)
class FixedNoise(Part):
    """The EKF: R = sigma_v^2(0) I and q = sigma_eta^2(0) held (no estimator).

    The windows of (20)-(21) still hold them, ``measurement_window`` copies of R and
    ``process_window`` of q, and R is their mean, as in the AEKF; the window lengths change
    only the last bits of that mean."""

    measurement_noise: float = WindowedNoise.measurement_noise0
    process_noise: float = WindowedNoise.process_noise0
    measurement_window: int = WindowedNoise.measurement_window
    process_window: int = WindowedNoise.process_window
    slot: ClassVar[str] = "noise"
    kind: ClassVar[str] = "fixed"
    SETTING: ClassVar[dict[str, str]] = {
        "measurement_noise": "measurement_noise0", "process_noise": "process_noise0",
        "measurement_window": "measurement_noise_window",
        "process_window": "process_noise_window"}
    MODE: ClassVar[dict[str, object]] = {"adaptive": False}
    STATE: ClassVar[tuple[str, ...]] = ("measurement_noise_window", "process_noise_window")

    held = WindowedNoise.held
    held_process = WindowedNoise.held_process

    def estimate(self, state, counters, e, H, P_prior, P_post, q, q_bounds):
        """This step's R: the one held (the windows are never written)."""
        return kf.window_mean(state["r_ring"])


@dataclass(frozen=True)
class VariationalNoise(Part):
    """The "vb" estimator (docs/adaptive-filter.md, PAPER-NOTES 16): R by the
    variational-Bayes adaptive filter with forgetting rho, q from a whiteness test on the
    innovations (gain eta, smoothing lambda), kept in [max(floor, 1e-12 p0), p0] and, with a
    ``ratio`` kappa^2, below kappa^2 mean(R) (PAPER-NOTES 23)."""

    measurement_noise0: float = WindowedNoise.measurement_noise0
    process_noise0: float = WindowedNoise.process_noise0
    forgetting: float = 0.99
    drift_gain: float = 0.05
    drift_smoothing: float = 0.02
    ratio: float | None = None
    measurement_floor: float = WindowedNoise.measurement_floor
    process_floor: float = WindowedNoise.process_floor
    slot: ClassVar[str] = "noise"
    kind: ClassVar[str] = "vb"
    SETTING: ClassVar[dict[str, str]] = {
        "measurement_noise0": "measurement_noise0", "process_noise0": "process_noise0",
        "forgetting": "noise_forgetting", "drift_gain": "drift_gain",
        "drift_smoothing": "drift_smoothing", "ratio": "process_noise_ratio",
        "measurement_floor": "measurement_noise_floor", "process_floor": "process_noise_floor"}
    MODE: ClassVar[dict[str, object]] = {"adaptive": True, "noise_estimator": "vb"}
    STATE: ClassVar[tuple[str, ...]] = ("vb_state",)

    def held(self, state):
        """The diagonal of R held now: beta / alpha of the inverse-gamma statistics."""
        vb, n = state["vb"], state["bias"].shape[0]
        return np.maximum(vb[1 : 1 + n] / vb[0], self.measurement_floor)

    def held_process(self, state):
        """The q held now, the drift test's."""
        return float(state["vb"][-1])

    def estimate(self, state, counters, e, H, P_prior, P_post, q, q_bounds):
        """This step's R by the variational-Bayes filter, and the next step's q by the
        whiteness test on the innovation whitened by S = R + H^T P- H, kept in ``q_bounds``
        and, with a ``ratio``, below ratio mean(R) (docs/adaptive-filter.md, PAPER-NOTES 16,
        23). The state is [alpha, beta (n), u (n), c0, c1, q]."""
        vb, n = state["vb"], state["bias"].shape[0]
        A = H.T @ P_prior @ H
        alpha, beta, R = kf.vb_measurement_noise(e, A, vb[0], vb[1 : 1 + n], self.forgetting,
                                                 self.measurement_floor)
        if not np.isfinite(R).all():  # an overflowed estimate: refused before S
            return R
        q_min, q_max = q_bounds
        ceiling = q_max if self.ratio is None else min(q_max, self.ratio * float(np.sum(R)) / n)
        u = kf.whitened_innovation(e, np.diag(R) + A)
        c0, c1, q_next = kf.drift_test(u, vb[1 + n : 1 + 2 * n], vb[1 + 2 * n], vb[2 + 2 * n],
                                       q, self.drift_gain, self.drift_smoothing, q_min, ceiling)
        vb[0], vb[1 : 1 + n], vb[1 + n : 1 + 2 * n] = alpha, beta, u
        vb[1 + 2 * n], vb[2 + 2 * n], vb[3 + 2 * n] = c0, c1, q_next
        return R


# ---------------------------------------------------------------------------- update
@dataclass(frozen=True)
class WinnerUpdate(Part):
    """EMRAN (16)-(19): the filter updates lambda_0 (and the tail) and the neuron nearest the
    input, with a block-diagonal P (PAPER-NOTES 13)."""

    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "winner"
    MODE: ClassVar[dict[str, object]] = {"winner_only": True, "update_rule": "ekf",
                                         "joint_output_weights": False}
    STATE: ClassVar[tuple[str, ...]] = ("P_lambda0", "P_blocks")


@dataclass(frozen=True)
class JointOutputUpdate(Part):
    """The winner update with one covariance block over every output weight and the linear
    part, the winner's centre and width in a block of their own (PAPER-NOTES 22)."""

    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "joint-output"
    MODE: ClassVar[dict[str, object]] = {"winner_only": True, "update_rule": "ekf",
                                         "joint_output_weights": True}
    STATE: ClassVar[tuple[str, ...]] = ("P_lambda0", "P_blocks")


@dataclass(frozen=True)
class FullUpdate(Part):
    """MRAN (10)-(13): the filter updates every parameter with the full covariance."""

    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "full"
    MODE: ClassVar[dict[str, object]] = {"winner_only": False, "update_rule": "ekf",
                                         "joint_output_weights": False}
    STATE: ClassVar[tuple[str, ...]] = ("P_full",)


@dataclass(frozen=True)
class LMSUpdate(Part):
    """Platt's RAN: w += alpha H e on every weight and centre (widths fixed), no filter. The
    full covariance is kept as growth (14) and pruning shape it, unread."""

    learning_rate: float = 0.05
    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "lms"
    SETTING: ClassVar[dict[str, str]] = {"learning_rate": "learning_rate"}
    MODE: ClassVar[dict[str, object]] = {"winner_only": False, "update_rule": "lms",
                                         "joint_output_weights": False}
    STATE: ClassVar[tuple[str, ...]] = ("P_full",)


# ---------------------------------------------------------------------------- growth
@dataclass(frozen=True)
class DistanceSchedule(Part):
    """MRAN's decaying E3(k) = max(start decay^k, end), 0 < end <= start."""

    start: float = 1.0
    end: float = 0.1
    decay: float = 0.999
    slot: ClassVar[str] = "distance"
    kind: ClassVar[str] = "schedule"
    SETTING: ClassVar[dict[str, str]] = {"start": "distance_max", "end": "distance_min",
                                         "decay": "distance_decay"}

    def __post_init__(self):
        super().__post_init__()
        if self.decay is None:
            raise ValueError("DistanceSchedule: decay must be a number in (0, 1], got None")
        if self.end > self.start:
            raise ValueError(f"DistanceSchedule: end must be <= start, got {self.end!r} > "
                             f"{self.start!r}")


def _distance_settings(distance):
    if isinstance(distance, DistanceSchedule):
        return distance.settings()
    return {"distance_threshold": distance, "distance_decay": None}


@dataclass(frozen=True)
class AbsoluteThresholds(Part):
    """The paper's growth criteria: ||e|| > E1 (4), the rms of the last M errors > E2 (5), the
    nearest centre farther than E3 (6), a number or a :class:`DistanceSchedule`."""

    error: float = 4e-4
    rms: float = 3e-4
    distance: float | DistanceSchedule = 0.3
    rms_window: int = 48
    slot: ClassVar[str] = "thresholds"
    kind: ClassVar[str] = "absolute"
    SETTING: ClassVar[dict[str, str]] = {"error": "error_threshold", "rms": "rms_threshold",
                                         "rms_window": "rms_window"}
    MODE: ClassVar[dict[str, object]] = {"relative_thresholds": False}
    STATE: ClassVar[tuple[str, ...]] = ("error_window",)

    def __post_init__(self):
        super().__post_init__()
        if not isinstance(self.distance, DistanceSchedule):
            check("distance_threshold", self.distance, f"{type(self).__name__}: distance")

    def settings(self) -> dict:
        return {**super().settings(), **_distance_settings(self.distance)}

    @classmethod
    def read(cls, config):
        distance = (config.distance_threshold if config.distance_decay is None
                    else DistanceSchedule.read(config))
        return cls(distance=distance, **{attr: getattr(config, name)
                                         for attr, name in cls.SETTING.items()})


@dataclass(frozen=True)
class RelativeThresholds(AbsoluteThresholds):
    """E1 and E2 as multiples of the noise level the filter holds, E3 of the inputs' running
    spread over ``scale_window`` samples (PAPER-NOTES 20)."""

    error: float = 1.0
    rms: float = 0.6
    distance: float | DistanceSchedule = 0.35
    scale_window: int = 1000
    kind: ClassVar[str] = "relative"
    SETTING: ClassVar[dict[str, str]] = {**AbsoluteThresholds.SETTING,
                                         "scale_window": "scale_window"}
    MODE: ClassVar[dict[str, object]] = {"relative_thresholds": True}
    STATE: ClassVar[tuple[str, ...]] = ("error_window", "input_stats")


@dataclass(frozen=True)
class Pruning(Part):
    """(15): a neuron whose normalised outputs all stay below delta = ``threshold`` for xi =
    ``window`` consecutive observations is removed (PAPER-NOTES 3)."""

    threshold: float = 3e-3
    window: int = 100
    slot: ClassVar[str] = "prune"
    kind: ClassVar[str] = "pruning"
    SETTING: ClassVar[dict[str, str]] = {"threshold": "prune_threshold",
                                         "window": "prune_window"}
    MODE: ClassVar[dict[str, object]] = {"pruning": True}
    STATE: ClassVar[tuple[str, ...]] = ("low_counts",)


@dataclass(frozen=True)
class InnovationGate(Part):
    """Neither learn from nor grow on a sample whose e^T S^-1 e exceeds the chi-square
    quantile of ``probability``; after ``patience`` consecutive gated samples the next one
    is learned anyway."""

    probability: float = 0.999
    patience: int = 5
    slot: ClassVar[str] = "gate"
    kind: ClassVar[str] = "innovation"
    SETTING: ClassVar[dict[str, str]] = {"probability": "gate_probability",
                                         "patience": "gate_patience"}

    def __post_init__(self):
        super().__post_init__()
        if self.probability is None:
            raise ValueError("InnovationGate: probability must be a number in (0, 1), got None")


@dataclass(frozen=True)
class LinearTail(Part):
    """y = lambda_0 + A chi + the units, A learned with lambda_0 (PAPER-NOTES 19); with
    ``per_output`` its covariance is one block per output (PAPER-NOTES 31)."""

    per_output: bool = False
    slot: ClassVar[str] = "tail"
    kind: ClassVar[str] = "linear"
    SETTING: ClassVar[dict[str, str]] = {"per_output": "tail_per_output"}
    MODE: ClassVar[dict[str, object]] = {"linear_tail": True}
    STATE: ClassVar[tuple[str, ...]] = ("tail",)


@dataclass(frozen=True)
class Network(Part):
    """What is not a part's: gamma of (9) (``overlap``), p0 of (14), the capacity, the width
    floor and the input scales (PAPER-NOTES 14, 27)."""

    overlap: float = 0.4
    p0: float = 0.2
    max_neurons: int | None = DEFAULT_CAPACITY
    width_floor: float = 1e-6
    input_scale: tuple[float, ...] | None = None
    slot: ClassVar[str] = "network"
    kind: ClassVar[str] = "rbf"
    SETTING: ClassVar[dict[str, str]] = {name: name for name in (
        "overlap", "p0", "max_neurons", "width_floor", "input_scale")}
    STATE: ClassVar[tuple[str, ...]] = ("counters", "bias", "weights", "centers", "widths")


def _noise_of(config):
    if not config.adaptive:
        return FixedNoise
    return VariationalNoise if config.noise_estimator == "vb" else WindowedNoise


def _update_of(config):
    if config.update_rule == "lms":
        return LMSUpdate
    if not config.winner_only:
        return FullUpdate
    return JointOutputUpdate if config.joint_output_weights else WinnerUpdate


@dataclass(frozen=True)
class Slot:
    """A place for one part: its ``variants``, the ``default`` (the paper's; None for an
    optional part the paper leaves out), ``select`` (the variant a configuration's mode
    settings pick, or None) and ``absent`` (the settings that switch an optional part off;
    None for a slot that must hold a part)."""

    variants: tuple
    default: Part | None
    select: object
    absent: dict | None = None


SLOTS = {
    "network": Slot((Network,), Network(), lambda c: Network),
    "noise": Slot((WindowedNoise, FixedNoise, VariationalNoise), WindowedNoise(), _noise_of),
    "update": Slot((WinnerUpdate, JointOutputUpdate, FullUpdate, LMSUpdate), WinnerUpdate(),
                   _update_of),
    "thresholds": Slot((AbsoluteThresholds, RelativeThresholds), AbsoluteThresholds(),
                       lambda c: RelativeThresholds if c.relative_thresholds
                       else AbsoluteThresholds),
    "prune": Slot((Pruning,), Pruning(), lambda c: Pruning if c.pruning else None,
                  {"pruning": False}),
    "gate": Slot((InnovationGate,), None,
                 lambda c: None if c.gate_probability is None else InnovationGate,
                 {"gate_probability": None}),
    "tail": Slot((LinearTail,), None, lambda c: LinearTail if c.linear_tail else None,
                 {"linear_tail": False, "tail_per_output": False}),
}
"""The slots of a learner, in the order a learner file records them."""


def parts_of(config) -> dict:
    """The parts of ``config`` by slot (None for an empty optional slot)."""
    parts = {}
    for name, slot in SLOTS.items():
        kind = slot.select(config)
        parts[name] = None if kind is None else kind.read(config)
    return parts


def settings_of(parts: dict) -> dict:
    """The :class:`EMRANConfig` settings of ``parts`` (slot -> part or None); a slot left out
    holds its default, None in an optional slot switches that part off."""
    unknown = set(parts) - set(SLOTS)
    if unknown:
        raise ValueError(f"unknown slots {sorted(unknown)}; the slots are {list(SLOTS)}")
    settings = {}
    for name, slot in SLOTS.items():
        part = parts.get(name, slot.default)
        optional = slot.absent is not None
        if part is None and optional:
            settings.update(slot.absent)
        elif not isinstance(part, slot.variants):
            raise ValueError(f"{name} must be {'None or ' if optional else ''}one of "
                             f"{_names(slot.variants)}, got {type(part).__name__}")
        else:
            settings.update(part.settings())
    return settings


def _names(variants):
    return ", ".join(v.__name__ for v in variants)


_KINDS = {(cls.slot, cls.kind): cls
          for cls in (*(v for slot in SLOTS.values() for v in slot.variants), DistanceSchedule)}


def part_from_dict(slot, data):
    """The part a learner file records in ``slot`` (:meth:`Part.to_dict`), or None; ValueError
    for an unknown kind or parameter."""
    if data is None:
        return None
    if not isinstance(data, dict) or "kind" not in data:
        raise ValueError(f"part {slot!r} must be an object with a 'kind', got {data!r}")
    fields = dict(data)
    cls = _KINDS.get((slot, fields.pop("kind")))
    if cls is None:
        raise ValueError(f"part {slot!r} has unknown kind {data['kind']!r}")
    known = {f.name for f in dataclasses.fields(cls)}
    if set(fields) - known:
        raise ValueError(f"part {slot!r} ({cls.__name__}) has unknown parameters "
                         f"{sorted(set(fields) - known)}")
    if isinstance(fields.get("distance"), dict):
        fields["distance"] = part_from_dict("distance", fields["distance"])
    if isinstance(fields.get("input_scale"), list):
        fields["input_scale"] = tuple(fields["input_scale"])
    return cls(**fields)
