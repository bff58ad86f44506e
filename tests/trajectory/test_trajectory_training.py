"""The training references' schedule, read back from the references: what the docstring of
``training_references`` promises about the moves, the dwells, the interrupted moves and the bounds,
checked on every switch of eight 60 s references; the defaults and the argument checks.
"""

import numpy as np
import pytest
from scipy import stats

from emran.trajectory import (
    WORKSPACE,
    joint_space_reference,
    minimum_time,
    training_references,
)

DT = 0.01
LOW, HIGH = WORKSPACE[:, 0], WORKSPACE[:, 1]


def moves(ref):
    """(previous target, target, V, U, duration, interrupted) of every move but the last.

    A move starts where the target changes (the first at sample 0, from the start posture q[0]);
    an interrupted move is one whose successor keeps its bounds, since a move from rest draws
    new bounds (from continuous distributions, so they differ)."""
    switches = np.r_[0, 1 + np.flatnonzero(np.any(ref.targets[1:] != ref.targets[:-1], axis=1))]
    found = []
    for j, (s, s_next) in enumerate(zip(switches[:-1], switches[1:], strict=True)):
        previous = ref.q[0] if j == 0 else ref.targets[switches[j - 1]]
        V, U = ref.max_velocity[s], ref.max_acceleration[s]
        interrupted = np.array_equal(ref.max_velocity[s_next], V)
        found.append((previous, ref.targets[s], V, U, (s_next - s) * DT, interrupted))
    return found


# per test, not per module: mutmut runs on a mutant only the tests that called the mutated
# function, and a module's fixture is called by its first test alone
@pytest.fixture
def references():
    return training_references(seed=11, n=8)


def test_interrupted_moves_last_30_to_80_percent_of_their_minimum_time(references):
    ratios = [duration / np.max(minimum_time(target - previous, V, U))
              for ref in references
              for previous, target, V, U, duration, interrupted in moves(ref) if interrupted]
    assert ratios
    # the switch acts at the first sample at or after its time: up to one sample late
    assert min(ratios) >= 0.3 - 1e-9 and max(ratios) <= 0.8 + DT


def test_a_move_to_rest_dwells_half_a_second_to_two_seconds(references):
    dwells, dwells_after_interruption = [], []
    for ref in references:
        listed = moves(ref)
        for j, (previous, target, V, U, duration, interrupted) in enumerate(listed):
            if interrupted:
                continue
            if j > 0 and listed[j - 1][5]:
                # after an interruption: time to stop plus the longest rest-to-rest move
                allowed = np.max(V / U + minimum_time(HIGH - LOW, V, U))
                dwells_after_interruption.append(duration - allowed)
            else:
                dwells.append(duration - np.max(minimum_time(target - previous, V, U)))
    for found in (dwells, dwells_after_interruption):
        assert found
        assert min(found) >= 0.5 - DT and max(found) <= 2.0 + DT
    # uniform over 0.5-2 s: the dwells spread over the range
    assert min(dwells) < 1.0 and max(dwells) > 1.5


def test_one_move_in_five_is_interrupted_and_never_two_in_a_row(references):
    from_rest = interrupted_count = 0
    for ref in references:
        flags = [m[5] for m in moves(ref)]
        assert not any(a and b for a, b in zip(flags[:-1], flags[1:], strict=True))
        # a move from rest: the first, or one after a move that ran to rest
        starts_at_rest = [True] + [not f for f in flags[:-1]]
        from_rest += sum(starts_at_rest)
        interrupted_count += sum(f for f, r in zip(flags, starts_at_rest, strict=True) if r)
    low, high = stats.binom.ppf([0.0005, 0.9995], from_rest, 0.2)  # 99.9 % band
    assert low <= interrupted_count <= high


def test_moves_take_one_joint_or_both_to_targets_over_the_whole_workspace(references):
    moved, targets = set(), []
    for ref in references:
        assert np.all(ref.q[0] >= LOW) and np.all(ref.q[0] <= HIGH)
        assert np.any(ref.q[0] != ref.targets[0])  # the first move starts at the start posture
        assert np.all(ref.qd[0] == 0.0)
        for previous, target, *_ in moves(ref):
            moved.add(tuple(bool(c) for c in target != previous))
            targets.append(target)
    assert moved == {(True, False), (False, True), (True, True)}
    targets = np.array(targets)
    margin = 0.05 * (HIGH - LOW)
    assert np.all(targets.min(axis=0) < LOW + margin)
    assert np.all(targets.max(axis=0) > HIGH - margin)
    assert np.all(targets >= LOW) and np.all(targets <= HIGH)
    assert len({tuple(ref.q[0]) for ref in references}) == len(references)


def test_defaults_are_eight_references_of_60_s_at_100_hz():
    refs = training_references(seed=0)
    assert len(refs) == 8
    assert all(ref.n_samples == 6000 and ref.dt == 0.01 for ref in refs)
    ref = joint_space_reference(np.zeros(2), [[-2.0, 2.0], [-2.0, 2.0]])
    assert ref.n_samples == 6000 and ref.dt == 0.01


def test_equal_range_ends_give_that_bound_everywhere():
    ref = training_references(0, n=1, duration=5.0, velocity_range=(0.5, 0.5),
                              acceleration_range=(0.2, 0.2))[0]
    assert np.all(ref.max_velocity == 0.5) and np.all(ref.max_acceleration == 0.2)


@pytest.mark.parametrize("kwargs, message", [
    ({"n": True}, "n must be an integer"),
    ({"dt": 0.0}, "dt must be"),
    ({"duration": -1.0}, "duration must be"),
    ({"velocity_range": (-1.0, 1.0)}, r"velocity_range must be \(low, high\)"),
    ({"velocity_range": (0.0, 1.0)}, "velocity_range must be"),
    ({"acceleration_range": (0.3, 0.2)}, "acceleration_range must be"),
    ({"workspace": [[0.0, 1.0, 2.0], [0.0, 1.0, 2.0]]}, "workspace must be"),
    ({"workspace": [-1.0, 1.0]}, "workspace must be"),
    ({"workspace": [[0.1, 0.1], [-1.0, 1.0]]}, "workspace must be"),
    ({"workspace": [["a", "b"]]}, "workspace must be numbers"),
])
def test_training_references_refuse_bad_arguments_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        training_references(0, **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"dt": 0.0}, "dt must be"),
    ({"duration": 0.0}, "duration must be"),
])
def test_joint_space_reference_refuses_bad_arguments_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        joint_space_reference(np.zeros(2), [[-2.0, 2.0], [-2.0, 2.0]], **kwargs)
