"""Small argument checks shared by the robot module (kept private)."""

import math

import numpy as np

N_JOINTS = 2


def per_joint(value, name, *, positive=False, nonnegative=False, lower=None, n=N_JOINTS):
    """Return ``value`` as a tuple of ``n`` floats (default ``N_JOINTS``), broadcasting a scalar.

    Raises ``ValueError`` naming ``name`` when the shape is wrong, a value is not finite,
    or it violates the requested sign (``positive``: > 0, ``nonnegative``: >= 0,
    ``lower``: > lower).

    >>> per_joint(2, "x")
    (2.0, 2.0)
    """
    if isinstance(value, str | bytes):
        raise ValueError(f"{name} must be a number or {N_JOINTS} numbers, got {value!r:.40}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or {N_JOINTS} numbers, "
                         f"got {value!r:.40}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have {n} entries, got shape {arr.shape}")
    values = tuple(float(v) for v in arr)
    for v in values:
        check_scalar(v, name, positive=positive, nonnegative=nonnegative, lower=lower)
    return values


def check_scalar(value, name, *, positive=False, nonnegative=False, lower=None):
    """Return ``float(value)`` after checking it is finite and inside the requested range."""
    try:
        if isinstance(value, str | bytes):
            raise TypeError
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    if positive and not v > 0:
        raise ValueError(f"{name} must be positive, got {v}")
    if nonnegative and not v >= 0:
        raise ValueError(f"{name} must be non-negative, got {v}")
    if lower is not None and not v > lower:
        raise ValueError(f"{name} must be greater than {lower}, got {v}")
    return v


def joint_vector(value, name):
    """Return ``value`` as a finite float64 array of shape (N_JOINTS,), else ``ValueError``."""
    try:
        if isinstance(value, str | bytes):
            raise TypeError
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a float array of shape ({N_JOINTS},)") from None
    if arr.shape != (N_JOINTS,):
        raise ValueError(f"{name} must have shape ({N_JOINTS},), got {arr.shape}")
    # math.isfinite per entry: a numpy reduction costs more than the plant's step for n = 2
    if not all(math.isfinite(v) for v in arr.tolist()):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr
