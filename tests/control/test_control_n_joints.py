"""The controllers for n = 3 and n = 6 joints, against cases derived by hand."""

import math

import numpy as np
import pytest

from emran.control import (
    BoundaryLayerSMC,
    ComputedTorqueController,
    DelayResidualEstimator,
    PIDController,
    SlidingModeController,
    TimeDelayEstimator,
    ZeroEstimator,
)
from emran.network import EMRAN, EMRANConfig

T = 0.01
LAMBDA = (0.9, 0.8, 0.7)
ALPHA = 0.5
G_DIAG = (10.0, 12.0, 8.0)


class Diagonal:
    """qdd = f + g u with f = -qd and a constant diagonal g (3 joints)."""

    n_joints = 3

    def f(self, q, qd):
        return -np.asarray(qd, dtype=float)

    def g(self, q):
        return np.diag(G_DIAG)


class Triangular:
    """A constant upper-triangular g, solvable by back substitution by hand."""

    n_joints = 3
    G = np.array([[2.0, 1.0, 0.0], [0.0, 4.0, 2.0], [0.0, 0.0, 5.0]])

    def f(self, q, qd):
        return np.array([1.0, 0.0, -1.0])

    def g(self, q):
        return self.G


def _smc(rho_s, estimator=None, model=None, outside="paper"):
    return SlidingModeController(model or Diagonal(), dt=T, voltage_limit=100.0, rho_s=rho_s,
                                 g_norm=12.0, lambda_=LAMBDA, alpha=ALPHA,
                                 theta=(0.2, 0.4, 0.6), estimator=estimator, outside=outside)


def _ramp(c):
    """q_ref rows k, k+1, k+2 = (0, 1, 2) x 0.001 c per joint."""
    c = np.asarray(c, dtype=float)
    return np.outer([0.0, 0.001, 0.002], c), np.zeros((3, c.size))


def test_smc_inside_the_sector_is_the_equivalent_control_by_hand():
    # from rest at 0, f = 0: (30) T^2 g u = -Lambda r1 + r2 + alpha s, s = -r1 (28), so
    # u_i = c_i 0.001 (2 - lambda_i - alpha) / (T^2 g_ii) = c_i 10 (1.5 - lambda_i) / g_ii
    q_ref, qd_ref = _ramp((1.0, 2.0, 3.0))
    smc = _smc(rho_s=1e6)
    u = smc.step(np.zeros(3), np.zeros(3), q_ref, qd_ref)
    assert u == pytest.approx([0.6, 2 * 10 * 0.7 / 12, 3.0])
    # (29) sigma(0) = (1 - alpha) s(0); (32) sigma~ = sigma / (T^2 g_norm)
    sigma = 0.5 * -0.001 * np.array([1.0, 2.0, 3.0])
    assert smc.last.sigma == pytest.approx(sigma)
    assert smc.last.sigma_tilde_norm == pytest.approx(np.linalg.norm(sigma) / (T * T * 12.0))
    assert smc.last.inside and np.all(smc.last.u_n == 0.0)


def test_smc_outside_the_sector_adds_the_reaching_term_over_sqrt_n():
    q_ref, qd_ref = _ramp((1.0, 2.0, 3.0))
    smc = _smc(rho_s=1.0)
    u = smc.step(np.zeros(3), np.zeros(3), q_ref, qd_ref)
    norm = math.sqrt(1 + 4 + 9) * 0.0005 / (T * T * 12.0)
    # (31) u_n = Theta (||sigma~|| - rho_s) / sqrt(3) per joint
    u_n = np.array([0.2, 0.4, 0.6]) * (norm - 1.0) / math.sqrt(3.0)
    assert not smc.last.inside
    assert smc.last.u_n == pytest.approx(u_n)
    assert u == pytest.approx(np.array([0.6, 2 * 10 * 0.7 / 12, 3.0]) + u_n)


def test_smc_measures_n_and_the_tde_cancels_it_by_hand():
    # step 0 from rest with u0 (the equivalent control above); the arm really reached qd1:
    # (25) n(0) = qd1 - qd0 - T (f0 + g u0) and inside the sector, with TDE n_hat(1) = n(0),
    # (31 corrected, PAPER-NOTES 1) u_n(1) = -(T g)^-1 n(0)
    q_ref, qd_ref = _ramp((1.0, 2.0, 3.0))
    smc = _smc(rho_s=1e6, estimator=TimeDelayEstimator(3))
    u0 = smc.step(np.zeros(3), np.zeros(3), q_ref, qd_ref)
    qd1 = np.array([0.05, -0.02, 0.1])
    smc.step(np.zeros(3), qd1, q_ref, qd_ref)
    n0 = qd1 - T * (np.array(G_DIAG) * u0)
    assert smc.last.n == pytest.approx(n0)
    assert smc.last.n_hat == pytest.approx(n0)
    assert smc.last.u_n == pytest.approx(-n0 / (T * np.array(G_DIAG)))
    assert smc.last.chi == pytest.approx(np.concatenate((np.zeros(3), np.zeros(3), n0)))


