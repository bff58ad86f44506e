"""The C controller (``emran_smc_init``, ``emran_smc_step``) where the closed-loop comparisons
with the Python do not look: the sector's boundary, the outside rule a setting names, every
diagnostic of a step worked by hand from (25), (28)-(33), an init on a reused buffer, a network
of the wrong size, and a Lambda on the unit circle."""

import ctypes as ct

import numpy as np
import pytest

from emran.export import binding
from emran.network import EMRANConfig

# T = 0.5 and g_M + rho_g = 4 make T^2 (g_M + rho_g) = 1 (sigma~ = sigma) and every number
# below a short binary fraction, so that the hand-worked values are exact
DT, G_NORM, ALPHA = 0.5, 4.0, 0.5


def settings(n, rho_s, theta=0.5, outside="paper", estimator="none", lambda_=0.5,
             g_norm=G_NORM, **kw):
    return binding.smc_settings_struct(n, DT, np.full(n, lambda_) if np.ndim(lambda_) == 0
                                       else lambda_, ALPHA, theta, rho_s, g_norm, 10.0, outside,
                                       estimator, **kw)


def test_on_the_sector_boundary_the_step_cancels_the_estimate(lib):
    """||sigma~(k)|| = rho_s exactly is inside the sector (32): u_n = -(T g)^-1 n_hat, not the
    reaching term (which is 0 there, so only the estimate shows the difference)."""
    c = binding.CController(lib, settings(1, rho_s=0.25, estimator="tde"))
    zero, ref = np.zeros(1), np.zeros((3, 1))
    g = np.array([[1.0]])
    assert c.step(zero, zero, ref, zero, g)[0] == 0.0  # k = 0: s = 0, u = 0
    # k = 1, q = qd = 0.25: (28) s = (1 - 0.5) q + T qd = 0.25, (29) sigma = s - 0.5 * 0 = 0.25,
    # (32) sigma~ = 0.25 = rho_s; (25) n(0) = qd(1) - qd(0) - T (f + g u)(0) = 0.25 = n_hat (TDE)
    u = c.step(np.array([0.25]), np.array([0.25]), ref, zero, g)
    assert c.struct.sigma_tilde_norm == 0.25 and c.struct.inside == 1
    assert c.diagnostic("n_hat")[0] == 0.25
    # (31) inside: u_n = -n_hat / (T g) = -0.5; (30) T^2 g u_eq = -0.5 q - T (2 - 0.5) qd
    # + 0.5 s = -0.1875, u_eq = -0.75
    assert c.diagnostic("u_n")[0] == -0.5 and c.diagnostic("u_eq")[0] == -0.75
    assert u[0] == -1.25


@pytest.mark.parametrize("outside", ["paper", "zero"])
def test_a_first_step_outside_the_sector_by_hand(lib, outside):
    """Two joints, k = 0, outside the sector, g_M + rho_g = 16 (T^2 (g_M + rho_g) = 4): every
    diagnostic of the step from the equations by hand, and the outside rule the settings name
    ("paper": (31)'s reaching term, "zero": u_n = 0)."""
    c = binding.CController(lib, settings(2, rho_s=0.05, theta=(0.5, 0.25), outside=outside,
                                          g_norm=16.0))
    q = np.array([0.6, 0.8])
    g = np.diag([2.0, 4.0])
    u = c.step(q, np.zeros(2), np.zeros((3, 2)), np.zeros(2), g)
    s = 0.5 * q  # (28) (I - Lambda) q, qd = 0 and q_ref = 0
    sigma = (1.0 - ALPHA) * s  # (29) with s(-1) := s(0): 0.15, 0.2
    np.testing.assert_allclose(c.diagnostic("s"), s, rtol=1e-15)
    np.testing.assert_allclose(c.diagnostic("sigma"), sigma, rtol=1e-15)
    np.testing.assert_allclose(c.diagnostic("sigma_tilde"), sigma / 4.0, rtol=1e-15)  # (32)
    assert c.struct.sigma_tilde_norm == pytest.approx(0.0625, rel=1e-15)  # ||(0.15, 0.2)|| / 4
    assert c.struct.inside == 0
    # (30) T^2 g u_eq = -(I - Lambda) q + alpha s = -0.15, -0.2
    u_eq = np.array([-0.6 / 2.0, -0.8 / 4.0])
    np.testing.assert_allclose(c.diagnostic("u_eq"), u_eq, rtol=1e-15)
    # (31) outside, "paper": Theta (||sigma~|| - rho_s) / sqrt(2)
    u_n = (np.array([0.5, 0.25]) * 0.0125 / np.sqrt(2.0) if outside == "paper"
           else np.zeros(2))
    np.testing.assert_allclose(c.diagnostic("u_n"), u_n, rtol=1e-12, atol=0)
    np.testing.assert_allclose(u, u_eq + u_n, rtol=1e-14)
    np.testing.assert_allclose(c.diagnostic("u"), u_eq + u_n, rtol=1e-14)
    assert not c.diagnostic("n_meas").any() and not c.diagnostic("n_hat").any()
    np.testing.assert_array_equal(c.diagnostic("chi"), [0.6, 0.8, 0.0, 0.0, 0.0, 0.0])  # (33)


