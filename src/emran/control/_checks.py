"""Argument checks shared by the controllers: every failure is a ValueError naming the argument."""

from __future__ import annotations

import numpy as np


def finite_array(name: str, value, shape: tuple[int, ...], copy: bool = True) -> np.ndarray:
    """Return ``value`` as a finite float64 array of ``shape``, or raise naming ``name``.

    With ``copy=False`` an input that already is such an array is returned as it is (for
    callers that never write to it).
    """
    try:
        array = np.array(value, dtype=np.float64) if copy else np.asarray(value, np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a float array of shape {shape}") from exc
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite, got {array}")
    return array


def per_joint(name: str, value, n: int | None = None) -> np.ndarray:
    """Return a scalar or a 1-D sequence as a finite float64 vector (length ``n`` if given)."""
    try:
        array = np.atleast_1d(np.array(value, dtype=np.float64))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or a 1-D float sequence") from exc
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name} must be a number or a non-empty 1-D sequence, got {array.shape}")
    if n is not None:
        if array.size == 1:
            array = np.full(n, array[0])
        elif array.size != n:
            raise ValueError(f"{name} must have one value per joint ({n}), got {array.size}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite, got {array}")
    return array


def positive(name: str, value) -> float:
    """Return ``value`` as a finite float > 0."""
    number = scalar(name, value)
    if number <= 0.0:
        raise ValueError(f"{name} must be > 0, got {number}")
    return number


def scalar(name: str, value) -> float:
    """Return ``value`` as a finite float."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real number, got {value!r}") from exc
    if not np.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number}")
    return number