def test_smc_solves_with_a_full_g_for_six_joints():
    rng = np.random.default_rng(6)
    g = np.eye(6) * 8.0 + rng.uniform(-1.0, 1.0, (6, 6))

    class Full:
        def f(self, q, qd):
            return np.sin(q)

        def g(self, q):
            return g

    smc = SlidingModeController(Full(), dt=T, voltage_limit=1e6, rho_s=1e6, g_norm=12.0,
                                lambda_=np.full(6, 0.9), alpha=0.95, theta=np.full(6, 0.3))
    q, qd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    q_ref, qd_ref = rng.uniform(-1, 1, (3, 6)), np.zeros((3, 6))
    u = smc.step(q, qd, q_ref, qd_ref)
    lam = 0.9 * np.eye(6)
    s = (np.eye(6) - lam) @ q + T * qd - q_ref[1] + lam @ q_ref[0]
    rhs = (-(np.eye(6) - lam) @ q - T * (2 * np.eye(6) - lam) @ qd - T * T * np.sin(q)
           - lam @ q_ref[1] + q_ref[2] + 0.95 * s)
    assert T * T * g @ u == pytest.approx(rhs)


def test_nn_smc_with_an_emran_of_3n_inputs_learns_on_six_joints():
    net = EMRAN(18, 6, config=EMRANConfig.paper(), seed=0)

    class Identity:
        n_joints = 6

        def f(self, q, qd):
            return np.zeros(6)

        def g(self, q):
            return 10.0 * np.eye(6)

    smc = SlidingModeController(Identity(), dt=T, voltage_limit=10.0, rho_s=1e6, g_norm=10.0,
                                lambda_=np.full(6, 0.9), alpha=0.95, theta=np.full(6, 0.3),
                                estimator=net)
    q_ref, qd_ref = np.zeros((3, 6)), np.zeros((3, 6))
    qd = np.zeros(6)
    for _ in range(50):
        # a constant unmodelled acceleration of 0.5 rad/s^2 on every joint: n = T 0.5
        u = smc.step(np.zeros(6), qd, q_ref, qd_ref)
        qd = qd + T * (10.0 * u + 0.5)
    assert smc.last.chi.shape == (18,)
    assert smc.last.n == pytest.approx(np.full(6, T * 0.5))
    assert net.n_neurons >= 1
    assert np.abs(smc.last.n_hat - T * 0.5).max() < 0.5 * T * 0.5


def test_delay_residual_estimator_for_three_joints():
    est = DelayResidualEstimator(ZeroEstimator(3), 3)
    assert est.predict_one(np.arange(9.0)) == pytest.approx([6.0, 7.0, 8.0])


def test_pid_for_three_joints_by_hand():
    pid = PIDController(kp=(1.0, 2.0, 3.0), ki=(0.5, 0.5, 0.5), kd=(0.1, 0.2, 0.3), dt=0.1,
                        voltage_limit=(10.0, 10.0, 0.5), derivative_filter=0.0)
    q_ref, qd_ref = np.ones((3, 3)), np.full((3, 3), 2.0)
    u = pid.step(np.zeros(3), np.zeros(3), q_ref, qd_ref)
    # u = kp e + ki (T e) + kd edot with e = 1, edot = 2; the third joint clips at 0.5
    assert u == pytest.approx([1.0 + 0.05 + 0.2, 2.0 + 0.05 + 0.4, 0.5])
    assert pid.last.saturated


def test_computed_torque_for_three_joints_by_back_substitution():
    ct = ComputedTorqueController(Triangular(), dt=T, voltage_limit=100.0, kp=(4.0, 4.0, 4.0),
                                  kd=(0.0, 0.0, 0.0))
    q_ref = np.array([[1.0, 0.5, 1.5]] * 3)
    u = ct.step(np.zeros(3), np.zeros(3), q_ref, np.zeros((3, 3)))
    # qdd_des = Kp e = (4, 2, 6); b = qdd_des - f = (3, 2, 7): u3 = 7/5, u2 = (2 - 2 u3)/4,
    # u1 = (3 - u2)/2
    u3 = 7.0 / 5.0
    u2 = (2.0 - 2.0 * u3) / 4.0
    assert u == pytest.approx([(3.0 - u2) / 2.0, u2, u3])


def test_boundary_layer_smc_for_three_joints_by_hand():
    smc = BoundaryLayerSMC(Diagonal(), dt=T, voltage_limit=100.0, lambda_c=5.0, gain=4.0,
                           boundary_layer=(0.1, 0.1, 1.0))
    q = np.array([-0.01, 0.1, 0.0])
    qd = np.array([0.0, 0.0, 0.5])
    u = smc.step(q, qd, np.zeros((3, 3)), np.zeros((3, 3)))
    # e = -q, edot = -qd; s = edot + 5 e = (0.05, -0.5, -0.5); K sat(s / phi) = (2, -4, -2);
    # qdd_des = 5 edot + K sat = (2, -4, -4.5); u = (qdd_des - f) / g_ii, f = -qd
    expected = (np.array([2.0, -4.0, -4.5]) + qd) / np.array(G_DIAG)
    assert u == pytest.approx(expected)
    assert smc.last.inside_layer.tolist() == [True, False, True]


class Huge:
    """A finite estimate so large that n_hat / T overflows (a learner running away)."""

    def predict_one(self, x):
        return np.full(3, 1e308)

    def learn_one(self, x, y):
        """Nothing to learn."""


def test_an_estimate_that_overflows_over_t_falls_back_on_three_joints():
    """n > 2 solves (31) with LAPACK, which raises on an infinite right-hand side: the law
    must see the overflow first and take n_hat = 0, as on two joints (found when the Panda's
    conditions study crashed on such a trial)."""
    smc, plain = _smc(10.0, Huge(), Triangular()), _smc(10.0, None, Triangular())
    q, qd = np.zeros(3), np.zeros(3)
    ref = (np.zeros((3, 3)), np.zeros((3, 3)))
    u = smc.step(q, qd, *ref)
    assert smc.last.inside and smc.last.fault == "estimate"
    np.testing.assert_array_equal(u, plain.step(q, qd, *ref))
    assert np.all(np.isfinite(u))
