"""Sliding mode controller (27)-(32) on the exact Euler model (25), simulated here."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.control import (
    PAPER_RHO_S,
    SlidingModeController,
    TimeDelayEstimator,
    ZeroEstimator,
)
from emran.control.smc import equivalent_control

T = 0.01
LAMBDA = np.diag([0.92, 0.91])
ALPHA = 0.95


class TwoLinkModel:
    """A nominal model in the form qddot = f + g u with a configuration-dependent SPD g."""

    def f(self, q, qd):
        return -np.array([[1.0, 0.2], [0.2, 0.8]]) @ qd - np.array(
            [3.0 * np.cos(q[0]), 1.5 * np.cos(q[0] + q[1])])

    def g(self, q):
        c = np.cos(q[1])
        inertia = np.array([[2.0 + c, 0.5 + 0.5 * c], [0.5 + 0.5 * c, 0.8]])
        return 10.0 * np.linalg.inv(inertia)


class ConstantModel:
    """f = 0 and a constant SPD g: the bounds g_M, g_min are exact."""

    def __init__(self, G):
        self.G = G

    def f(self, q, qd):
        return np.zeros(2)

    def g(self, q):
        return self.G


def euler_step(model, q, qd, u, n):
    """The exact Euler model (25)."""
    return q + T * qd, qd + T * model.f(q, qd) + T * model.g(q) @ u + n


def s_of(q, qd, ref_now, ref_next):
    """(28), written independently of the controller."""
    return (np.eye(2) - LAMBDA) @ q + T * qd - ref_next + LAMBDA @ ref_now


def sine_reference(k):
    t = T * np.arange(k, k + 3)[:, None]
    return np.hstack([0.3 * np.sin(0.5 * t), 0.2 * np.cos(0.7 * t)])


def zeros_ref():
    return np.zeros((3, 2))


def delta_f(q, qd):
    return 0.5 * np.sin(q) + 0.1 * qd


class Oracle:
    """n_hat(k) = n(k) = T Delta f(q(k), qd(k)), read from the simulated plant's state."""

    def __init__(self, plant_state):
        self.plant_state = plant_state

    def predict_one(self, x):
        return T * delta_f(self.plant_state["q"], self.plant_state["qd"])

    def learn_one(self, x, y):
        pass


class Recorder:
    """Records the calls, predicts a small constant so that u_n is not zero inside."""

    def __init__(self):
        self.events = []

    def predict_one(self, x):
        self.events.append(("predict", np.array(x)))
        return np.array([1e-4, -2e-4])

    def learn_one(self, x, y):
        self.events.append(("learn", np.array(x), np.array(y)))


def test_oracle_inside_sector_gives_sigma_zero_and_printed_form_does_not():
    model = TwoLinkModel()
    state = {"q": sine_reference(0)[0].copy(), "qd": np.zeros(2)}
    smc = SlidingModeController(model, T, voltage_limit=1e6, rho_s=1e6, g_norm=15.0,
                                estimator=Oracle(state))
    s_prev = None
    for k in range(300):
        q, qd = state["q"], state["qd"]
        ref = sine_reference(k)
        u = smc.step(q, qd, ref, zeros_ref())
        last = smc.last
        assert last.inside and not last.saturated
        s_k = s_of(q, qd, ref[0], ref[1])
        np.testing.assert_allclose(last.s, s_k, rtol=0, atol=1e-15)
        if s_prev is not None:  # the controller's own sigma(k) of the previous step's law
            np.testing.assert_allclose(last.sigma, 0.0, atol=1e-12)
        n_k = T * delta_f(q, qd)  # Delta g = 0: n does not depend on u
        q_next, qd_next = euler_step(model, q, qd, u, n_k)
        ref_next = sine_reference(k + 1)
        # (29) sigma(k+1) = s(k+1) - alpha s(k), computed here from the plant
        sigma_next = s_of(q_next, qd_next, ref_next[0], ref_next[1]) - ALPHA * s_k
        np.testing.assert_allclose(sigma_next, 0.0, atol=1e-12)
        # the paper's printed -(T^2 g)^-1 n_hat leaves sigma(k+1) = -(1 - T) n(k)
        u_printed = last.u_eq - np.linalg.solve(T**2 * model.g(q), last.n_hat)
        qp, qdp = euler_step(model, q, qd, u_printed, n_k)
        sigma_printed = s_of(qp, qdp, ref_next[0], ref_next[1]) - ALPHA * s_k
        np.testing.assert_allclose(sigma_printed, -(1 - T) * n_k, rtol=1e-6, atol=1e-14)
        assert np.linalg.norm(sigma_printed) > 1e-5
        state["q"], state["qd"] = q_next, qd_next
        s_prev = s_k


class InputOracle:
    """With Delta g != 0, n depends on u: n_hat = (I + Delta g g^-1)^-1 T (Delta f + Delta g u_eq)
    (PAPER-NOTES 1) makes n_hat(k) = n(k) exactly. u_eq is recomputed here from the plant state."""

    def __init__(self, model, dG, plant_state):
        self.model, self.dG, self.plant_state = model, dG, plant_state

    def predict_one(self, x):
        st_ = self.plant_state
        q, qd, ref = st_["q"], st_["qd"], st_["ref"]
        s = s_of(q, qd, ref[0], ref[1])
        g = self.model.g(q)
        u_eq = equivalent_control(q, qd, ref[1], ref[2], s, self.model.f(q, qd), g, LAMBDA,
                                  ALPHA, T)
        lhs = np.eye(2) + self.dG @ np.linalg.inv(g)
        return np.linalg.solve(lhs, T * (delta_f(q, qd) + self.dG @ u_eq))

    def learn_one(self, x, y):
        pass


def test_oracle_with_input_uncertainty_gives_sigma_zero():
    model = TwoLinkModel()
    dG = np.array([[0.8, -0.3], [0.2, 0.5]])
    state = {"q": sine_reference(0)[0].copy(), "qd": np.zeros(2)}
    smc = SlidingModeController(model, T, voltage_limit=1e6, rho_s=1e6, g_norm=15.0,
                                estimator=InputOracle(model, dG, state))
    for k in range(200):
        q, qd = state["q"], state["qd"]
        state["ref"] = ref = sine_reference(k)
        u = smc.step(q, qd, ref, zeros_ref())
        n_k = T * (delta_f(q, qd) + dG @ u)  # (26)
        np.testing.assert_allclose(smc.last.n_hat, n_k, rtol=1e-9, atol=1e-15)
        q_next, qd_next = euler_step(model, q, qd, u, n_k)
        ref_next = sine_reference(k + 1)
        sigma_next = s_of(q_next, qd_next, ref_next[0], ref_next[1]) - ALPHA * s_of(
            q, qd, ref[0], ref[1])
        np.testing.assert_allclose(sigma_next, 0.0, atol=1e-12)
        state["q"], state["qd"] = q_next, qd_next


class Kicker:
    """A bad estimator: every 15th prediction asks for a 15 V kick, which throws the loop out of
    the sector at the next sample (with the assumed bounds holding, nothing else can)."""

    def __init__(self, G, rng):
        self.G, self.rng, self.calls = G, rng, 0

    def predict_one(self, x):
        self.calls += 1
        if self.calls % 15:
            return np.zeros(2)
        v = self.rng.standard_normal(2)
        return T * self.G @ (15.0 * v / np.linalg.norm(v))  # u_n = -(T g)^-1 n_hat: 15 V

    def learn_one(self, x, y):
        pass


@settings(deadline=None, max_examples=15)
@given(seed=st.integers(0, 2**32 - 1), outside=st.sampled_from(["paper", "zero"]))
def test_outside_the_sector_sigma_decreases(seed, outside):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((2, 2))
    G = 10.0 * np.eye(2) + 0.5 * (A + A.T) / 2  # SPD, singular values ~ 9..11
    B = rng.standard_normal((2, 2))
    rho_g = 0.3
    dG = rho_g * B / np.linalg.norm(B, 2)
    rho_f = 2.0
    voltage_limit = 50.0
    g_M = np.linalg.norm(G, 2)
    g_min = np.linalg.svd(G + dG, compute_uv=False).min()
    U_M = np.sqrt(2) * voltage_limit
    rho_s = (rho_f + rho_g * U_M) / g_min  # (32)
    smc = SlidingModeController(ConstantModel(G), T, voltage_limit, rho_s, g_M + rho_g,
                                estimator=Kicker(G, rng), outside=outside)

    def true_delta_f(q, qd):
        unit = np.array([np.sin(q[0] + 3 * qd[1]), np.cos(2 * q[1] - qd[0])]) / 2**0.5
        return 0.99 * rho_f * unit

    q, qd = np.zeros(2), np.zeros(2)
    checked = 0
    previous = None  # (||sigma(k)||, outside at k, saturated at k, ||d(k)||)
    for k in range(200):
        u = smc.step(q, qd, sine_reference(k), zeros_ref())
        last = smc.last
        sigma_norm = np.linalg.norm(last.sigma)
        if previous is not None:
            prev_norm, prev_outside, prev_saturated, prev_d = previous
            if prev_outside and not prev_saturated:
                assert prev_d <= rho_s  # the uncertainty was inside the assumed bounds
                assert sigma_norm < prev_norm
                checked += 1
        d = np.linalg.solve(G + dG, true_delta_f(q, qd) + dG @ last.u_eq)  # (36)
        previous = (sigma_norm, k > 0 and not last.inside, last.saturated, np.linalg.norm(d))
        n_k = T * (true_delta_f(q, qd) + dG @ u)  # (26)
        q, qd = q + T * qd, qd + T * G @ u + n_k
    assert checked >= 10


