"""The nominal arm model (22)-(24) with voltage inputs (PAPER-NOTES 12), one function per formula.

Every function broadcasts over leading axes: q, qd of shape (..., 2) give (..., 2) vectors and
(..., 2, 2) matrices, so the bounds of :meth:`NominalModel.bounds` are computed on whole grids.
"""

import numpy as np

from emran.robots import lumped as L
from emran.robots._validation import N_JOINTS


def inertia_matrix(theta, q):
    """B(q) (..., 2, 2) of (22)."""
    c3 = np.cos(q[..., 1])
    b11 = theta[L.B11] + 2.0 * theta[L.B_COS] * c3
    b12 = theta[L.J2] + theta[L.B_COS] * c3 + theta[L.COUPLING]
    b22 = np.broadcast_to(theta[L.J2] + theta[L.ARM2], c3.shape)
    return np.stack([np.stack([b11, b12], -1), np.stack([b12, b22], -1)], -2)


def coriolis_matrix(theta, q, qd):
    """C(q, qd) (..., 2, 2) of (22), from the Christoffel symbols of B, so dB/dt - 2C is skew."""
    h = -theta[L.B_COS] * np.sin(q[..., 1])
    zero = np.zeros_like(h)
    return np.stack(
        [
            np.stack([h * qd[..., 1], h * (qd[..., 0] + qd[..., 1])], -1),
            np.stack([-h * qd[..., 0], zero], -1),
        ],
        -2,
    )


def potential_energy(theta, q):
    """Gravitational potential energy (...,) whose gradient is :func:`gravity_torque`."""
    return theta[L.G1] * np.sin(q[..., 0]) + theta[L.G2] * np.sin(q[..., 0] + q[..., 1])


def gravity_torque(theta, q):
    """G(q) (..., 2) of (22)."""
    g2 = theta[L.G2] * np.cos(q[..., 0] + q[..., 1])
    return np.stack([theta[L.G1] * np.cos(q[..., 0]) + g2, g2], -1)


def damping_torque(theta, qd):
    """F_v qd (..., 2): motor viscous friction plus back-EMF, k_r^2 (F_m + k_t k_v / R_a) qd."""
    return (theta[L.VISCOUS] + theta[L.EMF]) * qd


def solve_inertia(b, rhs):
    """B^-1 rhs for 2x2 B (..., 2, 2) and rhs (..., 2) or (..., 2, k), in closed form."""
    det = b[..., 0, 0] * b[..., 1, 1] - b[..., 0, 1] * b[..., 1, 0]
    inv = (
        np.stack(
            [
                np.stack([b[..., 1, 1], -b[..., 0, 1]], -1),
                np.stack([-b[..., 1, 0], b[..., 0, 0]], -1),
            ],
            -2,
        )
        / det[..., None, None]
    )
    if rhs.ndim == b.ndim - 1:
        return np.einsum("...ij,...j->...i", inv, rhs)
    return inv @ rhs


def drift(theta, q, qd):
    """f(q, qd) (..., 2) of (24): qdd = f + g u; f = -B^-1 (C qd + F_v qd + G)."""
    b = inertia_matrix(theta, q)
    c_qd = np.einsum("...ij,...j->...i", coriolis_matrix(theta, q, qd), qd)
    return -solve_inertia(b, c_qd + damping_torque(theta, qd) + gravity_torque(theta, q))


def input_matrix(theta, q):
    """g(q) (..., 2, 2) of (24): g = B^-1 diag(k_r k_t / R_a), in (rad/s^2)/V."""
    b = inertia_matrix(theta, q)
    return solve_inertia(b, np.broadcast_to(np.diag(theta[L.GAIN]), b.shape))


def check_joint_array(value, name):
    """Return ``value`` as a float array of shape (..., 2), finite, else ``ValueError``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:  # numpy's own message names no argument
        raise ValueError(f"{name} must be a float array of shape (..., {N_JOINTS})") from exc
    if arr.ndim == 0 or arr.shape[-1] != N_JOINTS:
        raise ValueError(f"{name} must have shape (..., {N_JOINTS}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr
