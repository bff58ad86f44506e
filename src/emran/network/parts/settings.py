"""The settings of the learner, each declared once with its constraint (:data:`SETTINGS`), and
:class:`Part`, what every part of a learner is: frozen parameters checked against them."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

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
    """An integer >= ``low`` (and <= ``high``); None allowed with ``optional``."""

    low: int
    optional: bool = False
    high: int | None = None

    def check(self, label, v):
        if v is None and self.optional:
            return v
        if (isinstance(v, bool) or not isinstance(v, int) or v < self.low
                or (self.high is not None and v > self.high)):
            bounds = f">= {self.low}" if self.high is None else f"in [{self.low}, {self.high}]"
            raise ValueError(f"{label} must be an integer {bounds}, got {v!r}")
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
    "tail_degree": Integer(1, high=2),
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

    def state(self) -> tuple[str, ...]:
        """The learner file's arrays that hold this part's state (``STATE``)."""
        return self.STATE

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