def closed_loop(smc, n_steps=300, voltage_limit=None):
    """Run ``smc`` on TwoLinkModel with Delta f and a constant Delta g; return states and u."""
    model = TwoLinkModel()
    dG = np.array([[0.8, -0.3], [0.2, 0.5]])
    q, qd = sine_reference(0)[0].copy(), np.zeros(2)
    log = []
    for k in range(n_steps):
        ref = sine_reference(k)
        u = smc.step(q, qd, ref, zeros_ref())
        log.append((q, qd, u, smc.last))
        n_k = T * (delta_f(q, qd) + 3.0 * np.sin(k * T * 2) + dG @ u)
        q, qd = euler_step(model, q, qd, u, n_k)
    return log


def test_zero_estimator_equals_standard_smc_step_for_step():
    kw = dict(voltage_limit=8.0, rho_s=PAPER_RHO_S, g_norm=12.0)
    standard = closed_loop(SlidingModeController(TwoLinkModel(), T, **kw))
    zero = closed_loop(SlidingModeController(TwoLinkModel(), T, estimator=ZeroEstimator(2), **kw))
    inside = [entry[3].inside for entry in standard]
    assert any(inside) and not all(inside)  # both branches of (31) were exercised
    for (*_, u1, last1), (*_, u2, last2) in zip(standard, zero, strict=True):
        np.testing.assert_array_equal(u1, u2)
        for field in last1._fields:
            np.testing.assert_array_equal(getattr(last1, field), getattr(last2, field))


