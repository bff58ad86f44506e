"""The paper's reference trajectories: the test sequence like Fig. 5 and random training sequences.

Joint order is (q2, q3), the two controlled links of the ERICC arm, in radians of joint coordinate.
"""

import numpy as np

from ._validation import float_array, positive_scalar
from .reference import generate, minimum_time, step_targets

PAPER_MAX_VELOCITY = np.radians(35.0)
"""Velocity bound of the experiments, |qdot_i| < 35 deg/s (section IV-C), in rad/s."""

PAPER_MAX_ACCELERATION = np.radians(10.0)
"""Acceleration bound of the experiments, |qddot_i| < 10 deg/s^2 (section IV-C), in rad/s^2."""

WORKSPACE = np.radians([[-30.0, 60.0], [-70.0, 70.0]])
"""Joint ranges (rad), rows (q2, q3), columns (low, high): where the references stay.

Our choice (the paper gives none): q2 in [-30, 60] deg, q3 in [-70, 70] deg around the nominal
posture (0, 0). q3's range is wide enough for a rest-to-rest move to reach 35 deg/s at 10 deg/s^2
(that takes at least V^2 / U = 122.5 deg).
"""

TRAINING_VELOCITY_RANGE = (float(np.radians(15.0)), float(np.radians(45.0)))
"""Range of the velocity bounds of :func:`training_references` (rad/s): 15-45 deg/s."""

TRAINING_ACCELERATION_RANGE = (float(np.radians(5.0)), float(np.radians(20.0)))
"""Range of the acceleration bounds of :func:`training_references` (rad/s^2): 5-20 deg/s^2."""

# Fig. 5 is not in our text copy of the paper: this schedule is our choice of (switch time s,
# (q2, q3) target deg). Every move is rest-to-rest and ends at least 1.2 s before the next
# switch; the 140 deg move of q3 at 13 s is the one that reaches 35 deg/s.
_PAPER_SCHEDULE = (
    (0.0, (0.0, 0.0)),
    (1.0, (45.0, 0.0)),  # q2 alone, 45 deg
    (6.5, (45.0, -70.0)),  # q3 alone, 70 deg
    (13.0, (45.0, 70.0)),  # q3 alone, 140 deg: cruises at 35 deg/s for 0.5 s
    (22.0, (-30.0, 0.0)),  # both: 75 and 70 deg
    (29.0, (60.0, -50.0)),  # both: 90 deg (q2's whole range) and 50 deg
    (36.5, (60.0, 40.0)),  # q3 alone, 90 deg
    (44.0, (15.0, -20.0)),  # both: 45 and 60 deg
    (50.5, (-20.0, -20.0)),  # q2 alone, 35 deg
    (55.5, (0.0, 0.0)),  # both back to the nominal posture, at rest from 58.3 s
)


def paper_reference(dt=0.01, duration=60.0):
    """The test reference: two joints, 60 s, bounds 35 deg/s and 10 deg/s^2, like Fig. 5.

    Fig. 5 is not in our copy of the paper, so the target schedule is our choice (see
    ``_PAPER_SCHEDULE``): nine target switches, 13 rest-to-rest joint moves of 20 to 140 deg,
    starting at the nominal posture (0, 0) and back there at rest from 58.3 s; q2 and q3 move alone
    and together, inside :data:`WORKSPACE`. One move of q3 (140 deg) reaches the speed bound
    (cruising 0.5 s at 34.9 deg/s, the law's cap V - T U); the others have triangular speed
    profiles peaking at 14-30 deg/s. A ``duration`` other than 60 s truncates the schedule or holds
    its last target.

    Parameters
    ----------
    dt : float
        Sampling time (s); the paper samples every 0.01 s.
    duration : float
        Length (s).

    Returns
    -------
    Reference
        ``round(duration / dt)`` samples of (q2, q3), in rad.

    Examples
    --------
    >>> ref = paper_reference()
    >>> ref.n_samples, ref.n_joints
    (6000, 2)
    >>> bool(np.degrees(abs(ref.qd)).max() <= 35.0), bool(np.degrees(abs(ref.qdd)).max() <= 10.0)
    (True, True)
    """
    times = [t for t, _ in _PAPER_SCHEDULE]
    values = np.radians([target for _, target in _PAPER_SCHEDULE])
    targets = step_targets(times, values, duration, dt)
    return generate(targets, dt, PAPER_MAX_VELOCITY, PAPER_MAX_ACCELERATION)


