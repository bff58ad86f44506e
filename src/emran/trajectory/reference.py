"""A whole reference trajectory computed ahead: Reference, generate, step_targets, minimum_time."""

from dataclasses import dataclass, fields

import numpy as np

from ._filter import run_filter
from ._validation import (
    bound_array,
    check_filter_bounds,
    finite_array,
    float_array,
    positive_scalar,
)

LOOKAHEAD = 2
"""Samples computed past the end, so that the controller's q_d(k+1), q_d(k+2) exist at every k."""


@dataclass(frozen=True)
class Reference:
    """A reference trajectory: N samples every ``dt`` for n joints (rad, rad/s, rad/s^2).

    Row k is sample k at ``time[k] = k dt``; ``qdd[k]`` is the acceleration held from sample k to
    k+1, so ``qd[k+1] = qd[k] + dt qdd[k]``. ``targets[k]``, ``max_velocity[k]`` and
    ``max_acceleration[k]`` are the target and bounds the generator used at step k (the step that
    produces sample k+1).

    The controller (30) needs q_d(k+1) and q_d(k+2): the generator is run two samples past the end
    (the last target and bounds held), and ``q_ahead``, ``qd_ahead`` (2, n) are samples N and N+1,
    so that :meth:`window` exists for every k < N. Arrays are read-only.

    Examples
    --------
    >>> ref = generate(np.full((5, 1), 1.0), 0.1, 1.0, 2.0, initial_position=0.0)
    >>> ref.n_samples, ref.n_joints
    (5, 1)
    >>> q_rows, qd_rows = ref.window(4)
    >>> q_rows[:, 0]
    array([0.16, 0.24, 0.32])
    """

    dt: float
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    targets: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    q_ahead: np.ndarray
    qd_ahead: np.ndarray

    def __post_init__(self):
        if np.ndim(self.q) != 2:
            raise ValueError(f"q must have shape (N, n), got {np.shape(self.q)}")
        N, n = np.shape(self.q)
        for name in ("q", "qd", "qdd", "targets", "max_velocity", "max_acceleration"):
            if np.shape(getattr(self, name)) != (N, n):
                raise ValueError(f"{name} must have shape {(N, n)}")
        for name in ("q_ahead", "qd_ahead"):
            if np.shape(getattr(self, name)) != (LOOKAHEAD, n):
                raise ValueError(f"{name} must have shape {(LOOKAHEAD, n)}")
        if np.shape(self.time) != (N,):
            raise ValueError(f"time must have shape {(N,)}")
        object.__setattr__(self, "dt", positive_scalar(self.dt, "dt"))
        for name in (f.name for f in fields(self) if f.name != "dt"):
            array = np.array(getattr(self, name), dtype=float)
            if not np.isfinite(array).all():
                sample = int(np.argwhere(~np.isfinite(array))[0][0])
                raise ValueError(f"{name} must be finite, not at sample {sample}")
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def n_samples(self):
        """Number of samples N."""
        return self.q.shape[0]

    @property
    def n_joints(self):
        """Number of joints n."""
        return self.q.shape[1]

    def window(self, k):
        """Samples k, k+1, k+2 of the position and the velocity.

        Parameters
        ----------
        k : int
            0 <= k < N. For k >= N - 2 the rows past the end come from ``q_ahead``, ``qd_ahead``.

        Returns
        -------
        q_rows, qd_rows : ndarray, shape (3, n)
        """
        is_index = isinstance(k, int | np.integer) and not isinstance(k, bool)
        if not is_index or not 0 <= k < self.n_samples:
            raise ValueError(f"k must be an integer in [0, {self.n_samples}), got {k!r}")
        extra = max(0, k + 3 - self.n_samples)
        q_rows = np.concatenate((self.q[k : k + 3], self.q_ahead[:extra]))
        qd_rows = np.concatenate((self.qd[k : k + 3], self.qd_ahead[:extra]))
        return q_rows, qd_rows


def _per_sample(value, name, shape):
    """A bound given as a scalar, per joint (n,) or per sample (N, n), as an (N, n) array."""
    value = float_array(value, name)
    if value.ndim == 2 and value.shape != shape:
        raise ValueError(f"{name} given per sample must have shape {shape}, got {value.shape}")
    return bound_array(value, name, shape)


