"""Point-to-point references for an n-joint arm, built the way :func:`paper_reference` is.

Each joint moves rest-to-rest by the generator of [71] between targets inside a box around the
arm's home posture that stays inside its joint limits (:func:`reference_workspace`): some moves one
joint alone, some all joints together, as the paper's test sequence moves q2, q3 alone and
together.
"""

import numpy as np

from ._validation import finite_array, positive_scalar
from .paper import PAPER_MAX_ACCELERATION, PAPER_MAX_VELOCITY
from .reference import generate, minimum_time, step_targets

MAX_AMPLITUDE = np.radians(45.0)
"""Largest excursion of a joint from home (rad): a swing from +45 to -45 deg takes 6 s at the
paper's 35 deg/s and 10 deg/s^2, inside the schedule's 6.5 s between switches."""

LIMIT_MARGIN = 0.8
"""A joint moves at most 80 % of the way from home to either of its limits."""

SWITCH_PERIOD = 6.5
"""Seconds between target switches; the first switch is at 1 s."""

# (excursion as a fraction of the amplitude, joints moving): None = all joints, an int k = the
# k-th joint (mod n) alone; the last switch (46.5 s) sends every joint home
_SCHEDULE = ((0.7, 0), (0.7, None), (-1.0, None), (-0.5, 1), (1.0, None), (0.3, 2), (-0.6, None),
             (0.0, None))


def reference_workspace(home, q_limits):
    """The box (n, 2) of positions the references stay in: home +- a_j, with
    a_j = min(MAX_AMPLITUDE, LIMIT_MARGIN x the distance from home to the nearer limit).

    >>> reference_workspace([0.0, 1.0], [[-3.0, 3.0], [0.5, 2.0]]).round(3)
    array([[-0.785,  0.785],
           [ 0.6  ,  1.4  ]])
    """
    home = finite_array(home, "home")
    limits = finite_array(q_limits, "q_limits")
    if home.ndim != 1 or limits.shape != (home.size, 2):
        raise ValueError(f"q_limits must have shape ({home.size}, 2), got {limits.shape}")
    if np.any(home < limits[:, 0]) or np.any(home > limits[:, 1]):
        raise ValueError("home must lie inside q_limits")
    room = np.minimum(home - limits[:, 0], limits[:, 1] - home)
    amplitude = np.minimum(MAX_AMPLITUDE, LIMIT_MARGIN * room)
    return np.stack((home - amplitude, home + amplitude), axis=1)


def joint_space_reference(home, q_limits, dt=0.01, duration=60.0,
                          max_velocity=PAPER_MAX_VELOCITY,
                          max_acceleration=PAPER_MAX_ACCELERATION):
    """The test reference for n joints: 60 s of rest-to-rest moves inside the joints' limits.

    Switches every :data:`SWITCH_PERIOD` s from 1 s: the targets are home + c a_j, with the
    excursions c of ``_SCHEDULE`` (one joint alone or all together) and a_j the half-width of
    :func:`reference_workspace`; the last target is home, so the arm ends at rest where it started.
    Every move finishes before the next switch (checked).

    Parameters
    ----------
    home : (n,) rad, the start and end posture.
    q_limits : (n, 2) rad, the joint limits (low, high).
    dt, duration : float, s.
    max_velocity, max_acceleration : float or (n,), the bounds V, U of the generator [71].

    Returns
    -------
    Reference

    Examples
    --------
    >>> ref = joint_space_reference(np.zeros(6), np.tile([-2.0, 2.0], (6, 1)))
    >>> ref.n_samples, ref.n_joints
    (6000, 6)
    >>> bool(np.allclose(ref.q[-1], 0.0)), bool(np.abs(ref.q).max() <= np.radians(45.0) + 1e-12)
    (True, True)
    """
    dt = positive_scalar(dt, "dt")
    duration = positive_scalar(duration, "duration")
    box = reference_workspace(home, q_limits)
    home = box.mean(axis=1)
    amplitude = 0.5 * (box[:, 1] - box[:, 0])
    n = home.size
    times, targets = [0.0], [home]
    for i, (excursion, joint) in enumerate(_SCHEDULE):
        target = targets[-1].copy()
        moving = np.arange(n) if joint is None else [joint % n]
        target[moving] = home[moving] + excursion * amplitude[moving]
        move = np.max(minimum_time(target - targets[-1], max_velocity, max_acceleration))
        if move > SWITCH_PERIOD - 0.5:
            raise ValueError(f"max_velocity, max_acceleration: move {i} needs {move:.1f} s, more "
                             f"than the {SWITCH_PERIOD} s between switches")
        times.append(1.0 + SWITCH_PERIOD * i)
        targets.append(target)
    return generate(step_targets(times, np.array(targets), duration, dt), dt, max_velocity,
                    max_acceleration)
