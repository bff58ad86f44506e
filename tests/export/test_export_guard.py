"""The C law and learner never keep or answer a non-finite value: a step returns EMRAN_OK with a
finite voltage within +-U_M, or an error with the last good voltage and nothing changed, and a
bad sample never blocks the good ones after it. Cases by hand; tests/export/test_export_fuzz.py
drives the same guarantees with hostile programs."""

import numpy as np
import pytest

from emran.export import binding
from emran.network import EMRANConfig

DT = 0.01
LIMIT = 10.0
KINDS = ("none", "tde", "nn", "tde+nn")



def controller(lib, kind, dt=DT, g_norm=12.0):
    settings = binding.smc_settings_struct(2, dt, (0.92, 0.91), 0.95, (0.16, 0.5), 0.5, g_norm,
                                           LIMIT, "paper", kind)
    net = (binding.CNetwork(lib, 6, 2, EMRANConfig.paper(max_neurons=8))
           if kind in ("nn", "tde+nn") else None)
    return binding.CController(lib, settings, net)


G = np.array([[10.0, 0.5], [0.5, 12.0]])


class Loop:
    """The Euler model (25) with an unmodelled acceleration, closed by the C controller; every
    step is checked against the guarantees."""

    def __init__(self, c):
        self.c, self.q, self.qd, self.k = c, np.zeros(2), np.zeros(2), 0
        self.last_good = np.zeros(2)

    def reference(self):
        t = DT * (self.k + np.arange(3))
        return 0.2 * np.sin(0.5 * t)[:, None] * np.array([1.0, -1.0])

    def step(self, q=None, qd=None, q_ref=None, f=None, g=None):
        args = (self.q if q is None else q, self.qd if qd is None else qd,
                self.reference() if q_ref is None else q_ref,
                -self.qd if f is None else f, G if g is None else g)
        before = self.c.state_bytes()
        net_before = self.c.network.arrays() if self.c.network else None
        code, u = self.c.try_step(*args)
        if code == 0:
            assert np.isfinite(u).all() and np.all(np.abs(u) <= LIMIT), u
            for name in ("s", "sigma", "sigma_tilde", "n_meas", "n_hat", "u_eq", "u_n", "chi"):
                assert np.isfinite(self.c.diagnostic(name)).all(), name
            self.last_good = u
        else:
            np.testing.assert_array_equal(u, self.last_good)  # the last good voltage
            assert self.c.state_bytes() == before  # nothing of the controller changed
            if net_before is not None:
                after = self.c.network.arrays()
                assert all(np.array_equal(net_before[k], after[k]) for k in after)
        # the plant moves on with what was applied
        self.q, self.qd = self.q + DT * self.qd, self.qd + DT * (-self.qd + G @ u + 0.3)
        self.k += 1
        return code


@pytest.mark.parametrize("dt", [1e-200, 1e200, 1e-154])
def test_the_c_settings_check_refuses_a_T_the_law_cannot_divide_by(lib, dt):
    """T^2 of (30) would be 0, inf or subnormal (whose reciprocal overflows): before, such a
    controller answered EMRAN_OK with a NaN voltage at its first step."""
    with pytest.raises(ValueError, match=r"\(b'dt'\)"):
        controller(lib, "none", dt=dt)


def test_the_c_settings_check_refuses_a_sector_divisor_that_underflows(lib):
    # T^2 = 1e-300 is a normal double, T^2 (g_M + rho_g) = 1e-310 is not
    with pytest.raises(ValueError, match=r"\(b'g_norm'\)"):
        controller(lib, "none", dt=1e-150, g_norm=1e-10)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("which", ["q", "qd", "q_ref"])
@pytest.mark.parametrize("size", [1e154, 1e200, 1e300, 1.7e308])
def test_a_huge_sample_never_blocks_the_good_ones_after_it(lib, kind, which, size):
    loop = Loop(controller(lib, kind))
    for _ in range(40):
        assert loop.step() == 0
    huge = np.array([size, -size])
    loop.step(**{which: np.vstack([huge] * 3) if which == "q_ref" else huge})
    codes = [loop.step() for _ in range(40)]
    assert codes == [0] * 40  # every later good sample is accepted, finite and within U_M


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("bad", "code"), [
    (dict(q=np.array([np.nan, 0.0])), -11), (dict(qd=np.array([0.0, np.inf])), -12),
    (dict(q_ref=np.full((3, 2), -np.inf)), -13), (dict(f=np.array([np.nan, 0.0])), -15),
    (dict(g=np.full((2, 2), np.nan)), -16), (dict(g=np.ones((2, 2))), -17),
    (dict(q=np.full(2, 1.7e308)), -20),  # (30): u_eq = ... / T^2 overflows
    # alpha s(k) cancels in (30), but sigma~ = sigma / (T^2 (g_M + rho_g)) of (32) overflows,
    # with the history and as a first step ((1 - alpha) s(k))
    (dict(q_ref=np.array([[1e307, 1e307], [0.0, 0.0], [-0.95 * 0.92e307, -0.95 * 0.91e307]])),
     -19)])
