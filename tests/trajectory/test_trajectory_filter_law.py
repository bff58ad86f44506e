"""The reference generator's law (PAPER-NOTES 2) worked by hand where the mutation run of
``trajectory/_filter.py`` found it unchecked: sgn(0) = 0 in the velocity factor of u_k, and
the start of a whole sequence (no derivative kick from the target before sample 0)."""

import numpy as np

from emran.trajectory import generate
from emran.trajectory._filter import filter_step


def test_the_velocity_factor_is_one_half_when_its_argument_is_zero():
    # T = 0.25, U = 2, V = 1 (T U = 0.5 < V); x = 1, xdot = -0.5, r = r_prev = 0:
    # e = 1, edot = -0.5, z = (1 / 0.25 - 0.25) / 0.5 = 7.5, zdot = -1,
    # m = floor((1 + sqrt(61)) / 2) = 4, sigma = -1 + 7.5 / 4 + 1.5 = 2.375, sat(sigma) = 1;
    # xdot sgn(sigma) + V - T U = -0.5 + 1 - 0.5 = 0, so the factor (1 + sgn(0)) / 2 = 1/2:
    # u = -U * 1 * 1/2 = -1 (sgn(0) = 1 would give -2, sgn(0) = -1 gives 0)
    x_next, xdot_next, u = filter_step(1.0, -0.5, 0.0, 0.0, 0.25, 2.0, 1.0)
    assert u == -1.0
    assert xdot_next == -0.5 + 0.25 * -1.0  # xdot_{k+1} = xdot_k + T u_k
    assert x_next == 1.0 + 0.125 * (xdot_next - 0.5)  # x_{k+1} = x_k + T/2 (xdot_{k+1} + xdot_k)


def test_one_step_short_of_the_factor_boundary_accelerates_at_the_bound():
    # the same with xdot = -0.25: the argument is 0.25 > 0, the factor 1, u = -U = -2
    # (the rule stops accelerating only once one more step would pass V)
    assert filter_step(1.0, -0.25, 0.0, 0.0, 0.25, 2.0, 1.0)[2] == -2.0


def test_a_sequence_starts_without_a_derivative_kick():
    # at rest on targets[0] = 0; targets[1] = 1: step 0 sees r_0 = r_{-1} = 0 (rdot = 0), so
    # e = edot = 0, z = zdot = 0, m = 1, sigma = 0 and u_0 = 0: sample 1 is still at rest
    targets = np.array([[0.0], [1.0], [1.0], [1.0]])
    ref = generate(targets, 0.01, max_velocity=0.5, max_acceleration=0.2)
    assert ref.q[1, 0] == 0.0 and ref.qd[1, 0] == 0.0
    # step 1 sees the jump: r_1 = 1, r_0 = 0, and accelerates towards it at the bound
    np.testing.assert_allclose(ref.qd[2, 0], 0.01 * 0.2, rtol=1e-12)
