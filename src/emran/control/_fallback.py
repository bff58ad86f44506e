"""What a controller does with a sample it cannot use: hold the last good voltage, flag the step.

A non-finite measurement, a model that fails at the measured state, or a law that overflows
must not reach the actuator or the controller's memory. The controllers then return the last
voltage they computed from good data (0 V before any) and record a step whose diagnostics are
NaN but for ``u`` and ``fault``.
"""

from __future__ import annotations

import numpy as np


def held_voltage(last, n: int) -> np.ndarray:
    """The voltage of the last step (a held one included), 0 V (n,) before any step."""
    return np.zeros(n) if last is None else np.array(last.u, dtype=np.float64)


def fallback_step(step_type, u: np.ndarray, fault: str, **fields):
    """A ``step_type`` NamedTuple with NaN arrays like ``u``, ``u`` itself, ``saturated=False``,
    ``fault`` and the given ``fields`` (for diagnostics that are not (n,) arrays)."""
    values = {name: np.full(u.shape, np.nan) for name in step_type._fields}
    values.update(u=u.copy(), saturated=False, fault=fault, **fields)
    return step_type(**values)
