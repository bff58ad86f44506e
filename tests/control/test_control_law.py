"""The sliding mode law of one sample (``emran.control.law``): the C library's two functions,
which the controller, the sweeps' compiled loop and the exported controller all run, against
the per-formula numpy reference, and the result codes they promise."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran import clib
from emran.control import SlidingModeController, law

T = 0.01
LAMBDA = 0.5 * np.eye(2)
LAWS = {"c": (law.surface, law.switching),
        "reference": (law.reference_surface, law.reference_switching)}


def _surface(kind="c", f=(0.0, 0.0), g=((10.0, 0.0), (0.0, 10.0)), q=(0.1, -0.2), s_prev=None):
    out, history = np.zeros((law.LAW_ROWS, 2)), np.zeros((law.HIST_ROWS, 2))
    if s_prev is not None:
        history[law.HIST_S] = s_prev
    code, norm = LAWS[kind][0](np.array(q), np.zeros(2), np.zeros((3, 2)), np.array(f),
                               np.array(g), history, np.eye(2), s_prev is not None, LAMBDA, 0.5,
                               T, 12.0, out, law.scratch(2))
    return code, norm, out


def test_the_controller_runs_the_c_law():
    assert clib.extension() is not None
    assert law.surface is clib.extension().law_surface
    assert law.switching is clib.extension().law_switching
    assert law.LAW_ROWS == clib.extension().LAW_ROWS and law.HIST_ROWS == clib.extension().HIST_ROWS


@pytest.mark.parametrize("kind", LAWS)
def test_surface_codes_name_the_fault(kind):
    assert _surface(kind)[0] == 0
    assert _surface(kind, f=(np.nan, 0.0))[0] == law.E_F
    assert _surface(kind, g=((np.inf, 0.0), (0.0, 1.0)))[0] == law.E_G
    assert _surface(kind, g=((1.0, 2.0), (2.0, 4.0)))[0] == law.E_SINGULAR  # det g = 0
    # a finite measurement whose u_eq of (30) overflows: (Lambda - I + alpha s) q / T^2 g
    assert _surface(kind, q=(1e306, 0.0))[0] == law.E_UEQ
    assert _surface(kind, q=(1e3, 0.0), g=((1e-305, 0.0), (0.0, 1.0)))[0] == law.E_UEQ
    # this sample's terms fit, but the history's s(k-1) makes sigma~ of (32) overflow
    assert _surface(kind, s_prev=(-1.7e308, 0.0))[0] == law.E_SURFACE
    assert _surface(kind, s_prev=(1.0, 0.0))[0] == 0


@pytest.mark.parametrize("kind", LAWS)
@pytest.mark.parametrize("inside", [True, False])
def test_switching_codes_name_the_fault_and_write_nothing(kind, inside):
    _, norm, out = _surface(kind)
    g = 10.0 * np.eye(2)

    def run(n_hat, theta=(1.0, 1.0)):
        history, g_prev = np.zeros((law.HIST_ROWS, 2)), np.eye(2)
        code, saturated = LAWS[kind][1](np.ones(2), np.ones(2), g, np.array(n_hat), inside,
                                        norm, 0.0, np.array(theta), True, T, np.full(2, 10.0),
                                        out.copy(), history, g_prev, law.scratch(2))
        if code:  # a refusal writes neither the history nor g(k-1), and clipped nothing
            assert not history.any() and np.array_equal(g_prev, np.eye(2))
            assert saturated is False
        return code

    assert run((0.0, 0.0)) == 0
    assert run((np.nan, 0.0)) == law.E_NHAT
    # u_n of (31) overflows: -(T g)^-1 n_hat inside, Theta (||sigma~|| - rho_s) outside
    assert run((1e308, 0.0) if inside else (0.0, 0.0), theta=(1.0, 1e308 / norm * 10)) == law.E_UN


@settings(deadline=None, max_examples=150)
@given(n=st.integers(1, 6), seed=st.integers(0, 2**32 - 1), started=st.booleans(),
       outside_paper=st.booleans(), scale=st.sampled_from([1e-3, 1.0, 30.0]))
def test_the_c_law_is_the_reference_on_random_samples(n, seed, started, outside_paper, scale):
    """Any n (the closed form of n = 2 and the elimination of the others), with and without a
    history, both sides of the sector: the C's every row and history entry equal the
    per-formula numpy to rounding."""
    rng = np.random.default_rng(seed)
    m = rng.normal(size=(n, n))
    Lambda = 0.9 * m / max(np.abs(np.linalg.eigvals(m)).max(), 1e-3)
    g = 10.0 * np.eye(n) + rng.normal(size=(n, n))
    args = [scale * rng.normal(size=n), scale * rng.normal(size=n),
            scale * rng.normal(size=(3, n)), rng.normal(size=n), g,
            rng.normal(size=(law.HIST_ROWS, n)), 10.0 * np.eye(n) + rng.normal(size=(n, n)),
            started, Lambda, 0.6, T, 15.0]
    n_hat = 1e-3 * rng.normal(size=n)
    results = {}
    for kind, (surface, switching) in LAWS.items():
        out, history, g_prev = np.zeros((law.LAW_ROWS, n)), args[5].copy(), args[6].copy()
        code, norm = surface(*args[:5], history, g_prev, *args[7:], out, law.scratch(n))
        assert code == 0
        for inside in (norm <= 0.5, not norm <= 0.5):  # both branches of (31)
            o, h, gp = out.copy(), history.copy(), g_prev.copy()
            code, saturated = switching(args[1], args[3], g, n_hat, inside, norm, 0.5,
                                        np.full(n, 0.4), outside_paper, T, np.full(n, 5.0), o,
                                        h, gp, law.scratch(n))
            assert code == 0
            results[kind, inside] = (norm, saturated, o, h, gp)
    for inside in (True, False):
        (nc, sc, oc, hc, gc), (nr, sr, orf, hr, gr) = results["c", inside], results["reference",
                                                                                     inside]
        assert nc == pytest.approx(nr, rel=1e-12, abs=1e-300) and sc == sr
        for a, b in ((oc, orf), (hc, hr), (gc, gr)):
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(b).max()))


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


def test_without_the_extension_the_controller_runs_the_reference(monkeypatch):
    import importlib

    monkeypatch.setattr(clib, "extension", lambda: None)
    reference = importlib.reload(law)
    try:
        assert reference.surface is reference.reference_surface
        assert reference.switching is reference.reference_switching
    finally:
        monkeypatch.undo()
        importlib.reload(law)


@pytest.mark.parametrize("position, bad, error", [
    (1, np.zeros(1), r"qd must have at least 2 entries, got 1"),
    (2, np.zeros((3, 2), dtype=np.float32), r"q_ref must be an aligned C-contiguous float64 array"),
    (5, [0.0] * 10, r"history must be a numpy array"),
    (12, np.zeros((12, 2))[:, ::2], r"out must be an aligned C-contiguous writeable float64"),
    (13, np.zeros(3), r"scratch must have at least 10 entries, got 3"),
])
def test_the_extension_checks_each_argument_before_it_computes(position, bad, error):
    out = np.full((law.LAW_ROWS, 2), 7.0)
    args = [np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros(2), 10.0 * np.eye(2),
            np.zeros((law.HIST_ROWS, 2)), np.eye(2), False, LAMBDA, 0.5, T, 12.0, out,
            law.scratch(2)]
    args[position] = bad
    with pytest.raises((TypeError, ValueError), match=error):
        law.surface(*args)
    assert (out == 7.0).all()  # nothing written
    with pytest.raises(TypeError, match=r"law_surface\(q, qd"):
        law.surface(*args[:13])
