"""Tests of the reference generator [71] (PAPER-NOTES 2) and the paper's references."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.trajectory import (
    PAPER_MAX_ACCELERATION,
    PAPER_MAX_VELOCITY,
    WORKSPACE,
    Reference,
    ReferenceGenerator,
    generate,
    minimum_time,
    paper_reference,
    step_targets,
    training_references,
)
from emran.trajectory._filter import filter_step, published_acceleration

FEW = settings(deadline=None, max_examples=60)


def rest_to_rest_time(D, V, U):
    """Continuous-time minimum time of a rest-to-rest move of length D, |v| <= V, |a| <= U.

    Bang-bang in acceleration: accelerate at U, cruise at V if there is room, decelerate at U.
    Reaching V takes V / U and covers V^2 / (2 U), so a cruise exists iff D >= V^2 / U; then
    T = 2 V / U + (D - V^2 / U) / V = D / V + V / U. Otherwise the profile is a triangle whose two
    halves each cover D / 2 = U t^2 / 2, so T = 2 sqrt(D / U).
    """
    if D >= V * V / U:
        return D / V + V / U
    return 2.0 * math.sqrt(D / U)


@st.composite
def filter_settings(draw, max_ratio=0.5):
    """(T, V, U) with T U / V = ratio <= max_ratio."""
    T = draw(st.floats(0.001, 0.05))
    V = draw(st.floats(0.05, 5.0))
    ratio = draw(st.floats(1e-4, max_ratio))
    return T, V, ratio * V / T


def reach_index(q, qd, r, T, U, V):
    """First sample after which the reference stays on r at rest (to round-off)."""
    off = (np.abs(q - r) > 1e-3 * T * T * U + 1e-12 * (1.0 + abs(r))) | (
        np.abs(qd) > 1e-3 * T * U + 1e-12 * (1.0 + V)
    )
    assert not off[-1], "the target is never reached"
    return int(np.flatnonzero(off)[-1]) + 1 if off.any() else 0


# --- the law itself -------------------------------------------------------------------------


def test_compiled_law_equals_interpreted_law():
    rng = np.random.default_rng(0)
    for _ in range(200):
        x, xdot, r, r_prev = rng.normal(0.0, 1.0, 4)
        T, V, U = 0.01, rng.uniform(0.1, 2.0), rng.uniform(0.1, 5.0)
        xdot = rng.choice([xdot, 0.0, 1.5 * V])
        assert filter_step(x, xdot, r, r_prev, T, U, V) == filter_step.py_func(
            x, xdot, r, r_prev, T, U, V
        )


def test_far_target_from_rest_accelerates_at_the_bound_by_hand():
    # u = U for a far target: qd_k = k T U, q_k = T^2 U k^2 / 2 (the exact double integrator)
    T, V, U = 0.01, 1.0, 2.0
    gen = ReferenceGenerator(T, V, U)
    for k in range(1, 6):
        q, qd, qdd = gen.step(10.0)
        assert qdd[0] == U
        assert qd[0] == pytest.approx(k * T * U, rel=1e-12)
        assert q[0] == pytest.approx(T * T * U * k * k / 2.0, rel=1e-12)


def test_published_law_coasts_above_a_lowered_speed_bound():
    # why the branch exists: at 1 rad/s towards a far target with V = 0.5 the published u is 0
    assert published_acceleration(0.0, 1.0, 100.0, 100.0, 0.01, 2.0, 0.5) == 0.0
    x, xdot, u = filter_step(0.0, 1.0, 100.0, 100.0, 0.01, 2.0, 0.5)
    assert u == -2.0 and xdot == pytest.approx(0.98)


# --- bounds, overshoot, minimum time (hypothesis) --------------------------------------------


@FEW
@given(
    filter_settings(),
    st.lists(st.tuples(st.integers(0, 1500), st.floats(-3.0, 3.0)), min_size=1, max_size=6),
)
def test_velocity_and_acceleration_never_exceed_their_bounds(bounds, switches):
    T, V, U = bounds
    targets = np.zeros((1600, 1))
    for k, value in sorted(switches):
        targets[k:] = value
    ref = generate(targets, T, V, U, initial_position=[0.0])
    assert np.all(np.abs(ref.qd) <= V * (1.0 + 1e-12))
    assert np.all(np.abs(ref.qd_ahead) <= V * (1.0 + 1e-12))
    assert np.all(np.abs(ref.qdd) <= U * (1.0 + 1e-12))


@FEW
@given(filter_settings(), st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
def test_no_overshoot_of_a_constant_target_and_monotone_motion(bounds, start, r):
    T, V, U = bounds
    N = int(rest_to_rest_time(abs(r - start), V, U) / T) + 20
    ref = generate(np.full((N, 1), r), T, V, U, initial_position=[start])
    direction = np.sign(r - start)
    assert np.all(direction * (ref.q[:, 0] - r) <= 1e-12 * (1.0 + abs(r)))
    # on the target the law corrects the position's round-off (the bound above) within one
    # sample, which can reverse the speed by up to that round-off over T
    assert np.all(direction * ref.qd[:, 0] >= -max(1e-9 * V, 1e-12 * (1.0 + abs(r)) / T))


@FEW
@given(filter_settings(), st.floats(1e-9, 1e-3), st.integers(1, 50))
def test_a_jump_from_rest_overshoots_by_less_than_0_6_T2U(bounds, fraction, k):
    # the published backward-difference derivative kicks at a jump: only tiny jumps overshoot
    T, V, U = bounds
    D = fraction * 1e3 * T * T * U  # up to T^2 U
    targets = np.zeros((k + 200, 1))
    targets[k:] = D
    ref = generate(targets, T, V, U, initial_position=[0.0])
    assert np.max(ref.q[:, 0]) - D <= 0.6 * T * T * U * (1.0 + 1e-9)


@settings(deadline=None, max_examples=100)
@given(filter_settings(max_ratio=0.01), st.floats(1e-6, 5.0), st.sampled_from([1.0, -1.0]))
def test_reaches_the_target_within_2_percent_of_minimum_time_plus_two_samples(bounds, D, sign):
    T, V, U = bounds
    t_min = rest_to_rest_time(D, V, U)
    N = int(1.02 * t_min / T) + 10
    r = sign * D
    ref = generate(np.full((N, 1), r), T, V, U, initial_position=[0.0])
    t_reach = T * reach_index(ref.q[:, 0], ref.qd[:, 0], r, T, U, V)
    assert t_reach <= 1.02 * t_min + 2.0 * T
    # the reference is a feasible continuous trajectory: it cannot beat the bound either
    assert t_reach >= t_min - T


def test_minimum_time_matches_the_derivation():
    for D, V, U in [(0.5, 1.0, 2.0), (3.0, 1.0, 2.0), (0.5, 1.0, 2.0), (2.0, 2.0, 1.0)]:
        assert minimum_time(D, V, U) == pytest.approx(rest_to_rest_time(D, V, U), rel=1e-14)
    assert minimum_time(-3.0, 1.0, 2.0) == pytest.approx(rest_to_rest_time(3.0, 1.0, 2.0))
    assert minimum_time(0.0, 1.0, 2.0) == 0.0


# --- bounds changed while running ----------------------------------------------------------


# generate with bounds given per sample is the online generator with set_bounds before each step
# (test_generate_with_bounds_over_time_equals_the_online_generator); it is used here for speed.


@FEW
@given(filter_settings(max_ratio=0.05), st.integers(1, 300), st.floats(0.05, 3.0))
def test_a_new_acceleration_bound_holds_from_the_next_sample(bounds, k0, scale):
    T, V, U = bounds
    U2 = min(scale * U, 0.99 * V / T)
    target = 2.0 * V * V / U  # still moving at k0
    # lowered while braking, U2 cannot stop it in time: allow the overshoot and the way back
    N = k0 + int(2.0 * rest_to_rest_time(target + V * V / U2, V, min(U, U2)) / T) + 50
    U_k = np.where(np.arange(N) < k0, U, U2)[:, None]
    ref = generate(np.full((N, 1), target), T, V, U_k, initial_position=[0.0])
    assert np.all(np.abs(ref.qdd[:k0]) <= U * (1.0 + 1e-12))
    assert np.all(np.abs(ref.qdd[k0:]) <= U2 * (1.0 + 1e-12))
    assert np.all(np.abs(ref.qd) <= V * (1.0 + 1e-12))
    assert ref.q[-1, 0] == pytest.approx(target)


def test_a_new_acceleration_bound_acts_at_once_by_hand():
    gen = ReferenceGenerator(0.01, 1.0, 2.0)
    assert gen.step(10.0)[2][0] == 2.0
    gen.set_bounds(max_acceleration=0.5)
    q, qd, qdd = gen.step(10.0)
    assert qdd[0] == 0.5 and qd[0] == pytest.approx(0.02 + 0.005)


@FEW
@given(
    filter_settings(max_ratio=0.01).filter(lambda b: b[2] * b[0] >= 1e-3 * b[1]),
    st.floats(0.05, 0.9),
    st.sampled_from([1.0, -1.0]),
)
def test_a_lowered_speed_bound_brings_the_speed_down_at_the_acceleration_bound(
    bounds, fraction, sign
):
    T, V, U = bounds
    k0 = int(V / U / T) + 5  # cruising by then
    V2 = max(fraction * V, 1.5 * T * U)
    target = sign * 4.0 * V * V / U  # long enough to be cruising at k0
    N = k0 + int(rest_to_rest_time(abs(target), V2, U) / T) + 50
    V_k = np.where(np.arange(N) < k0, V, V2)[:, None]
    ref = generate(np.full((N, 1), target), T, V_k, U, initial_position=[0.0])
    speed = abs(ref.qd[k0, 0])
    assert speed > V - 2.0 * T * U
    full_steps = int((speed - V2) / (T * U) * (1.0 - 1e-9))
    # while one step at U does not pass V2: exactly U, against the motion
    np.testing.assert_allclose(ref.qdd[k0 : k0 + full_steps, 0], -sign * U, rtol=1e-12)
    # then within the new bound to the end of the move
    assert np.all(np.abs(ref.qd[k0 + full_steps + 1 :]) <= V2 * (1.0 + 1e-12))
    assert np.all(np.abs(ref.qdd) <= U * (1.0 + 1e-12))
    assert ref.q[-1, 0] == pytest.approx(target)


def test_a_lowered_speed_bound_by_hand():
    gen = ReferenceGenerator(0.01, 1.0, 2.0)
    for _ in range(60):
        gen.step(100.0)
    assert gen.velocity[0] == pytest.approx(0.98)  # the cruise, V - T U
    gen.set_bounds(max_velocity=0.9)
    accelerations = [gen.step(100.0)[2][0] for _ in range(6)]
    np.testing.assert_allclose(accelerations, [-2.0, -2.0, -2.0, -2.0, 0.0, 0.0], atol=1e-9)
    assert gen.velocity[0] == pytest.approx(0.9)


def test_generate_with_bounds_over_time_equals_the_online_generator():
    rng = np.random.default_rng(1)
    N, T = 800, 0.01
    targets = step_targets([0.0, 1.0, 4.0], rng.uniform(-1, 1, (3, 2)), N * T, T)
    V = np.repeat(rng.uniform(0.2, 1.0, (4, 2)), N // 4, axis=0)
    U = np.repeat(rng.uniform(0.2, 2.0, (4, 2)), N // 4, axis=0)
    ref = generate(targets, T, V, U, initial_position=[0.1, -0.2])
    gen = ReferenceGenerator(T, V[0], U[0], initial_position=[0.1, -0.2])
    for k in range(N):
        np.testing.assert_array_equal(gen.position, ref.q[k])
        np.testing.assert_array_equal(gen.velocity, ref.qd[k])
        gen.set_bounds(V[k], U[k])
        _, _, qdd = gen.step(targets[k])
        np.testing.assert_array_equal(qdd, ref.qdd[k])


def test_joints_are_independent():
    both = generate(np.full((300, 2), [1.0, -0.5]), 0.01, [0.5, 0.8], [1.0, 3.0], [0.0, 0.2])
    for i, (V, U, x0) in enumerate([(0.5, 1.0, 0.0), (0.8, 3.0, 0.2)]):
        one = generate(both.targets[:, [i]], 0.01, V, U, [x0])
        np.testing.assert_array_equal(one.q[:, 0], both.q[:, i])


# --- Reference and its window --------------------------------------------------------------


def test_window_gives_samples_k_to_k_plus_2_and_the_look_ahead_continues_the_run():
    rng = np.random.default_rng(2)
    targets = step_targets([0.0, 0.5], rng.uniform(-1, 1, (2, 2)), 2.0, 0.01)
    ref = generate(targets, 0.01, 0.6, 0.5, initial_position=[0.0, 0.0])
    N = ref.n_samples
    assert (N, ref.n_joints) == (200, 2) and ref.time[1] == 0.01
    longer = generate(np.vstack([targets, targets[-1:], targets[-1:]]), 0.01, 0.6, 0.5, [0.0, 0.0])
    np.testing.assert_array_equal(ref.q_ahead, longer.q[N:])
    np.testing.assert_array_equal(ref.qd_ahead, longer.qd[N:])
    for k in (0, 7, N - 3, N - 2, N - 1):
        q_rows, qd_rows = ref.window(k)
        np.testing.assert_array_equal(q_rows, longer.q[k : k + 3])
        np.testing.assert_array_equal(qd_rows, longer.qd[k : k + 3])
    np.testing.assert_allclose(ref.qd[1:], ref.qd[:-1] + 0.01 * ref.qdd[:-1], atol=1e-15)
    for bad in (-1, N, 1.0, True):
        with pytest.raises(ValueError, match="k must be"):
            ref.window(bad)


def test_reference_is_read_only():
    ref = generate(np.ones((3, 1)), 0.01, 1.0, 1.0)
    with pytest.raises(ValueError):
        ref.q[0, 0] = 1.0
    with pytest.raises(AttributeError):
        ref.dt = 0.1
    with pytest.raises(ValueError, match="qd must have shape"):
        Reference(
            0.01,
            ref.time,
            ref.q,
            ref.qd[:2],
            ref.qdd,
            ref.targets,
            ref.max_velocity,
            ref.max_acceleration,
            ref.q_ahead,
            ref.qd_ahead,
        )


def test_step_targets_by_hand():
    t = step_targets([0.0, 0.3, 0.3, 0.55], [[1.0], [2.0], [3.0], [4.0]], 1.0, 0.1)
    np.testing.assert_array_equal(t[:, 0], [1, 1, 1, 3, 3, 3, 4, 4, 4, 4])
    assert step_targets([0.5], [[7.0, 8.0]], 1.0, 0.1).shape == (10, 2)


# --- the paper's references ----------------------------------------------------------------


def test_paper_reference_respects_the_bounds_spans_60_s_and_moves_like_fig_5():
    ref = paper_reference()
    assert ref.n_samples * ref.dt == pytest.approx(60.0) and ref.n_joints == 2
    assert np.degrees(PAPER_MAX_VELOCITY) == pytest.approx(35.0)
    assert np.degrees(PAPER_MAX_ACCELERATION) == pytest.approx(10.0)
    assert np.all(np.abs(ref.qd) <= PAPER_MAX_VELOCITY * (1 + 1e-12))
    assert np.all(np.abs(ref.qdd) <= PAPER_MAX_ACCELERATION * (1 + 1e-12))
    assert np.all(ref.q >= WORKSPACE[:, 0] - 1e-12) and np.all(ref.q <= WORKSPACE[:, 1] + 1e-12)
    # some move reaches the speed bound (to within the law's cap V - T U)
    assert np.abs(ref.qd).max() >= PAPER_MAX_VELOCITY - ref.dt * PAPER_MAX_ACCELERATION * 1.01
    # rest-to-rest: at every switch the reference is at rest on the previous target
    switches = np.flatnonzero(np.any(np.diff(ref.targets, axis=0) != 0, axis=1)) + 1
    assert len(switches) >= 6
    np.testing.assert_allclose(ref.q[switches], ref.targets[switches - 1], atol=1e-9)
    np.testing.assert_allclose(ref.qd[switches], 0.0, atol=1e-9)
    moved = np.abs(np.diff(ref.targets[np.r_[0, switches]], axis=0)) > 0
    assert np.any(moved.all(axis=1)) and np.any(moved[:, 0] & ~moved[:, 1])
    assert np.any(moved[:, 1] & ~moved[:, 0])
    assert np.degrees(np.abs(np.diff(ref.targets[np.r_[0, switches]], axis=0))[moved]).min() >= 10


def test_training_references_are_reproducible_varied_and_stay_in_bounds():
    refs = training_references(seed=3, n=4, duration=30.0)
    again = training_references(seed=3, n=2, duration=30.0)
    np.testing.assert_array_equal(refs[1].q, again[1].q)
    assert not np.array_equal(refs[0].q, refs[1].q)
    assert not np.array_equal(refs[0].q, training_references(seed=4, n=1, duration=30.0)[0].q)
    for ref in refs:
        assert ref.n_samples == 3000 and ref.n_joints == 2
        assert np.all(np.abs(ref.qd) <= ref.max_velocity * (1 + 1e-12))
        assert np.all(np.abs(ref.qdd) <= ref.max_acceleration * (1 + 1e-12))
        assert np.all(ref.q >= WORKSPACE[:, 0] - 1e-9) and np.all(ref.q <= WORKSPACE[:, 1] + 1e-9)
        deg_v, deg_a = np.degrees(ref.max_velocity), np.degrees(ref.max_acceleration)
        assert np.all((deg_v >= 15) & (deg_v <= 45)) and np.all((deg_a >= 5) & (deg_a <= 20))
    assert len({float(r.max_velocity[0, 0]) for r in refs}) == 4


# --- validation ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": np.nan}, "dt"),
        ({"max_velocity": -1.0}, "max_velocity"),
        ({"max_acceleration": [1.0, 0.0]}, "max_acceleration"),
        ({"max_acceleration": 200.0}, "dt \\* max_acceleration < max_velocity"),
        ({"initial_position": [0.0, np.inf]}, "position"),
        ({"initial_position": [0.0, 1.0, 2.0]}, "broadcast|shape"),
    ],
)
def test_generator_rejects_bad_arguments(kwargs, name):
    args = {"dt": 0.01, "max_velocity": 1.0, "max_acceleration": [1.0, 2.0]} | kwargs
    with pytest.raises(ValueError, match=name):
        ReferenceGenerator(**args)


def test_bad_input_changes_nothing():
    gen = ReferenceGenerator(0.01, [1.0, 1.0], [1.0, 1.0])
    gen.step([0.5, 0.5])
    state = gen.position, gen.velocity
    for bad in ([np.nan, 0.0], [0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match="target"):
            gen.step(bad)
    with pytest.raises(ValueError, match="max_velocity"):
        gen.set_bounds(max_velocity=[1.0, -1.0])
    with pytest.raises(ValueError, match="max_acceleration"):
        gen.set_bounds(max_acceleration=[1.0, 1000.0])
    np.testing.assert_array_equal(gen.position, state[0])
    np.testing.assert_array_equal(gen.velocity, state[1])
    np.testing.assert_array_equal(gen.max_acceleration, [1.0, 1.0])


def test_batch_entry_points_reject_bad_arguments():
    with pytest.raises(ValueError, match="targets"):
        generate(np.ones(5), 0.01, 1.0, 1.0)
    with pytest.raises(ValueError, match="targets"):
        generate([[np.nan]], 0.01, 1.0, 1.0)
    with pytest.raises(ValueError, match="max_velocity"):
        generate(np.ones((5, 2)), 0.01, np.ones((4, 2)), 1.0)
    with pytest.raises(ValueError, match="initial_position"):
        generate(np.ones((5, 2)), 0.01, 1.0, 1.0, initial_position=[0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="times"):
        step_targets([1.0, 0.0], [[0.0], [1.0]], 1.0, 0.01)
    with pytest.raises(ValueError, match="values"):
        step_targets([0.0, 1.0], [[0.0]], 1.0, 0.01)
    with pytest.raises(ValueError, match="n must be"):
        training_references(0, n=0)
