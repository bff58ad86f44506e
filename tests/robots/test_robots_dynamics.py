"""The nominal model: structural properties of (22), the state form (23)-(24), the bounds (32)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.robots import ERICC_WORKSPACE, ArmParameters, NominalModel, Uncertainty
from emran.robots.analytic import derivative
from emran.robots.lumped import lumped_parameters

PRESETS = [ArmParameters.ericc_like(), ArmParameters.siciliano()]
angles = st.floats(-math.pi, math.pi)
speeds = st.floats(-3.0, 3.0)


@pytest.mark.parametrize("params", PRESETS)
@settings(deadline=None, max_examples=40)
@given(q=st.tuples(angles, angles))
def test_inertia_is_symmetric_positive_definite(params, q):
    b = NominalModel(params).inertia(np.array(q))
    np.testing.assert_array_equal(b, b.T)
    assert np.linalg.eigvalsh(b).min() > 0.0


@pytest.mark.parametrize("params", PRESETS)
@settings(deadline=None, max_examples=40)
@given(q=st.tuples(angles, angles), qd=st.tuples(speeds, speeds))
def test_bdot_minus_2c_is_skew_symmetric(params, q, qd):
    model = NominalModel(params)
    q, qd = np.array(q), np.array(qd)
    eps = 1e-6
    b_dot = (model.inertia(q + eps * qd) - model.inertia(q - eps * qd)) / (2 * eps)
    n = b_dot - 2 * model.coriolis(q, qd)
    np.testing.assert_allclose(n + n.T, 0.0, atol=1e-6 * max(1.0, np.abs(b_dot).max()))


def test_coriolis_is_the_christoffel_form():
    """C qd = Bdot qd - 1/2 d/dq (qd^T B qd), from Lagrange's equations, by finite differences."""
    model = NominalModel(ArmParameters.siciliano())
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        eps = 1e-6
        b_dot = (model.inertia(q + eps * qd) - model.inertia(q - eps * qd)) / (2 * eps)
        grad = np.array(
            [
                (qd @ model.inertia(q + eps * e) @ qd - qd @ model.inertia(q - eps * e) @ qd)
                / (4 * eps)
                for e in np.eye(2)
            ]
        )
        np.testing.assert_allclose(model.coriolis(q, qd) @ qd, b_dot @ qd - grad, atol=1e-5)


@pytest.mark.parametrize("params", PRESETS)
@settings(deadline=None, max_examples=40)
@given(q=st.tuples(angles, angles))
def test_gravity_is_the_gradient_of_the_potential_energy(params, q):
    model = NominalModel(params)
    q = np.array(q)
    eps = 1e-6
    grad = [
        (model.potential_energy(q + eps * e) - model.potential_energy(q - eps * e)) / (2 * eps)
        for e in np.eye(2)
    ]
    np.testing.assert_allclose(model.gravity(q), grad, atol=1e-6 * np.abs(model.gravity(q)).max())


def test_potential_energy_is_mass_times_height():
    """Hand case: Siciliano arm straight up has its masses at their heights above the shoulder."""
    model = NominalModel(ArmParameters.siciliano())
    expected = (50 * 0.5 + 5 * 1.0 + 50 * 1.5) * 9.81
    assert model.potential_energy(np.array([math.pi / 2, 0.0])) == pytest.approx(expected)


def test_state_form_solves_the_equations_of_motion():
    """B (f + g u) + C qd + F_v qd + G = A (k_r k_t / R_a) u, the voltage form of PAPER-NOTES 12
    behind an amplifier of gain A."""
    p = ArmParameters.ericc_like()
    model = NominalModel(p)
    rng = np.random.default_rng(2)
    q, qd, u = rng.uniform(-2, 2, (5, 2)), rng.uniform(-1, 1, (5, 2)), rng.uniform(-10, 10, (5, 2))
    qdd = model.f(q, qd) + np.einsum("nij,nj->ni", model.g(q), u)
    lhs = (
        np.einsum("nij,nj->ni", model.inertia(q), qdd)
        + np.einsum("nij,nj->ni", model.coriolis(q, qd), qd)
        + model.friction(qd)
        + model.gravity(q)
    )
    # the motor sees A u (A the amplifier gain)
    np.testing.assert_allclose(lhs, p.amplifier_gain * np.array(p.motor_gains) * u,
                               rtol=1e-10, atol=1e-10)
    kr, kt, kv, ra, fm = (
        np.array(x)
        for x in (
            p.gear_ratios,
            p.torque_constants,
            p.back_emf_constants,
            p.armature_resistances,
            p.motor_friction,
        )
    )
    np.testing.assert_allclose(model.friction(qd), kr**2 * (fm + kt * kv / ra) * qd)


def test_kernel_matches_the_pure_functions():
    """The numba derivative re-states (22); it must agree with dynamics.py on random states."""
    p = ArmParameters.siciliano().replace(rotor_coupling=True)
    model = NominalModel(p)
    theta = lumped_parameters(p)
    rng = np.random.default_rng(3)
    zeros = np.zeros(2)
    no_sines = (np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))
    for _ in range(20):
        q, qd, u = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2), rng.uniform(-50, 50, 2)
        x = np.concatenate([q, qd, zeros])
        dx = derivative(theta, x, u, 0.0, *no_sines, zeros, np.array([zeros, 0.1 + zeros]),
                        0.005, zeros, zeros)
        np.testing.assert_allclose(dx[:2], qd)
        np.testing.assert_allclose(dx[2:4], model.f(q, qd) + model.g(q) @ u, rtol=1e-10, atol=1e-9)


