"""The C law's linear solve where the random cases of tests/control/test_control_law.py do not
go: a g whose Gaussian elimination must swap rows (n > 2; the random g there are diagonally
dominant, so partial pivoting never swaps), a zero g_11 among them. u_eq of (30) and the
cancelling term -(T g)^-1 n_hat of (31) are both solved with g; the C must give the numpy
reference's values, which solve with LAPACK."""

import itertools

import numpy as np
import pytest

from emran.control import law

T = 0.01


def _pivoting_g(n, order, rng):
    """g = P M: M diagonally dominant, P the permutation `order` of its rows, so that the
    elimination's pivot in column j is row order^-1(j) and the rows must be swapped."""
    m = 4.0 * np.eye(n) + 0.3 * rng.uniform(-1.0, 1.0, (n, n))
    return m[list(order)]


def _both(n, g, n_hat, seed):
    """(C, reference) outputs of the surface and the switching (inside the sector) for g."""
    rng = np.random.default_rng(seed)
    m = rng.normal(size=(n, n))
    Lambda = 0.8 * m / np.abs(np.linalg.eigvals(m)).max()
    args = [rng.normal(size=n), rng.normal(size=n), rng.normal(size=(3, n)), rng.normal(size=n),
            g]
    history, g_prev = rng.normal(size=(law.HIST_ROWS, n)), 4.0 * np.eye(n)
    results = []
    for surface, switching in ((law.surface, law.switching),
                               (law.reference_surface, law.reference_switching)):
        out, h, gp = np.zeros((law.LAW_ROWS, n)), history.copy(), g_prev.copy()
        code, norm = surface(*args, h, gp, True, Lambda, 0.6, T, 15.0, out, law.scratch(n))
        assert code == 0
        code, _ = switching(args[1], args[3], g, n_hat, True, norm, 1e9, np.full(n, 0.5), True,
                            T, np.full(n, 1e9), out, h, gp, law.scratch(n))
        assert code == 0
        results.append(out)
    return results


@pytest.mark.parametrize("order", list(itertools.permutations(range(3))))
def test_every_row_order_of_a_three_joint_g_solves_as_the_reference(order):
    """Every permutation of g's rows for n = 3 (four need a swap at the first column, three at
    the second): u_eq and the cancelling term equal numpy's solve to rounding."""
    g = _pivoting_g(3, order, np.random.default_rng(3))
    n_hat = np.array([0.02, -0.05, 0.03])
    c, reference = _both(3, g, n_hat, seed=11)
    for row in (law.ROW_U_EQ, law.ROW_U_N, law.ROW_U):
        np.testing.assert_allclose(c[row], reference[row], rtol=1e-11, atol=1e-13)
    # and solve g u_n = -n_hat / T: the cancelling term of (31), corrected (PAPER-NOTES 1)
    np.testing.assert_allclose(g @ c[law.ROW_U_N], -n_hat / T, rtol=1e-11)