def test_a_refused_sample_answers_the_last_good_voltage_and_changes_nothing(lib, kind, bad,
                                                                            code):
    loop = Loop(controller(lib, kind))
    for _ in range(30):
        assert loop.step() == 0
    assert loop.step(**bad) == code  # Loop.step checks the voltage and the unchanged state
    assert loop.step() == 0


def test_error_codes_name_what_overflowed(lib):
    for code, words in ((-19, "sliding surface overflows"), (-20, "u_eq (30) overflows"),
                        (-8, "learner's range")):
        assert words in lib.error(code)


def test_a_non_finite_estimate_falls_back_to_the_standard_law(lib):
    """The learner's estimate overflows (a weight near the largest double): the step runs the
    law with n_hat = 0 and says so, instead of failing after the learner learned."""
    c = controller(lib, "nn")
    arrays = c.network.arrays()
    arrays["counters"][0] = 1
    arrays["bias"][:] = [1.7e308, 1.7e308]
    arrays["weights"] = np.array([[1.7e308, 1.7e308]])
    arrays["centers"], arrays["widths"] = np.zeros((1, 6)), np.array([1e3])
    arrays["P_blocks"] = np.eye(9)[None] * 0.2
    arrays["low_counts"] = np.zeros(1, dtype=np.int64)
    c.network.load_arrays(arrays)
    loop = Loop(c)
    assert loop.step() == 0
    assert c.struct.fault & 2  # EMRAN_FAULT_ESTIMATE
    np.testing.assert_array_equal(c.diagnostic("n_hat"), [0.0, 0.0])


def _finite_state(net):
    return all(np.isfinite(a).all() for a in net.arrays().values())


@pytest.mark.parametrize(("changes", "x", "message"), [
    # x / input_scale = 1e310: a centre of (8) would be inf
    (dict(input_scale=(1e-300, 1.0)), [1e10, 0.0], "beyond the learner's range"),
    # (9) width gamma d = 1e300 x 1e10 overflows
    (dict(overlap=1e300), [1e10, 0.0], "beyond the learner's range"),
    # Platt's LMS step alpha H e overflows
    (dict(update_rule="lms", adaptive=False, learning_rate=1e308, distance_threshold=10.0),
     [0.01, 0.0], "update failed")])
def test_the_learner_refuses_a_step_that_would_keep_a_non_finite_value(lib, changes, x,
                                                                        message):
    net = binding.CNetwork(lib, 2, 1, EMRANConfig.paper(max_neurons=4, **changes))
    net.learn_one(np.zeros(2), np.array([1.0]))  # the first neuron, at the origin
    before = net.arrays()
    with pytest.raises(ValueError, match=message):
        net.learn_one(np.array(x), np.array([50.0]))
    after = net.arrays()
    assert all(np.array_equal(before[k], after[k]) for k in before) and _finite_state(net)
    # and learns on (x within the scaled range: 0.1 / 1e-300 is 1e299 from the origin's neuron,
    # whose squared distance overflows, which the learner refuses too)
    assert net.learn_one(np.array([0.0, 0.1]), np.array([0.5])) >= 0


def test_a_history_that_overflows_the_law_is_dropped_and_the_sample_taken_as_a_first_step(lib):
    """With the last sample's s(k-1), sigma~ of (32) overflows at this one; as a first step
    (s(k-1) := s(k), sigma = (1 - alpha) s) it does not: the step goes on without the history
    and says so."""
    loop = Loop(controller(lib, "tde"))
    for _ in range(30):
        assert loop.step() == 0
    q_ref = np.array([[1e306, 1e306], [0.0, 0.0], [-0.95 * 0.92e306, -0.95 * 0.91e306]])
    assert loop.step(q_ref=q_ref) == 0
    assert loop.c.struct.fault & 4  # EMRAN_FAULT_HISTORY
    np.testing.assert_array_equal(loop.c.diagnostic("n_meas"), [0.0, 0.0])  # n(-1) := 0
    np.testing.assert_allclose(loop.c.diagnostic("sigma"), 0.05 * loop.c.diagnostic("s"))
    # the next sample meets that huge s(k) in its history, and drops it too; then all is as usual
    assert loop.step() == 0 and loop.step() == 0 and loop.c.struct.fault == 0