def training_references(
    seed,
    n=8,
    dt=0.01,
    duration=60.0,
    velocity_range=TRAINING_VELOCITY_RANGE,
    acceleration_range=TRAINING_ACCELERATION_RANGE,
    workspace=WORKSPACE,
):
    """Random references for training the network: "planned trajectories chosen with different
    shapes and bounds on trajectory derivatives" (section IV-B).

    Each reference starts at rest at a random posture in ``workspace`` and is a sequence of
    moves: each move sets a new uniform random target for one joint or for all of them (equal
    odds; for two joints: q2, q3 or both).
    Each move that starts from rest draws new bounds per joint, uniform in the ranges. Four moves
    in five run to rest and then dwell 0.5-2 s; one in five is interrupted at 30-80 % of its
    minimum time by the next move, which keeps the bounds and is given time to come to rest (so
    the reference stays in the workspace): moves that neither start nor end at rest.

    Parameters
    ----------
    seed : int
        Reference i depends only on (seed, i), not on n.
    n : int
        Number of references.
    dt, duration : float
        Sampling time and length (s) of each reference.
    velocity_range, acceleration_range : (float, float)
        Ranges of the bounds V (rad/s) and U (rad/s^2); default 15-45 deg/s and 5-20 deg/s^2.
    workspace : (n, 2) rad
        Joint ranges (low, high) per joint; default :data:`WORKSPACE` (two joints).

    Returns
    -------
    list of Reference

    Examples
    --------
    >>> refs = training_references(seed=0, n=2, duration=20.0)
    >>> len(refs), refs[0].n_samples, refs[0].n_joints
    (2, 2000, 2)
    >>> bool(np.all(abs(refs[1].qd) <= refs[1].max_velocity + 1e-12))
    True
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    dt = positive_scalar(dt, "dt")
    duration = positive_scalar(duration, "duration")
    for name, (low, high) in (
        ("velocity_range", velocity_range),
        ("acceleration_range", acceleration_range),
    ):
        if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low <= high):
            raise ValueError(f"{name} must be (low, high) with 0 < low <= high, got {(low, high)}")
    # a non-numeric workspace is refused naming it (numpy's own error names no argument)
    workspace = float_array(workspace, "workspace")
    if workspace.ndim != 2 or workspace.shape[1] != 2 or not np.all(
        workspace[:, 0] < workspace[:, 1]
    ):
        raise ValueError(f"workspace must be (n, 2) rows (low, high), low < high, got {workspace}")
    children = np.random.SeedSequence(seed).spawn(n)
    return [
        _training_reference(
            np.random.default_rng(child), dt, duration, velocity_range, acceleration_range,
            workspace,
        )
        for child in children
    ]


def _training_reference(rng, dt, duration, velocity_range, acceleration_range, workspace):
    """One random reference (see :func:`training_references`)."""
    low, high = workspace[:, 0], workspace[:, 1]
    n_joints = low.size
    # one joint alone or all together; for two joints [[0], [1], [0, 1]]
    choices = [[j] for j in range(n_joints)] + [list(range(n_joints))]
    start = rng.uniform(low, high)
    times, targets, velocities, accelerations = [], [], [], []
    t, target, interrupted = 0.0, start, False
    V = U = None
    while t < duration:
        if not interrupted:
            V = rng.uniform(*velocity_range, size=n_joints)
            U = rng.uniform(*acceleration_range, size=n_joints)
        previous = target
        moving = choices[rng.integers(len(choices))]
        target = previous.copy()
        target[moving] = rng.uniform(low[moving], high[moving])
        if interrupted:
            # the move starts anywhere, moving: allow stopping plus the longest rest-to-rest move,
            # and let it finish, so that the next bounds are drawn at rest
            move_time = float(np.max(V / U + minimum_time(high - low, V, U)))
            interrupted = False
        else:
            move_time = float(np.max(minimum_time(target - previous, V, U)))
            interrupted = rng.random() < 0.2
        times.append(t)
        targets.append(target)
        velocities.append(V)
        accelerations.append(U)
        t += rng.uniform(0.3, 0.8) * move_time if interrupted else move_time + rng.uniform(0.5, 2.0)
    return generate(
        step_targets(times, targets, duration, dt),
        dt,
        step_targets(times, velocities, duration, dt),
        step_targets(times, accelerations, duration, dt),
        initial_position=start,
    )