def _garbage(struct):
    """Fill a controller's struct with 7.0 in every double (a buffer that held something)."""
    size = ct.sizeof(struct)
    junk = np.full(size // 8, 7.0)
    ct.memmove(ct.addressof(struct), junk.ctypes.data, size)


def test_init_on_a_reused_buffer_clears_the_guard_the_history_and_the_diagnostics(lib):
    """emran_smc_init promises diagnostics that read as zeros until a step succeeds, a guard
    with no record (PAPER-NOTES 25) and no history, whatever the buffer held before."""
    net = binding.CNetwork(lib, 6, 2, EMRANConfig.paper(max_neurons=8))
    c = binding.CController.__new__(binding.CController)
    c.lib, c.network, c.n, c.struct = lib, net, 2, binding.SMC()
    _garbage(c.struct)
    field = ct.c_char_p()
    code = lib.lib.emran_smc_init(ct.byref(c.struct),
                                  ct.byref(settings(2, 0.5, estimator="nn", guarded=True)),
                                  ct.byref(net.struct), ct.byref(field))
    assert code == 0
    s = c.struct
    assert list(s.guard[:5]) == [0.0] * 5  # m_1, m_2, gated, the two mean squares
    assert s.sigma_tilde_norm == 0.0
    assert (s.inside, s.saturated, s.fault, s.started, s.have_chi_prev) == (0, 0, 0, 0, 0)
    for name in ("s", "sigma", "sigma_tilde", "n_meas", "n_hat", "u_eq", "u_n", "u", "chi"):
        assert not c.diagnostic(name).any(), name
    assert not any(s.history[: 5 * 2]) and not any(s.g_prev[:4])


@pytest.mark.parametrize("inputs, outputs", [(6, 1), (5, 2), (6, 3), (4, 1)])
def test_a_network_of_the_wrong_size_is_refused(lib, inputs, outputs):
    """A network estimator of n joints needs 3 n inputs (33) and n outputs: either wrong is
    refused, naming the estimator."""
    net = binding.CNetwork(lib, inputs, outputs, EMRANConfig.paper(max_neurons=8))
    with pytest.raises(ValueError, match="b'estimator'"):
        binding.CController(lib, settings(2, 0.5, estimator="nn"), net)
    binding.CController(lib, settings(2, 0.5, estimator="nn"),
                        binding.CNetwork(lib, 6, 2, EMRANConfig.paper(max_neurons=8)))


@pytest.mark.parametrize("lambda_", [[[1.0]], [[-1.0]], np.diag([1.0, 0.0]),
                                     np.diag([0.0, -1.0]), [[0.6, 0.8], [-0.8, 0.6]]])
def test_a_lambda_on_the_unit_circle_is_refused(lib, lambda_):
    """Spectral radius exactly 1 (Frobenius norm 1 for the first four): (27) needs it below 1,
    so the check's ||Lambda^(2^j)||_F < 1 must be strict."""
    lam = np.array(lambda_, dtype=float)
    with pytest.raises(ValueError, match="b'lambda_'"):
        binding.CController(lib, settings(len(lam), 0.5, lambda_=lam))


def test_a_nilpotent_lambda_of_frobenius_norm_one_is_accepted(lib):
    """rho = 0 although ||Lambda||_F = 1: its square is 0, below 1."""
    binding.CController(lib, settings(2, 0.5, lambda_=np.array([[0.0, 1.0], [0.0, 0.0]])))