def test_estimator_is_trained_one_step_late_with_the_applied_voltage():
    recorder = Recorder()
    smc = SlidingModeController(TwoLinkModel(), T, voltage_limit=1.0, rho_s=5.0, g_norm=12.0,
                                estimator=recorder)
    log = closed_loop(smc, n_steps=120)
    assert any(entry[3].saturated for entry in log)  # n(k-1) must use the clipped u(k-1)
    kinds = [event[0] for event in recorder.events]
    assert kinds == ["predict"] + ["learn", "predict"] * (len(log) - 1)
    predicts = [event[1] for event in recorder.events if event[0] == "predict"]
    learns = [event[1:] for event in recorder.events if event[0] == "learn"]
    model = TwoLinkModel()
    for k, (q, qd, _, last) in enumerate(log):
        u_n_prev = np.zeros(2) if k == 0 else log[k - 1][3].u_n
        n_prev = np.zeros(2) if k == 0 else learns[k - 1][1]
        np.testing.assert_array_equal(predicts[k], np.concatenate([q, u_n_prev, n_prev]))  # (33)
        if k == 0:
            continue
        q0, qd0, u0, _ = log[k - 1]
        n_expected = qd - qd0 - T * model.f(q0, qd0) - T * model.g(q0) @ u0  # (25), u saturated
        x, y = learns[k - 1]
        np.testing.assert_array_equal(x, predicts[k - 1])
        np.testing.assert_allclose(y, n_expected, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(last.n, y)


def test_time_delay_estimator_uses_last_measured_uncertainty():
    smc = SlidingModeController(TwoLinkModel(), T, voltage_limit=8.0, rho_s=5.0, g_norm=12.0,
                                estimator=TimeDelayEstimator(2))
    log = closed_loop(smc, n_steps=50)
    for _, _, _, last in log:
        np.testing.assert_array_equal(last.n_hat, last.n)


@settings(deadline=None, max_examples=40)
@given(seed=st.integers(0, 2**32 - 1))
def test_saturation_is_respected(seed):
    rng = np.random.default_rng(seed)
    limit = np.array([2.0, 5.0])
    smc = SlidingModeController(TwoLinkModel(), T, voltage_limit=limit, rho_s=0.05, g_norm=12.0,
                                estimator=TimeDelayEstimator(2))
    for _ in range(5):
        q_ref = rng.uniform(-1, 1, (3, 2))
        u = smc.step(rng.uniform(-1, 1, 2), rng.uniform(-3, 3, 2), q_ref, zeros_ref())
        assert np.all(np.abs(u) <= limit)
        np.testing.assert_array_equal(u, np.clip(smc.last.u_eq + smc.last.u_n, -limit, limit))


def test_outside_rules():
    G = 10.0 * np.eye(2)
    kw = dict(voltage_limit=1e3, rho_s=0.1, g_norm=11.0, theta=(0.2, 0.4))
    ref = np.array([[0.0, 0.0], [0.05, -0.05], [0.05, -0.05]])
    paper = SlidingModeController(ConstantModel(G), T, **kw)
    zero = SlidingModeController(ConstantModel(G), T, outside="zero", **kw)
    paper.step(np.zeros(2), np.zeros(2), ref, zeros_ref())
    zero.step(np.zeros(2), np.zeros(2), ref, zeros_ref())
    assert not paper.last.inside
    excess = paper.last.sigma_tilde_norm - 0.1
    np.testing.assert_allclose(paper.last.u_n, np.array([0.2, 0.4]) * excess / np.sqrt(2))
    np.testing.assert_array_equal(zero.last.u_n, 0.0)
    np.testing.assert_array_equal(zero.last.u_eq, paper.last.u_eq)


def test_first_step_conventions_and_reset():
    smc = SlidingModeController(TwoLinkModel(), T, voltage_limit=10.0, rho_s=5.0, g_norm=12.0)
    ref = sine_reference(3)
    q, qd = np.array([0.1, 0.2]), np.array([0.3, -0.1])
    u = smc.step(q, qd, ref, zeros_ref())
    first = smc.last
    np.testing.assert_allclose(first.sigma, (1 - ALPHA) * first.s)  # s(-1) := s(0)
    np.testing.assert_array_equal(first.n, 0.0)
    np.testing.assert_array_equal(first.chi, np.concatenate([q, np.zeros(4)]))
    np.testing.assert_allclose(first.sigma_tilde, first.sigma / (T**2 * 12.0))
    smc.step(q + 0.01, qd, sine_reference(4), zeros_ref())
    smc.reset()
    assert smc.last is None
    np.testing.assert_array_equal(smc.step(q, qd, ref, zeros_ref()), u)


def test_from_bounds_uses_the_bounds_and_accepts_overrides():
    bounds = SimpleNamespace(g_min=9.0, g_M=11.0, rho_f=1.0, rho_g=0.5, rho_s=0.7,
                             voltage_limit=12.0)
    smc = SlidingModeController.from_bounds(TwoLinkModel(), bounds, T)
    assert (smc.rho_s, smc.g_norm) == (0.7, 11.5)
    np.testing.assert_array_equal(smc.voltage_limit, [12.0, 12.0])
    paper = SlidingModeController.from_bounds(TwoLinkModel(), bounds, T, rho_s=PAPER_RHO_S)
    assert paper.rho_s == PAPER_RHO_S
    with pytest.raises(ValueError, match="rho_g"):
        SlidingModeController.from_bounds(TwoLinkModel(), SimpleNamespace(rho_s=1, g_M=1), T)


GOOD = dict(dt=T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)


@pytest.mark.parametrize("name, value", [
    ("dt", 0.0), ("dt", -0.01), ("dt", np.nan),
    ("voltage_limit", 0.0), ("voltage_limit", (1.0, 2.0, 3.0)),
    ("rho_s", -1.0), ("g_norm", np.inf),
    ("lambda_", (0.92, 1.0)), ("lambda_", [[0.5, 2.0], [-2.0, 0.5]]), ("lambda_", "a"),
    ("alpha", 0.0), ("alpha", 1.0), ("alpha", 1.5), ("alpha", -1.0),
    ("theta", (0.0, 0.5)), ("theta", (0.5, 1.0)), ("theta", (0.1, 0.2, 0.3)),
    ("outside", "sign"), ("estimator", object()),
])
def test_bad_arguments_raise_naming_them(name, value):
    with pytest.raises(ValueError, match=name):
        SlidingModeController(TwoLinkModel(), **{**GOOD, name: value})


def test_bad_model_raises():
    with pytest.raises(ValueError, match="model"):
        SlidingModeController(object(), **GOOD)


@pytest.mark.parametrize("name, args", [
    ("q_ref", (np.array([np.nan, 0.0]), np.zeros(2), np.full((3, 2), np.inf), np.zeros((3, 2)))),
    ("q", (np.zeros(3), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))),
    ("qd", (np.zeros(2), "fast", np.zeros((3, 2)), np.zeros((3, 2)))),
    ("q_ref", (np.zeros(2), np.zeros(2), np.zeros((2, 2)), np.zeros((3, 2)))),
    ("qd_ref", (np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.full((3, 2), np.nan))),
])
def test_bad_step_input_raises_and_leaves_state_unchanged(name, args):
    smc = SlidingModeController(TwoLinkModel(), **GOOD)
    fresh = SlidingModeController(TwoLinkModel(), **GOOD)
    q, qd, ref = np.array([0.1, 0.2]), np.array([0.3, -0.1]), sine_reference(0)
    smc.step(q, qd, ref, zeros_ref())
    fresh.step(q, qd, ref, zeros_ref())
    before = smc.last
    with pytest.raises(ValueError, match=name):
        smc.step(*args)
    assert smc.last is before
    np.testing.assert_array_equal(smc.step(q, qd, sine_reference(1), zeros_ref()),
                                  fresh.step(q, qd, sine_reference(1), zeros_ref()))


