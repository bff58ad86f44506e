"""The sliding mode law's public compiled kernels (``emran.control.kernels``, used by compiled
closed loops) return the result codes their docstrings promise, and the surface norm they
report cannot underflow."""

import numpy as np
import pytest

from emran.control import SlidingModeController
from emran.control.kernels import N_HIST, N_ROWS, surface_into, switching_into

T = 0.01
LAMBDA = 0.5 * np.eye(2)


def _surface(f=(0.0, 0.0), g=((10.0, 0.0), (0.0, 10.0)), q=(0.1, -0.2)):
    out = np.zeros((N_ROWS, 2))
    code, norm = surface_into(np.array(q), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)),
                              np.array(f), np.array(g), np.zeros((N_HIST, 2)), np.eye(2), False,
                              LAMBDA, 0.5, T, 12.0, out)
    return code, norm, out


def test_surface_codes_name_the_fault():
    assert _surface()[0] == 0
    assert _surface(f=(np.nan, 0.0))[0] == 5  # f not finite
    assert _surface(g=((np.inf, 0.0), (0.0, 1.0)))[0] == 6  # g not finite
    assert _surface(g=((1.0, 2.0), (2.0, 4.0)))[0] == 7  # det g = 0
    # a finite measurement whose u_eq of (30) overflows: (Lambda - I) q / T^2 = -5e309
    with np.errstate(over="ignore"):
        assert _surface(q=(1e306, 0.0))[0] == 8


@pytest.mark.parametrize("inside", [True, False])
def test_switching_codes_name_the_fault(inside):
    _, norm, out = _surface()
    g = 10.0 * np.eye(2)

    def run(n_hat, theta=(1.0, 1.0)):
        return switching_into(np.zeros(2), np.zeros(2), g, np.array(n_hat), inside, norm, 0.0,
                              np.array(theta), True, T, np.full(2, 10.0), out.copy(),
                              np.zeros((N_HIST, 2)), np.eye(2))[0]

    assert run((0.0, 0.0)) == 0
    assert run((np.nan, 0.0)) == 1  # n_hat not finite
    with np.errstate(over="ignore"):
        # u_n of (31) overflows: -(T g)^-1 n_hat inside, Theta (||sigma~|| - rho_s) outside
        assert run((1e308, 0.0) if inside else (0.0, 0.0), theta=(1.0, 1e308 / norm * 10)) == 2


def test_a_surface_too_small_to_square_has_its_norm():
    """||sigma~|| is computed by scaling first: sigma~ near 1e-196 squares to 0 in floating
    point, the norm must not."""
    class Model:
        def f(self, q, qd):
            return np.zeros(2)

        def g(self, q):
            return 10.0 * np.eye(2)

    smc = SlidingModeController(Model(), T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)
    smc.step(np.array([3e-200, 4e-200]), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    sigma_tilde = smc.last.sigma_tilde
    assert np.all(sigma_tilde**2 == 0.0) and np.all(sigma_tilde != 0.0)
    # abs=0: pytest.approx's default absolute tolerance, 1e-12, would take any norm near
    # 1e-196, 0 included
    assert smc.last.sigma_tilde_norm == pytest.approx(np.hypot(*sigma_tilde), rel=1e-12, abs=0)
