"""Argument checks for the generator and the batch entry points: ValueError before any change."""

import numpy as np


def float_array(value, name):
    """``value`` as a float array; strings and non-numbers are refused naming ``name``."""
    if isinstance(value, str | bytes):
        raise TypeError(f"{name} must be numbers, got the string {value!r:.60}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers (a float array), got {value!r:.60}") from None


def positive_scalar(value, name):
    """A finite float > 0."""
    if isinstance(value, bool) or np.ndim(value) != 0:
        raise ValueError(f"{name} must be a number, got {value!r:.60}")
    value = float(float_array(value, name))
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def finite_array(value, name, shape=None):
    """A finite float64 array, broadcast to ``shape`` when given."""
    array = float_array(value, name)
    if shape is not None:
        try:
            array = np.broadcast_to(array, shape)
        except ValueError:
            raise ValueError(
                f"{name} must broadcast to shape {shape}, got shape {array.shape}"
            ) from None
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return np.array(array, dtype=float)


def bound_array(value, name, shape):
    """A finite array of values > 0 broadcast to ``shape``."""
    array = finite_array(value, name, shape)
    if np.any(array <= 0.0):
        raise ValueError(f"{name} must be > 0 everywhere")
    return array


def check_filter_bounds(dt, max_velocity, max_acceleration):
    """The law's velocity cap needs T U < V: otherwise it never accelerates from rest."""
    if np.any(dt * max_acceleration >= max_velocity):
        raise ValueError(
            "max_acceleration must satisfy dt * max_acceleration < max_velocity "
            "(the filter would never leave rest)"
        )
