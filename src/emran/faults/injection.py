"""Faults injected between a controller and the simulated arm, each over a window of samples.

A :class:`Fault` names what goes wrong and when; :class:`FaultyPlant` wraps a plant (the
protocol of :func:`emran.sim.simulate`) and, inside the window, changes the readings it returns
or the voltages it is given. The controller is not told: it sees a plant like any other. Two
faults are not in the plant: the payload (the plant's own :class:`~emran.robots.Uncertainty`,
picked up and dropped) and the learner reset (:class:`LearnerReset`, which swaps the
controller's network for an empty one at the fault's first sample).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from emran.robots import Measurement
from emran.robots.sensors import quantize

__all__ = ["KINDS", "Fault", "FaultyPlant", "LearnerReset", "innermost_network"]

KINDS = {
    "position spike": "the potentiometer of joint 2 reads 10 deg off for one sample",
    "tachometer spike": "the tachometer of joint 2 reads 100 deg/s off for one sample",
    "sensor dropout": "every reading is held at its last value for 50 ms",
    "tachometer stuck": "the tachometer of joint 2 is stuck at its last reading for 1 s",
    "coarser quantisation": "both ADCs lose 4 bits (steps x 16) for the window",
    "actuator saturation": "the amplifier saturates at half U_M for the window",
    "actuator gain loss": "the amplifier delivers 70 % of the command from the fault on",
    "payload": "a 2 kg payload is picked up at the fault and dropped at its end",
    "missed sample": "the control runs one sample late once (the previous voltage is held)",
    "learner reset": "the estimator's network is replaced by an empty one",
}
"""Every fault :func:`emran.faults.run_faults` injects, with what it does."""

SPIKE_POSITION = math.radians(10.0)
SPIKE_VELOCITY = math.radians(100.0)
QUANTISATION_FACTOR = 16.0
SATURATION_FRACTION = 0.5
GAIN_AFTER_LOSS = 0.7


@dataclass(frozen=True)
class Fault:
    """``kind`` (one of :data:`KINDS`) over the samples ``start <= k < stop``."""

    kind: str
    start: int
    stop: int

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {sorted(KINDS)}, got {self.kind!r}")
        for name in ("start", "stop"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be a sample index >= 0, got {value!r}")
        if self.stop <= self.start:
            raise ValueError(f"stop must be > start ({self.start}), got {self.stop}")

    def active(self, k: int) -> bool:
        return self.start <= k < self.stop


class FaultyPlant:
    """``plant`` with ``fault`` injected on its readings or its input; same protocol.

    Sample k is the one whose reading the controller gets from the k-th call (``reset`` gives
    reading 0, the k-th ``step`` reading k) and whose voltage is the (k+1)-th ``step``'s input.
    ``position_step``, ``velocity_step`` are the plant's ADC steps (rad, rad/s), coarsened by
    the quantisation fault.
    """

    def __init__(self, plant, fault: Fault, position_step, velocity_step):
        self.plant, self.fault = plant, fault
        self.dt, self.n_joints = plant.dt, plant.n_joints
        self.voltage_limit = np.asarray(plant.voltage_limit, dtype=float)
        self._steps = (QUANTISATION_FACTOR * np.asarray(position_step, dtype=float),
                       QUANTISATION_FACTOR * np.asarray(velocity_step, dtype=float))
        self._k = 0
        self._held: Measurement | None = None
        self._last_u = np.zeros(self.n_joints)

    @property
    def state(self):
        return self.plant.state

    def reset(self, q, qd=None) -> Measurement:
        self._k, self._held, self._last_u = 0, None, np.zeros(self.n_joints)
        return self._read(self.plant.reset(q, qd))

    def step(self, u) -> Measurement:
        u = np.asarray(u, dtype=float)
        # the voltage of sample k = self._k, computed from reading k
        applied = self._actuate(u, self._k)
        self._last_u = u.copy()
        self._k += 1
        return self._read(self.plant.step(applied))

    def _actuate(self, u, k):
        kind = self.fault.kind
        if not self.fault.active(k):
            return u
        if kind == "actuator saturation":
            limit = SATURATION_FRACTION * self.voltage_limit
            return np.clip(u, -limit, limit)
        if kind == "actuator gain loss":
            return GAIN_AFTER_LOSS * np.clip(u, -self.voltage_limit, self.voltage_limit)
        if kind == "missed sample":
            # the window is two samples: u(k0 - 1) held at k0, u(k0) applied late at k0 + 1
            return self._last_u
        return u

    def _read(self, reading: Measurement) -> Measurement:
        k, kind = self._k, self.fault.kind
        q, qd = np.array(reading.q, dtype=float), np.array(reading.qd, dtype=float)
        if self.fault.active(k):
            if kind == "position spike":
                q[0] += SPIKE_POSITION
            elif kind == "tachometer spike":
                qd[0] += SPIKE_VELOCITY
            elif kind == "sensor dropout" and self._held is not None:
                q, qd = self._held.q.copy(), self._held.qd.copy()
            elif kind == "tachometer stuck" and self._held is not None:
                qd[0] = self._held.qd[0]
            elif kind == "coarser quantisation":
                q, qd = quantize(q, self._steps[0]), quantize(qd, self._steps[1])
        if not (self.fault.active(k) and kind in ("sensor dropout", "tachometer stuck")):
            self._held = Measurement(q.copy(), qd.copy())
        return Measurement(q, qd)


def innermost_network(estimator):
    """(holder, network): the innermost estimator that counts neurons and the object whose
    ``estimator`` attribute holds it (None, None without a network)."""
    holder = None
    while estimator is not None and not hasattr(estimator, "n_neurons"):
        holder, estimator = estimator, getattr(estimator, "estimator", None)
    return (holder, estimator) if estimator is not None else (None, None)


class LearnerReset:
    """A controller whose network is replaced by ``fresh()`` before step ``at``; the step
    protocol of :func:`emran.sim.simulate` (``step``, ``reset``, ``last``, ``estimator``)."""

    def __init__(self, controller, at: int, fresh):
        self.controller, self.at, self.fresh = controller, at, fresh
        self._k = 0

    @property
    def last(self):
        return self.controller.last

    @property
    def estimator(self):
        return getattr(self.controller, "estimator", None)

    def reset(self):
        self._k = 0
        self.controller.reset()

    def step(self, q, qd, q_ref, qd_ref):
        if self._k == self.at:
            holder, network = innermost_network(self.estimator)
            if network is not None:
                replacement = self.fresh(network)
                if holder is None:
                    self.controller.estimator = replacement
                else:
                    holder.estimator = replacement
        self._k += 1
        return self.controller.step(q, qd, q_ref, qd_ref)
