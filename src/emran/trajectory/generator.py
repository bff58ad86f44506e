"""ReferenceGenerator: the reference generator [71] online, one sample at a time, all joints."""

import numpy as np

from ._filter import step_joints
from ._validation import (
    bound_array,
    check_filter_bounds,
    finite_array,
    positive_scalar,
)


class ReferenceGenerator:
    """Minimum-time reference with bounded velocity and acceleration, per joint (paper ref. [71]).

    Each joint is the discrete-time nonlinear filter of Zanasi, Guarino Lo Bianco and Tonielli
    (Automatica 36, 2000), in the per-sample form of PAPER-NOTES 2: given a target r_k it moves the
    reference q towards it in minimum time with |qdot| <= V and |qddot| <= U, ending at rest on r
    with no overshoot. Joints are independent (not synchronised). The published speed cap stops
    accelerating when one more step would pass V, so a cruise runs at a speed in (V - T U, V].

    Deviation from the published law (PAPER-NOTES 2 asks for it): after ``max_velocity`` is lowered
    below the current speed, the published law coasts at the old speed; here the speed is brought
    down at the acceleration bound U (the last step lands exactly on the new V) and stays within V
    from then on. Bounds set with :meth:`set_bounds` act from the next :meth:`step`.

    The target's derivative is the backward difference (r_k - r_{k-1}) / T of the published law. The
    first target after construction or :meth:`reset` is taken as constant before (no derivative
    kick), so a constant target is reached without overshoot. A later jump of the target, from rest,
    gives a one-sample derivative kick, harmless for large jumps; a jump shorter than T^2 U (1.7e-5
    rad in the paper's case) can overshoot, always by less than 0.6 T^2 U (measured).

    Parameters
    ----------
    dt : float
        Sampling time T (s), > 0.
    max_velocity, max_acceleration : float or array_like, shape (n,)
        Bounds V (rad/s) and U (rad/s^2), > 0, with dt * U < V.
    initial_position : float or array_like, shape (n,)
        Position at rest (rad). The number of joints n is the broadcast size of the three arrays.

    Examples
    --------
    >>> gen = ReferenceGenerator(0.01, max_velocity=[0.6, 0.6], max_acceleration=[0.2, 0.1])
    >>> q, qd, qdd = gen.step([0.5, -0.5])
    >>> qdd
    array([ 0.2, -0.1])
    >>> for _ in range(1000):
    ...     q, qd, qdd = gen.step([0.5, -0.5])
    >>> q, qd
    (array([ 0.5, -0.5]), array([0., 0.]))
    """

    def __init__(self, dt, max_velocity, max_acceleration, initial_position=0.0):
        self._dt = positive_scalar(dt, "dt")
        shape = np.broadcast_shapes(
            np.shape(max_velocity), np.shape(max_acceleration), np.shape(initial_position)
        )
        if len(shape) > 1:
            raise ValueError(
                "max_velocity, max_acceleration and initial_position must be scalars or 1-D, "
                f"got a broadcast shape {shape}"
            )
        self._shape = (shape[0] if shape else 1,)
        V = bound_array(max_velocity, "max_velocity", self._shape)
        U = bound_array(max_acceleration, "max_acceleration", self._shape)
        check_filter_bounds(self._dt, V, U)
        self._V, self._U = V, U
        self.reset(initial_position)

    @property
    def dt(self):
        """Sampling time T (s)."""
        return self._dt

    @property
    def n_joints(self):
        """Number of joints n."""
        return self._shape[0]

    @property
    def max_velocity(self):
        """Velocity bound V per joint, shape (n,) (a copy)."""
        return self._V.copy()

    @property
    def max_acceleration(self):
        """Acceleration bound U per joint, shape (n,) (a copy)."""
        return self._U.copy()

    @property
    def position(self):
        """Current reference position q, shape (n,) (a copy)."""
        return self._x.copy()

    @property
    def velocity(self):
        """Current reference velocity qdot, shape (n,) (a copy)."""
        return self._xdot.copy()

    def reset(self, position, velocity=0.0):
        """Restart at ``position`` (n,) with ``velocity`` (n,); forgets the previous target.

        A velocity above the bound is allowed: it is brought down at the acceleration bound.
        """
        x = finite_array(position, "position", self._shape)
        xdot = finite_array(velocity, "velocity", self._shape)
        self._x, self._xdot = x, xdot
        self._r_prev = None

    def set_bounds(self, max_velocity=None, max_acceleration=None):
        """Change V and/or U (each scalar or (n,)); they act from the next :meth:`step`."""
        V, U = self._V, self._U
        if max_velocity is not None:
            V = bound_array(max_velocity, "max_velocity", self._shape)
        if max_acceleration is not None:
            U = bound_array(max_acceleration, "max_acceleration", self._shape)
        check_filter_bounds(self._dt, V, U)
        self._V, self._U = V, U

    def step(self, target):
        """Advance one sample towards ``target`` r_k (scalar or (n,), rad).

        Returns
        -------
        q, qd : ndarray, shape (n,)
            Position and velocity at the next sample k+1.
        qdd : ndarray, shape (n,)
            The acceleration u_k held from sample k to k+1 (so qd = previous qd + dt * qdd).
        """
        r = finite_array(target, "target", self._shape)
        r_prev = r if self._r_prev is None else self._r_prev
        self._x, self._xdot, u = step_joints(
            self._x, self._xdot, r, r_prev, self._dt, self._U, self._V
        )
        self._r_prev = r
        return self._x.copy(), self._xdot.copy(), u
