"""The parts an EMRAN learner is composed of: each owns its parameters, their constraints, the
learner file's arrays that hold its state and its numpy reference step (issue 23, item 3).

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
:class:`~emran.network.EMRANConfig` both check against it. The numpy reference step of
:class:`~emran.network.EMRAN` calls each part's own step (the noise estimate, the update's
covariance bookkeeping, the thresholds, pruning); the compiled step (C) reads the same parts
through the configuration vectors ``_pack_config`` encodes (``emran.network._state``), and
the backend tests hold the two equal in every mode.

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
from dataclasses import dataclass

from emran.network.parts.growth import (
    AbsoluteThresholds,
    DistanceSchedule,
    Pruning,
    RelativeThresholds,
)
from emran.network.parts.model import InnovationGate, LinearTail, Network
from emran.network.parts.noise import FixedNoise, VariationalNoise, WindowedNoise
from emran.network.parts.settings import DEFAULT_CAPACITY, SETTINGS, Part, check
from emran.network.parts.update import FullUpdate, JointOutputUpdate, LMSUpdate, WinnerUpdate

__all__ = ["DEFAULT_CAPACITY", "SETTINGS", "SLOTS", "AbsoluteThresholds", "DistanceSchedule",
           "FixedNoise", "FullUpdate", "InnovationGate", "JointOutputUpdate", "LMSUpdate",
           "LinearTail", "Network", "Part", "Pruning", "RelativeThresholds", "Slot",
           "VariationalNoise", "WindowedNoise", "WinnerUpdate", "check", "part_from_dict",
           "parts_of", "settings_of"]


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
                 {"linear_tail": False, "tail_per_output": False, "tail_degree": 1}),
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
