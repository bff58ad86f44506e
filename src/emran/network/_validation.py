"""Cheap checks of data at the learner's boundary (bad input raises before any state change)."""

import numpy as np


class LearnerRefusal(ValueError):
    """The learner refused a sample and left its state unchanged: an input or target that is
    not finite, or a target so far from the prediction that ||y - y_hat||^2 overflows.

    A ValueError (what these refusals raised before they had a type of their own), so callers
    that catch ValueError still do; a caller that can skip a sample (the sliding mode
    controller's ``ESTIMATOR_FAILURES``) catches this type alone, not every ValueError, which
    would also hide wrong shapes and other bugs of the caller. A failed filter update (S not
    positive definite) is an ArithmeticError instead, as before.
    """


def as_vector(value, size, name):
    """``value`` as a C-contiguous float64 array of shape (size,), or ValueError naming it.

    Finiteness is checked by the caller (inside the compiled step on the fast path).
    """
    if type(value) is not np.ndarray or value.dtype != np.float64 or not value.flags.c_contiguous:
        value = _convert(value, name)
    if value.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {value.shape}")
    return value


def as_matrix(value, columns, name):
    """``value`` as a float64 array of shape (N, columns) with finite entries."""
    value = _convert(value, name)
    if value.ndim != 2 or value.shape[1] != columns:
        raise ValueError(f"{name} must have shape (N, {columns}), got {value.shape}")
    check_finite(value, name)
    return value


def check_finite(value, name):
    """:class:`LearnerRefusal` naming ``name`` unless every entry is finite."""
    if not np.isfinite(value).all():
        raise LearnerRefusal(f"{name} must contain only finite values (no NaN or inf)")


def _convert(value, name):
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a numeric array, got {type(value).__name__}") from err
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be a numeric array of real numbers, got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)