def test_a_non_finite_estimate_gives_the_law_without_estimate_and_a_flag():
    class Broken:
        def predict_one(self, x):
            return np.array([np.nan, 0.0])

        def learn_one(self, x, y):
            pass

    smc = SlidingModeController(TwoLinkModel(), estimator=Broken(), **GOOD)
    plain = SlidingModeController(TwoLinkModel(), **GOOD)
    args = (np.array([0.01, -0.02]), np.zeros(2), sine_reference(0), zeros_ref())
    np.testing.assert_array_equal(smc.step(*args), plain.step(*args))
    assert smc.last.fault == "estimate" and plain.last.fault == ""
    np.testing.assert_array_equal(smc.last.n_hat, [0.0, 0.0])


def test_a_step_with_a_bad_estimate_learns_its_pair_once_and_goes_on():
    """The estimator's output is checked after it has learned (chi(k-1), n(k-1)); the step
    falls back to n_hat = 0, and the loop continues like one whose estimator said 0."""

    class Counting:
        def __init__(self):
            self.learned, self.fail = [], False

        def predict_one(self, x):
            return np.array([np.nan, 0.0]) if self.fail else np.zeros(2)

        def learn_one(self, x, y):
            self.learned.append((x.copy(), y.copy()))

    flaky, steady = Counting(), Counting()
    smc = SlidingModeController(TwoLinkModel(), estimator=flaky, **GOOD)
    twin = SlidingModeController(TwoLinkModel(), estimator=steady, **GOOD)
    states = [(np.full(2, 0.01 * k), np.full(2, 0.1 * k)) for k in range(3)]
    for k, (q, qd) in enumerate(states):
        flaky.fail = k == 1
        np.testing.assert_array_equal(smc.step(q, qd, sine_reference(k), zeros_ref()),
                                      twin.step(q, qd, sine_reference(k), zeros_ref()))
        assert smc.last.fault == ("estimate" if k == 1 else "")
    assert len(flaky.learned) == len(steady.learned) == 2
    for (x1, y1), (x2, y2) in zip(flaky.learned, steady.learned, strict=True):
        np.testing.assert_array_equal(x1, x2)
        np.testing.assert_array_equal(y1, y2)


class FixedEstimate:
    def __init__(self, n_hat):
        self.n_hat = np.array(n_hat, dtype=float)

    def predict_one(self, x):
        return self.n_hat.copy()

    def learn_one(self, x, y):
        pass


