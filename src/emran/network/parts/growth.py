"""When a neuron grows and when it goes: the ``thresholds`` slot (the criteria (4)-(6), absolute
or relative to the data, E3 a number or MRAN's schedule) and the ``prune`` slot ((15))."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from emran.network import growth as gr
from emran.network import pruning as pr
from emran.network import rbf
from emran.network.parts.settings import Part, check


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

    def at(self, k):
        """E3 at sample k."""
        return gr.distance_threshold_at(k, None, self.start, self.end, self.decay)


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

    # the numpy reference of this part's step; ``v`` is the learner's named views
    def at(self, k, noise, v):
        """(E1, E2, E3) of (4)-(6) at sample k (``noise``, the noise part, unread here)."""
        E3 = self.distance.at(k) if isinstance(self.distance, DistanceSchedule) else self.distance
        return self.error, self.rms, E3

    def admits(self, v, xs):
        """Whether the statistics this part keeps stay finite with input ``xs`` (none)."""
        return True

    def observe(self, v, xs):
        """Take input ``xs`` into the statistics this part keeps (none)."""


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

    def at(self, k, noise, v):
        """(E1 sigma, E2 sigma, E3 s) from the noise level R the filter holds and the inputs'
        running spread before this sample (PAPER-NOTES 20)."""
        E1, E2, E3 = super().at(k, noise, v)
        return gr.relative_thresholds(E1, E2, E3, noise.held(v), v["stats"])

    def admits(self, v, xs):
        """Whether the running input statistics stay finite with ``xs`` (an input ~1e155 from
        the mean would stop growth)."""
        trial = v["stats"].copy()
        with np.errstate(over="ignore", invalid="ignore"):
            gr.update_input_statistics(trial, xs, self.weight)
        return bool(np.isfinite(trial).all())

    def observe(self, v, xs):
        """Update the running mean and variance of the inputs with ``xs``."""
        gr.update_input_statistics(v["stats"], xs, self.weight)

    @property
    def weight(self):
        """The statistics' weight 1 / ``scale_window``."""
        return 1.0 / self.scale_window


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

    def step(self, v, d, xs, L, update):
        """The numpy reference of (15) after a sample: count each neuron's consecutive low
        observations, remove those low for ``window`` in a row (their parameters, and their
        covariance by ``update``, the update part); returns the neurons kept."""
        W, C, S = v["weights"][:L], v["centers"][:L], v["widths"][:L]
        normalized = pr.normalized_outputs(rbf.unit_outputs(xs, W, C, S))  # (15)
        v["counts"][:L] = pr.update_low_counts(v["counts"][:L], normalized, self.threshold)
        gone = pr.neurons_to_prune(v["counts"][:L], self.window)
        if gone.size == 0:
            return L
        keep = np.setdiff1d(np.arange(L), gone)
        for name in ("weights", "centers", "widths", "counts"):
            v[name][: keep.size] = v[name][keep]
        update.remove(v, d, gone, keep, L)
        return keep.size