@pytest.mark.parametrize("n", [4, 5, 6, 8])
def test_a_reversed_and_a_shuffled_g_solve_as_the_reference(n):
    """n > 3 with rows reversed (a swap at each of the first n / 2 columns) and shuffled."""
    rng = np.random.default_rng(n)
    for order in (list(range(n))[::-1], list(rng.permutation(n))):
        g = _pivoting_g(n, order, rng)
        n_hat = 0.05 * rng.normal(size=n)
        c, reference = _both(n, g, n_hat, seed=n + 100)
        for row in (law.ROW_U_EQ, law.ROW_U_N, law.ROW_U):
            np.testing.assert_allclose(c[row], reference[row], rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("n", [3, 4])
def test_a_g_with_a_zero_first_entry_is_not_singular(n):
    """g_11 = 0 but g invertible (a cyclic permutation of a diagonal): the solve must pivot, not
    report EMRAN_E_SINGULAR; u_eq is then the exact g^-1 rhs, checked against g itself."""
    d = np.arange(2.0, 2.0 + n)
    g = np.roll(np.diag(d), 1, axis=0)  # row i holds d_{i-1} in column i - 1
    assert g[0, 0] == 0.0
    out, history = np.zeros((law.LAW_ROWS, n)), np.zeros((law.HIST_ROWS, n))
    q = np.linspace(0.1, 0.4, n)
    code, _ = law.surface(q, np.zeros(n), np.zeros((3, n)), np.zeros(n), g, history, np.eye(n),
                          False, 0.5 * np.eye(n), 0.5, T, 12.0, out, law.scratch(n))
    assert code == 0
    # (30) with qd = 0, q_ref = 0, f = 0, s = 0.5 q: T^2 g u_eq = -0.5 q + 0.5 s = -0.25 q,
    # and u_eq_i = -0.25 q_{i+1} / (T^2 d_i) (row i + 1 of g holds d_i in column i)
    np.testing.assert_allclose(out[law.ROW_U_EQ], -0.25 * np.roll(q, -1) / (T**2 * d),
                               rtol=1e-13)


@pytest.mark.parametrize("n", [3, 4])
def test_a_g_whose_second_pivot_is_below_the_first_rows_entry_is_not_singular(n):
    """After the first column, the pivot of column 2 is the largest |entry| of the rows below,
    whatever row 1 holds: here g_22 = 0, g_32 = 1 and g_12 = 5, so a pivot search that compared
    with row 1 would keep the zero and report g singular (det g = -1)."""
    g = np.eye(n)
    g[:3, :3] = [[1.0, 5.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
    out, history = np.zeros((law.LAW_ROWS, n)), np.zeros((law.HIST_ROWS, n))
    q = np.linspace(0.1, 0.4, n)
    code, _ = law.surface(q, np.zeros(n), np.zeros((3, n)), np.zeros(n), g, history, np.eye(n),
                          False, 0.5 * np.eye(n), 0.5, T, 12.0, out, law.scratch(n))
    assert code == 0
    np.testing.assert_allclose(out[law.ROW_U_EQ], np.linalg.solve(g, -0.25 * q / T**2),
                               rtol=1e-13)
    # the cancelling term of (31) solves with the same g
    n_hat = np.linspace(-0.01, 0.02, n)
    code, _ = law.switching(np.zeros(n), np.zeros(n), g, n_hat, True, 0.0, 1.0, np.full(n, 0.5),
                            True, T, np.full(n, 1e9), out, history, np.eye(n), law.scratch(n))
    assert code == 0
    np.testing.assert_allclose(out[law.ROW_U_N], -np.linalg.solve(g, n_hat / T), rtol=1e-13)


def _refusal(n, **changes):
    """(C, reference) (code, norm) of law.surface on a two-step sample with `changes`."""
    args = dict(q=np.full(n, 0.1), qd=np.zeros(n), q_ref=np.zeros((3, n)), f=np.zeros(n),
                g=10.0 * np.eye(n), history=np.zeros((law.HIST_ROWS, n)), g_prev=np.eye(n))
    args.update(changes)
    results = []
    for surface in (law.surface, law.reference_surface):
        out = np.zeros((law.LAW_ROWS, n))
        results.append(surface(*args.values(), True, 0.5 * np.eye(n), 0.5, T, 12.0, out,
                               law.scratch(n)))
    return results


@pytest.mark.parametrize("n", [2, 3, 4])
def test_a_measured_uncertainty_that_overflows_is_refused(n):
    """n(k-1) of (25) is the history's only term that s, u_eq, sigma and sigma~ do not hold:
    the previous f and g u summing past the largest double make n(k-1) infinite with every
    other row finite, and the surface must refuse that sample (EMRAN_E_SURFACE, the code
    emran_smc_step answers by dropping the history) as the reference does."""
    history = np.zeros((law.HIST_ROWS, n))
    history[law.HIST_F, 0] = history[law.HIST_U, 0] = 1.7e308  # f(k-1) + g(k-1) u(k-1) = inf
    c, reference = _refusal(n, history=history)
    assert c == reference == (law.E_SURFACE, 0.0)
    history[law.HIST_U, 0] = -1.7e308  # the same sample without the overflow is taken
    c, reference = _refusal(n, history=history)
    assert c[0] == reference[0] == 0


@pytest.mark.parametrize("case", [
    dict(f=np.array([np.nan, 0.0])), dict(g=np.array([[np.inf, 0.0], [0.0, 1.0]])),
    dict(g=np.array([[1.0, 2.0], [2.0, 4.0]])), dict(q=np.array([1e306, 0.0])),
    dict(history=np.array([[0.0, 0.0]] * 3 + [[-1.7e308, 0.0]] + [[0.0, 0.0]]))])
def test_a_refused_surface_reports_a_zero_norm(case):
    """Every refusal of the surface answers (code, 0.0), the reference's norm, whatever the
    refusal (a non-finite f or g, a singular g, u_eq or sigma~ overflowing)."""
    c, reference = _refusal(2, **case)
    assert c[0] < 0 and c == reference
    assert c[1] == 0.0


@pytest.mark.parametrize("n", [3, 4])
def test_a_diagonal_g_solves_and_a_g_with_a_zero_column_is_singular(n):
    """The elimination's zero-pivot test reads the pivot itself: a diagonal g (zeros off the
    pivots) solves exactly, and a g whose second column is zero, with non-zero entries beside
    it, is reported singular (EMRAN_E_SINGULAR, as numpy's solve), not divided by zero."""
    d = np.arange(2.0, 2.0 + n)
    c, reference = _refusal(n, g=np.diag(d))
    assert c[0] == reference[0] == 0
    g = np.eye(n)
    g[0, 1:] = 5.0
    g[:, 1] = 0.0  # column 2 zero: singular
    c, reference = _refusal(n, g=g)
    assert c == reference == (law.E_SINGULAR, 0.0)