@pytest.mark.parametrize("ratio", [0.3, 0.75, 0.99, 1.01, 1.25, 3.0])
def test_the_sector_test_and_both_branches_of_31_by_hand(ratio):
    """||sigma~|| = ratio rho_s at a first step: inside (ratio <= 1) u_n = -(T g)^-1 n_hat,
    outside u_n = Theta (||sigma~|| - rho_s) / sqrt(n), worked out by hand from (28)-(32)."""
    g, rho_s, g_norm, theta = 10.0, 0.5, 12.0, np.array([0.1624, 0.5019])
    n_hat = np.array([0.003, -0.002])
    smc = SlidingModeController(ConstantModel(g * np.eye(2)), T, voltage_limit=1e9, rho_s=rho_s,
                                g_norm=g_norm, theta=theta, estimator=FixedEstimate(n_hat))
    # at rest, reference at 0: s = (I - Lambda) q, sigma = (1 - alpha) s (first step)
    per_unit = (1 - ALPHA) * (1 - np.diag(LAMBDA)) / (T * T * g_norm)
    c = ratio * rho_s / np.linalg.norm(per_unit)
    smc.step(np.full(2, c), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    np.testing.assert_allclose(smc.last.sigma_tilde_norm, ratio * rho_s, rtol=1e-12)
    assert smc.last.inside == (ratio <= 1.0)
    if ratio <= 1.0:
        expected = -n_hat / (T * g)
    else:
        expected = theta * (ratio * rho_s - rho_s) / np.sqrt(2.0)
    np.testing.assert_allclose(smc.last.u_n, expected, rtol=1e-10)
    np.testing.assert_allclose(smc.last.u, smc.last.u_eq + expected, rtol=1e-10)


def test_the_pure_law_functions_by_hand():
    """Each formula of (25), (28)-(32) on numbers worked out by hand (diagonal Lambda and g)."""
    from emran.control import smc as S

    lam = np.diag([0.5, 0.25])
    q, qd = np.array([0.2, -0.4]), np.array([1.0, 2.0])
    ref_now, ref_next = np.array([0.1, 0.2]), np.array([0.3, -0.1])
    # (28) s = (I - L) q + T qd - q_d(k+1) + L q_d(k) = (0.1 + 0.01 - 0.3 + 0.05,
    #                                                   -0.3 + 0.02 + 0.1 + 0.05)
    np.testing.assert_allclose(S.sliding_variable(q, qd, ref_now, ref_next, lam, T),
                               [-0.14, -0.13], atol=1e-15)
    # (29) sigma = s - alpha s_prev
    np.testing.assert_allclose(S.sliding_surface(np.array([1.0, 2.0]), np.array([0.5, -1.0]),
                                                 0.8), [0.6, 2.8])
    # (32) sigma~ = sigma / (T^2 g_norm)
    np.testing.assert_allclose(S.normalised_surface(np.array([2e-4, -4e-4]), T, 4.0),
                               [0.5, -1.0])
    assert S.in_sector(0.5, 0.5) and S.in_sector(0.49, 0.5) and not S.in_sector(0.51, 0.5)
    g = np.diag([10.0, 20.0])
    # (31) inside, corrected: u_n = -(T g)^-1 n_hat
    np.testing.assert_allclose(S.cancelling_term(np.array([0.003, -0.002]), g, T),
                               [-0.003 / 0.1, 0.002 / 0.2])
    # (31) outside: Theta (||sigma~|| - rho_s) / sqrt(n)
    np.testing.assert_allclose(S.reaching_term(1.5, 0.5, np.array([0.2, 0.4])),
                               np.array([0.2, 0.4]) / np.sqrt(2.0))
    # (25) n(k-1) = qd(k) - qd(k-1) - T f(k-1) - T g(k-1) u(k-1)
    np.testing.assert_allclose(
        S.measured_uncertainty(np.array([1.0, 1.0]), np.array([0.5, 2.0]), np.array([3.0, -1.0]),
                               g, np.array([0.1, 0.2]), T),
        [1.0 - 0.5 - 0.03 - 0.01, 1.0 - 2.0 + 0.01 - 0.04])
    # (30) T^2 g u_eq = -(I - L) q - T (2I - L) qd - T^2 f - L q_d(k+1) + q_d(k+2) + alpha s
    f, ref_after, s = np.array([1.0, -2.0]), np.array([0.4, 0.0]), np.array([0.01, 0.02])
    rhs = (-(np.eye(2) - lam) @ q - T * (2 * np.eye(2) - lam) @ qd - T * T * f - lam @ ref_next
           + ref_after + 0.9 * s)
    np.testing.assert_allclose(S.equivalent_control(q, qd, ref_next, ref_after, s, f, g, lam,
                                                    0.9, T), rhs / (T * T) / np.diag(g))