def test_methods_broadcast_and_validate():
    model = NominalModel(ArmParameters.ericc_like())
    q = np.zeros((4, 3, 2))
    assert model.inertia(q).shape == (4, 3, 2, 2)
    assert model.f(q, q).shape == (4, 3, 2)
    with pytest.raises(ValueError, match="q"):
        model.inertia(np.zeros(3))
    with pytest.raises(ValueError, match="qd"):
        model.f(np.zeros(2), [np.nan, 0.0])
    with pytest.raises(ValueError, match="^qd must be a float array"):
        model.friction(["a", "b"])


class TestBounds:
    model = NominalModel(ArmParameters.ericc_like())

    def test_no_uncertainty_gives_zero_rho_g_and_nominal_g_min(self):
        b = self.model.bounds(*ERICC_WORKSPACE, qdd_max=(1.0, 1.0))
        assert b.rho_g == 0.0
        assert b.rho_f == b.rho_f_margin > 0.0
        # 10.3157 per volt at the motor (the calibration), times the amplifier's gain
        assert b.g_min == pytest.approx(10.3157 * ArmParameters.ericc_like().amplifier_gain,
                                        abs=1e-3)
        assert b.rho_s == pytest.approx((b.rho_f + b.rho_g * math.sqrt(2) * 10.0) / b.g_min)

    def test_g_bounds_agree_with_a_direct_sampling(self):
        b = self.model.bounds(*ERICC_WORKSPACE, n_grid=9, qdd_max=(1.0, 1.0))
        rng = np.random.default_rng(4)
        q = rng.uniform(ERICC_WORKSPACE.q_min, ERICC_WORKSPACE.q_max, (2000, 2))
        s = np.linalg.svd(self.model.g(q), compute_uv=False)
        assert s[:, 0].max() <= b.g_M * (1 + 1e-9)  # g_M is attained at q3 = 0, on the grid
        assert s[:, -1].min() >= b.g_min * (1 - 1e-9)

    def test_payload_and_errors_widen_the_bounds(self):
        base = self.model.bounds(*ERICC_WORKSPACE, qdd_max=(1.0, 1.0))
        unc = Uncertainty(payload_mass=2.0, payload_time=5.0, mass_error=0.05)
        wide = self.model.bounds(*ERICC_WORKSPACE, unc, qdd_max=(1.0, 1.0))
        assert wide.rho_g > 0.0 and wide.rho_f > base.rho_f and wide.g_min < base.g_min
        assert wide.g_M == base.g_M  # the nominal g does not change

    def test_rho_f_covers_the_actual_truth(self):
        """||Delta f|| of the actual truth, sampled at random, stays below rho_f."""
        unc = Uncertainty(payload_mass=2.0, mass_error=(0.05, -0.05), coulomb_friction=0.1)
        b = self.model.bounds(*ERICC_WORKSPACE, unc, qdd_max=(1.0, 1.0))
        truth = NominalModel(unc.truth_parameters(self.model.params))
        truth.theta = lumped_parameters(truth.params, 2.0)
        rng = np.random.default_rng(5)
        q = rng.uniform(ERICC_WORKSPACE.q_min, ERICC_WORKSPACE.q_max, (2000, 2))
        qd = rng.uniform(-np.array(ERICC_WORKSPACE.qd_max), ERICC_WORKSPACE.qd_max, (2000, 2))
        coulomb = -np.linalg.solve(truth.inertia(q), 0.1 * np.sign(qd)[..., None])[..., 0]
        delta_f = truth.f(q, qd) + coulomb - self.model.f(q, qd)
        # the grid misses the maxima between its points by far less than 2 %
        assert np.linalg.norm(delta_f, axis=1).max() <= 1.02 * (b.rho_f - b.rho_f_margin)
        delta_g = truth.g(q) - self.model.g(q)
        assert np.linalg.svd(delta_g, compute_uv=False)[:, 0].max() <= b.rho_g * 1.02

    def test_noise_margin_is_as_documented(self):
        unc = Uncertainty(velocity_noise=0.01, velocity_resolution=0.002)
        plain = self.model.bounds(*ERICC_WORKSPACE, qdd_max=(0.0, 0.0))
        noisy = self.model.bounds(*ERICC_WORKSPACE, unc, qdd_max=(0.0, 0.0))
        per_joint = (3 * math.sqrt(2) * 0.01 + 0.002) / 0.01
        assert noisy.rho_f - plain.rho_f == pytest.approx(math.sqrt(2) * per_joint)

    def test_bad_workspace_is_rejected(self):
        with pytest.raises(ValueError, match="q_max"):
            self.model.bounds((0.0, 0.0), (-1.0, 1.0), (1.0, 1.0))
        with pytest.raises(ValueError, match="n_grid"):
            self.model.bounds(*ERICC_WORKSPACE, n_grid=1)


def test_closed_form_singular_values_match_the_svd():
    from emran.robots.nominal import _singular_values

    rng = np.random.default_rng(7)
    m = rng.normal(size=(500, 2, 2)) * rng.uniform(1e-3, 1e3, (500, 1, 1))
    m[0] = [[1.0, 2.0], [2.0, 4.0]]  # singular
    expected = np.linalg.svd(m, compute_uv=False)
    largest, smallest = _singular_values(m)
    np.testing.assert_allclose(largest, expected[:, 0], rtol=1e-12)
    np.testing.assert_allclose(smallest, expected[:, 1], rtol=1e-10, atol=1e-12 * largest.max())
