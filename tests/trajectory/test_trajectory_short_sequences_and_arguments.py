"""The trajectory package at the edges the mutation run found unchecked: the generator's
derivative kick and joint count, the smallest sequences, the held look-ahead, the n-joint test
schedule by hand, the boundary of T U < V, and each bad argument refused naming it.
"""

import warnings

import numpy as np
import pytest

from emran.trajectory import (
    Reference,
    ReferenceGenerator,
    generate,
    joint_space_reference,
    minimum_time,
    reference_workspace,
    step_targets,
)


def test_a_small_target_jump_from_rest_gives_the_derivative_kick_by_hand():
    # PAPER-NOTES 2 with T = 0.1, U = V = 1, at rest on r = 0, then r = 0.001:
    # rdot = 0.01, e = -0.001, edot = -0.01, z = (e/T + edot/2)/(T U) = -0.15, zdot = -0.1,
    # m = floor((1 + sqrt(1 + 1.2)) / 2) = 1, sigma = zdot + z = -0.25, u = 0.25
    # (without the kick, edot = 0: z = -0.1, sigma = -0.1, u = 0.1)
    gen = ReferenceGenerator(0.1, 1.0, 1.0)
    gen.step(0.0)
    q, qd, qdd = gen.step(0.001)
    np.testing.assert_allclose(qdd, [0.25])
    np.testing.assert_allclose(qd, [0.025])
    np.testing.assert_allclose(q, [0.00125])  # x + T/2 (xdot' + xdot)


@pytest.mark.parametrize("kwargs, n", [
    ({}, 1),
    ({"max_velocity": [1.0, 1.0, 1.0]}, 3),
    ({"max_acceleration": [1.0, 1.0, 1.0]}, 3),
    ({"initial_position": [0.0, 0.0, 0.0]}, 3),
])
def test_the_joint_count_is_the_broadcast_size_of_the_three_arrays(kwargs, n):
    args = {"dt": 0.01, "max_velocity": 1.0, "max_acceleration": 1.0} | kwargs
    gen = ReferenceGenerator(**args)
    assert gen.n_joints == n and gen.position.shape == (n,)


def test_tu_equal_to_v_is_refused():
    # 0.1 * 2.0 == 0.2 exactly: the law's cap V - T U would be 0, it never leaves rest
    with pytest.raises(ValueError, match="dt \\* max_acceleration < max_velocity"):
        ReferenceGenerator(0.1, max_velocity=0.2, max_acceleration=2.0)


def test_one_target_gives_one_sample_and_the_look_ahead_by_hand():
    # from rest at 0 towards 1 with T = 0.1, U = 2: u = U, xdot = 0.2, x = T/2 * 0.2 = 0.01,
    # then xdot = 0.4, x = 0.01 + 0.05 * 0.6 = 0.04
    ref = generate(np.ones((1, 1)), 0.1, 1.0, 2.0, initial_position=0.0)
    assert ref.n_samples == 1
    np.testing.assert_allclose(ref.q_ahead[:, 0], [0.01, 0.04])
    np.testing.assert_allclose(ref.qd_ahead[:, 0], [0.2, 0.4])


def test_the_look_ahead_holds_the_last_target_and_bounds():
    targets = np.array([[0.0], [0.0], [1.0]])
    held = generate(np.vstack([targets, targets[-1:], targets[-1:]]), 0.1, 1.0, 2.0)
    ref = generate(targets, 0.1, 1.0, 2.0)
    np.testing.assert_array_equal(ref.q_ahead, held.q[3:])
    np.testing.assert_array_equal(ref.qd_ahead, held.qd[3:])


def test_the_default_start_is_the_first_target():
    ref = generate([[0.0], [1.0], [1.0]], 0.1, 1.0, 2.0)
    assert ref.q[0, 0] == 0.0 and ref.qd[0, 0] == 0.0


def test_a_duration_shorter_than_a_sample_gives_one_sample():
    assert step_targets([0.0], [[1.0]], duration=0.004, dt=0.01).shape == (1, 1)


def test_reference_arrays_are_float():
    ref = generate([[0.0], [1.0]], 0.1, 1.0, 2.0)
    as_ints = Reference(dt=0.1, time=[0, 1], q=[[0], [1]], qd=[[0], [0]], qdd=[[0], [0]],
                        targets=[[0], [1]], max_velocity=[[1], [1]], max_acceleration=[[2], [2]],
                        q_ahead=[[1], [1]], qd_ahead=[[0], [0]])
    assert ref.q.dtype == np.float64
    assert all(getattr(as_ints, name).dtype == np.float64
               for name in ("time", "q", "qd", "qdd", "targets", "q_ahead"))


def test_minimum_time_measures_integer_distances_as_floats():
    # an int8 -128 has no int8 absolute value; as a float, 128 at V = U = 1 takes 128 + 1 s
    assert float(minimum_time(np.int8(-128), 1.0, 1.0)) == 129.0


def test_a_zero_speed_bound_never_arrives_silently():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert float(minimum_time(1.0, 0.0, 1.0)) == np.inf