def generate(targets, dt, max_velocity, max_acceleration, initial_position=None):
    """Run the reference generator over a target sequence.

    Parameters
    ----------
    targets : array_like, shape (N, n)
        Target r_k for each step k (rad), piecewise constant in practice (see :func:`step_targets`).
    dt : float
        Sampling time (s).
    max_velocity, max_acceleration : float or array_like, shape (n,) or (N, n)
        Bounds V, U (> 0, dt U < V); an (N, n) array changes them over time (row k acts at step k).
    initial_position : array_like, shape (n,), optional
        Where the reference starts, at rest. Default: ``targets[0]``.

    Returns
    -------
    Reference
        N samples plus the two look-ahead samples (last target and bounds held).

    Examples
    --------
    >>> targets = step_targets([0.0, 1.0], [[0.0], [0.1]], duration=5.0, dt=0.01)
    >>> ref = generate(targets, 0.01, max_velocity=0.5, max_acceleration=0.2)
    >>> float(ref.q[-1, 0]), float(abs(ref.qd).max()) <= 0.5
    (0.1, True)
    """
    dt = positive_scalar(dt, "dt")
    targets = finite_array(targets, "targets")
    if targets.ndim != 2 or targets.shape[0] < 1:
        raise ValueError(f"targets must have shape (N, n) with N >= 1, got {targets.shape}")
    N, n = targets.shape
    V = _per_sample(max_velocity, "max_velocity", (N, n))
    U = _per_sample(max_acceleration, "max_acceleration", (N, n))
    check_filter_bounds(dt, V, U)
    x0 = (
        targets[0]
        if initial_position is None
        else finite_array(initial_position, "initial_position", (n,))
    )
    # hold the last target and bounds for the look-ahead samples
    hold = np.r_[np.arange(N), np.full(LOOKAHEAD - 1, N - 1)]
    q, qd, qdd = run_filter(x0, np.zeros(n), targets[hold], dt, U[hold], V[hold])
    return Reference(
        dt=dt,
        time=dt * np.arange(N),
        q=q[:N],
        qd=qd[:N],
        qdd=qdd[:N],
        targets=targets,
        max_velocity=V,
        max_acceleration=U,
        q_ahead=q[N:],
        qd_ahead=qd[N:],
    )


def step_targets(times, values, duration, dt):
    """A piecewise-constant target sequence from (switch time, target vector) pairs.

    Parameters
    ----------
    times : array_like, shape (M,)
        Non-decreasing switch times (s); ``values[j]`` holds from the first sample at or after
        ``times[j]``. Samples before ``times[0]`` take ``values[0]``.
    values : array_like, shape (M, n)
        Targets (rad).
    duration, dt : float
        The sequence has N = round(duration / dt) samples at k dt.

    Returns
    -------
    ndarray, shape (N, n)

    Examples
    --------
    >>> step_targets([0.0, 0.25], [[0.0], [1.0]], duration=0.5, dt=0.1)[:, 0]
    array([0., 0., 0., 1., 1.])
    """
    dt = positive_scalar(dt, "dt")
    duration = positive_scalar(duration, "duration")
    times = finite_array(times, "times")
    values = finite_array(values, "values")
    if times.ndim != 1 or times.size < 1:
        raise ValueError(f"times must be a non-empty 1-D array, got shape {times.shape}")
    if np.any(np.diff(times) < 0.0):
        raise ValueError("times must be non-decreasing")
    if values.ndim != 2 or values.shape[0] != times.size:
        raise ValueError(f"values must have shape ({times.size}, n), got {values.shape}")
    N = max(1, round(duration / dt))
    # the sample index at which each switch acts; the tolerance absorbs t / dt round-off
    first_sample = np.ceil(times / dt - 1e-9)
    active = np.searchsorted(first_sample, np.arange(N), side="right") - 1
    return values[np.maximum(active, 0)]


def minimum_time(distance, max_velocity, max_acceleration):
    """Continuous-time minimum time of a rest-to-rest move with |qdot| <= V, |qddot| <= U.

    The peak speed is v = min(V, sqrt(U D)): accelerate to v, cruise, decelerate, so that the time
    is D / v + v / U (2 sqrt(D / U) for a triangular profile). Arrays broadcast.

    Examples
    --------
    >>> float(minimum_time(1.0, 2.0, 4.0)), float(minimum_time(4.0, 1.0, 1.0))
    (1.0, 5.0)
    """
    D = np.abs(np.asarray(distance, dtype=float))
    peak = np.minimum(max_velocity, np.sqrt(max_acceleration * D))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(D > 0.0, D / peak + peak / max_acceleration, 0.0)