def test_the_n_joint_schedule_by_hand():
    # home 0, limits +-2 rad: a = min(45 deg, 0.8 * 2 rad) = 45 deg; switches at 1 s, then every
    # 6.5 s, targets c a of _SCHEDULE (joint k alone or all), the first at home
    ref = joint_space_reference(np.zeros(3), np.tile([-2.0, 2.0], (3, 1)))
    switches = [0, 100, 750, 1400, 2050, 2700, 3350, 4000, 4650]
    expected = [[0.0, 0.0, 0.0], [0.7, 0.0, 0.0], [0.7, 0.7, 0.7], [-1.0, -1.0, -1.0],
                [-1.0, -0.5, -1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 0.3], [-0.6, -0.6, -0.6],
                [0.0, 0.0, 0.0]]
    np.testing.assert_allclose(ref.targets[switches] / np.radians(45.0), expected, atol=1e-12)
    changes = 1 + np.flatnonzero(np.any(ref.targets[1:] != ref.targets[:-1], axis=1))
    np.testing.assert_array_equal(changes, switches[1:])


def test_a_move_longer_than_the_switch_period_allows_is_refused():
    # the 90 deg swing -a -> +a at U = 0.15 rad/s^2 (V large): 2 sqrt(pi/2 / 0.15) = 6.47 s > 6 s
    with pytest.raises(ValueError, match="move 4 needs 6.5 s"):
        joint_space_reference(np.zeros(2), np.tile([-2.0, 2.0], (2, 1)), max_velocity=10.0,
                              max_acceleration=0.15)


def test_a_home_on_a_limit_gives_a_joint_that_stays():
    np.testing.assert_array_equal(reference_workspace([0.0, 0.0], [[0.0, 3.0], [-3.0, 0.0]]),
                                  [[0.0, 0.0], [0.0, 0.0]])


@pytest.mark.parametrize("call, message", [
    (lambda: ReferenceGenerator(0.01, np.ones((2, 2)), 1.0), "must be scalars or 1-D"),
    (lambda: ReferenceGenerator(0.01, 1.0, 1.0).reset(0.0, velocity=np.nan),
     "^velocity must be finite"),
    (lambda: ReferenceGenerator(0.01, 1.0, 1.0).set_bounds(max_acceleration=-1.0),
     "max_acceleration must be > 0"),
    (lambda: generate(np.zeros((0, 2)), 0.01, 1.0, 1.0), "targets must have shape"),
    (lambda: generate(np.ones((5, 2)), 0.01, np.ones((1, 2)), 1.0),
     "max_velocity given per sample must have shape"),
    (lambda: generate([[0.0]], object(), 1.0, 1.0), "dt must be"),
    (lambda: Reference(dt=0.1, time=[0.0], q=[0.0], qd=[0.0], qdd=[0.0], targets=[0.0],
                       max_velocity=[1.0], max_acceleration=[1.0], q_ahead=[0.0],
                       qd_ahead=[0.0]), r"q must have shape \(N, n\), got \(1,\)"),
    (lambda: Reference(dt=0.1, time=[0.0], q=[[0.0]], qd=[[0.0]], qdd=[[0.0]], targets=[[0.0]],
                       max_velocity=[[1.0]], max_acceleration=[[1.0]], q_ahead=[[0.0]],
                       qd_ahead=[[0.0], [0.0]]), r"q_ahead must have shape \(2, 1\)"),
    (lambda: Reference(dt=0.1, time=[0.0, 0.1], q=[[0.0]], qd=[[0.0]], qdd=[[0.0]],
                       targets=[[0.0]], max_velocity=[[1.0]], max_acceleration=[[1.0]],
                       q_ahead=[[0.0], [0.0]], qd_ahead=[[0.0], [0.0]]),
     r"time must have shape \(1,\)"),
    (lambda: Reference(dt=-0.1, time=[0.0], q=[[0.0]], qd=[[0.0]], qdd=[[0.0]], targets=[[0.0]],
                       max_velocity=[[1.0]], max_acceleration=[[1.0]], q_ahead=[[0.0], [0.0]],
                       qd_ahead=[[0.0], [0.0]]), "^dt must be"),
    (lambda: reference_workspace([np.nan], [[-1.0, 1.0]]), "^home must be finite"),
    (lambda: reference_workspace([0.0], [[-1.0, np.nan]]), "^q_limits must be finite"),
    (lambda: reference_workspace([0.0], [[-1.0, 0.0, 1.0]]), r"q_limits must have shape \(1, 2\)"),
    (lambda: reference_workspace([-2.0], [[-1.0, 1.0]]), "home must lie inside q_limits"),
    (lambda: reference_workspace([2.0], [[-1.0, 1.0]]), "home must lie inside q_limits"),
    (lambda: step_targets([0.0], [[object()]], 1.0, 0.1), "values must be numbers"),
])
def test_bad_arguments_are_refused_naming_them(call, message):
    with pytest.raises(ValueError, match=message):
        call()
