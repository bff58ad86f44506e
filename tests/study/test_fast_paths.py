"""The compiled hot path of the closed loop against the pure functions it re-states."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.control import PIDController, SlidingModeController, TimeDelayEstimator
from emran.control import pid as P
from emran.control import smc as S
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.robots import dynamics as D
from emran.robots.analytic import integrate
from emran.robots.sensors import NOISE_BLOCK, SensorModel, quantize
from emran.sim import simulate
from emran.trajectory import generate

PRESETS = [
    ArmParameters.ericc_like(),
    ArmParameters.siciliano(),
    ArmParameters.siciliano().replace(rotor_coupling=True),
]
T = 0.01


# --- the nominal model: f_and_g against drift and input_matrix -----------------------------


@pytest.mark.parametrize("params", PRESETS)
@settings(deadline=None, max_examples=60)
@given(q=st.tuples(*[st.floats(-7.0, 7.0)] * 2), qd=st.tuples(*[st.floats(-10.0, 10.0)] * 2))
def test_f_and_g_equal_the_broadcasting_functions(params, q, qd):
    model = NominalModel(params)
    q, qd = np.array(q), np.array(qd)
    f, g = model.f_and_g(q, qd)
    f_ref, g_ref = D.drift(model.theta, q, qd), D.input_matrix(model.theta, q)
    np.testing.assert_allclose(f, f_ref, rtol=1e-12, atol=1e-12 * np.abs(f_ref).max())
    np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-12 * np.abs(g_ref).max())


def test_f_and_g_validates_and_returns_new_arrays():
    model = NominalModel(ArmParameters.ericc_like())
    f1, g1 = model.f_and_g([0.1, 0.2], [0.0, 0.0])
    f2, g2 = model.f_and_g([0.1, 0.2], [0.0, 0.0])
    assert f1 is not f2 and g1 is not g2
    for name, args in [("q", ([np.nan, 0.0], [0.0, 0.0])), ("qd", ([0.0, 0.0], [0.0, np.inf])),
                       ("q", (np.zeros(3), np.zeros(2))), ("q", (np.zeros((1, 2)), np.zeros(2)))]:
        with pytest.raises(ValueError, match=name):
            model.f_and_g(*args)


# --- the sliding mode law: the compiled step against the pure functions --------------------


def lambda_matrix(rng, n, full):
    if not full:
        return np.diag(rng.uniform(0.5, 0.95, n))
    m = rng.normal(size=(n, n))
    return 0.9 * m / np.abs(np.linalg.eigvals(m)).max()


class RandomModel:
    """A model with a configuration-dependent, well-conditioned g of any size."""

    def __init__(self, n, seed):
        rng = np.random.default_rng(seed)
        self.a = rng.normal(size=(n, n))
        self.g0 = 10.0 * np.eye(n) + rng.normal(size=(n, n))

    def f(self, q, qd):
        return -self.a @ qd + np.sin(q)

    def g(self, q):
        return self.g0 + 0.5 * np.diag(np.cos(q))


class NoisyEstimator:
    """Predicts random values of the size of n (both branches of (31) see a nonzero n_hat)."""

    def __init__(self, n, seed):
        self.rng = np.random.default_rng(seed)
        self.n = n

    def predict_one(self, x):
        return 1e-3 * self.rng.normal(size=self.n)

    def learn_one(self, x, y):
        pass


def pure_steps(model, smc, states, refs, estimates):
    """The law composed from the pure functions of ``smc``, with ``estimates`` as n_hat(k)."""
    n = smc.n_joints
    prev, s_prev, u_n_prev, steps = None, None, np.zeros(n), []
    for (q, qd), q_ref, n_hat in zip(states, refs, estimates, strict=True):
        f, g = model.f(q, qd), model.g(q)
        s = S.sliding_variable(q, qd, q_ref[0], q_ref[1], smc.Lambda, T)
        sigma = S.sliding_surface(s, s if s_prev is None else s_prev, smc.alpha)
        sigma_tilde = S.normalised_surface(sigma, T, smc.g_norm)
        norm = float(np.linalg.norm(sigma_tilde))
        n_meas = np.zeros(n) if prev is None else S.measured_uncertainty(qd, *prev, T)
        u_eq = S.equivalent_control(q, qd, q_ref[1], q_ref[2], s, f, g, smc.Lambda, smc.alpha, T)
        if norm <= smc.rho_s:
            u_n = S.cancelling_term(n_hat, g, T)
        elif smc.outside == "paper":
            u_n = S.reaching_term(norm, smc.rho_s, smc.theta)
        else:
            u_n = np.zeros(n)
        u = np.clip(u_eq + u_n, -smc.voltage_limit, smc.voltage_limit)
        steps.append(dict(s=s, sigma=sigma, sigma_tilde=sigma_tilde, sigma_tilde_norm=norm,
                          u_eq=u_eq, u_n=u_n, u=u, n=n_meas,
                          chi=np.concatenate([q, u_n_prev, n_meas])))
        prev, s_prev, u_n_prev = (qd, f, g, u), s, u_n
    return steps


@settings(deadline=None, max_examples=30)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([1, 2, 3]), full=st.booleans(),
       outside=st.sampled_from(["paper", "zero"]))
def test_compiled_law_equals_the_pure_functions(seed, n, full, outside):
    rng = np.random.default_rng(seed)
    model = RandomModel(n, seed)
    smc = SlidingModeController(model, T, voltage_limit=rng.uniform(0.5, 5.0, n),
                                rho_s=float(rng.uniform(0.05, 2.0)), g_norm=12.0,
                                lambda_=lambda_matrix(rng, n, full) if n > 1 else (0.9,),
                                theta=rng.uniform(0.1, 0.9, n),
                                estimator=NoisyEstimator(n, seed), outside=outside)
    states = [(rng.uniform(-1, 1, n), rng.uniform(-2, 2, n)) for _ in range(12)]
    refs = [rng.uniform(-1, 1, (3, n)) for _ in range(12)]
    log = []
    for (q, qd), q_ref in zip(states, refs, strict=True):
        u = smc.step(q, qd, q_ref, np.zeros((3, n)))
        np.testing.assert_array_equal(u, smc.last.u)
        log.append(smc.last)
    expected = pure_steps(model, smc, states, refs, [last.n_hat for last in log])
    for last, ref in zip(log, expected, strict=True):
        assert last.inside == (ref["sigma_tilde_norm"] <= smc.rho_s)
        assert last.saturated == bool(np.any(last.u != last.u_eq + last.u_n))
        for name, value in ref.items():
            scale = max(1.0, float(np.max(np.abs(value))))
            np.testing.assert_allclose(getattr(last, name), value, rtol=1e-11,
                                       atol=1e-11 * scale, err_msg=name)


class FastModel:
    """f and g through ``f_and_g`` only: ``f`` and ``g`` must not be called."""

    def __init__(self, model):
        self.model = model
        self.calls = 0

    def f(self, q, qd):
        raise AssertionError("f called although f_and_g exists")

    g = f

    def f_and_g(self, q, qd):
        self.calls += 1
        return self.model.f(q, qd), self.model.g(q)


def test_controller_prefers_f_and_g_with_the_same_result():
    slow_model = RandomModel(2, 0)
    fast_model = FastModel(slow_model)
    kw = dict(voltage_limit=5.0, rho_s=0.5, g_norm=12.0, estimator=TimeDelayEstimator(2))
    slow, fast = SlidingModeController(slow_model, T, **kw), SlidingModeController(fast_model, T,
                                                                                   **kw)
    rng = np.random.default_rng(1)
    for _ in range(5):
        args = (rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, (3, 2)),
                np.zeros((3, 2)))
        np.testing.assert_array_equal(slow.step(*args), fast.step(*args))
    assert fast_model.calls == 5


def test_nominal_model_through_f_and_g_equals_f_and_g_separately():
    class Separate:
        def __init__(self, model):
            self.f, self.g = model.f, model.g

    model = NominalModel(ArmParameters.ericc_like())
    kw = dict(voltage_limit=10.0, rho_s=0.5, g_norm=12.0, estimator=TimeDelayEstimator(2))
    fast, slow = SlidingModeController(model, T, **kw), SlidingModeController(Separate(model), T,
                                                                              **kw)
    rng = np.random.default_rng(2)
    for _ in range(5):
        args = (rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, (3, 2)),
                np.zeros((3, 2)))
        np.testing.assert_allclose(fast.step(*args), slow.step(*args), rtol=1e-10, atol=1e-12)


def test_singular_g_holds_the_last_voltage_and_recovers():
    class Model:
        singular = False

        def f(self, q, qd):
            return np.zeros(2)

        def g(self, q):
            return np.ones((2, 2)) if self.singular else 10.0 * np.eye(2)

    model = Model()
    smc = SlidingModeController(model, T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)
    ref = np.zeros((3, 2))
    smc.step(np.zeros(2), np.zeros(2), ref, ref)
    held = smc.step(np.full(2, 0.05), np.zeros(2), ref, ref)
    model.singular = True
    np.testing.assert_array_equal(smc.step(np.full(2, 0.1), np.zeros(2), ref, ref), held)
    assert smc.last.fault == "model"
    model.singular = False
    fresh = SlidingModeController(model, T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)
    # the history was interrupted: the next good sample starts as a first step
    np.testing.assert_array_equal(smc.step(np.full(2, 0.1), np.zeros(2), ref, ref),
                                  fresh.step(np.full(2, 0.1), np.zeros(2), ref, ref))
    assert smc.last.fault == ""


def test_non_finite_model_output_is_a_model_fault_with_zero_voltage_at_start():
    class Model:
        def f(self, q, qd):
            return np.array([np.nan, 0.0])

        def g(self, q):
            return np.eye(2)

    smc = SlidingModeController(Model(), T, voltage_limit=10.0, rho_s=1.0, g_norm=12.0)
    u = smc.step(np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    np.testing.assert_array_equal(u, [0.0, 0.0])
    assert smc.last.fault == "model"


def test_diagnostics_of_each_step_are_independent_arrays():
    model = NominalModel(ArmParameters.ericc_like())
    smc = SlidingModeController(model, T, voltage_limit=10.0, rho_s=0.5, g_norm=12.0)
    ref = np.zeros((3, 2))
    u = smc.step(np.zeros(2), np.zeros(2), ref, ref)
    first = smc.last
    kept = {name: np.array(getattr(first, name)) for name in first._fields}
    u[:] = 99.0  # the returned voltage is not the recorded one
    smc.step(np.full(2, 0.2), np.full(2, 0.1), ref + 0.1, ref)
    for name, value in kept.items():
        np.testing.assert_array_equal(getattr(first, name), value, err_msg=name)


@settings(deadline=None, max_examples=30)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([1, 2, 3]),
       anti_windup=st.sampled_from(["conditional", "none"]), scalar_gains=st.booleans())
def test_compiled_pid_equals_the_pure_functions(seed, n, anti_windup, scalar_gains):
    rng = np.random.default_rng(seed)
    size = 1 if scalar_gains else n
    kp, ki, kd = rng.uniform(0.0, 40.0, size), rng.uniform(0.0, 20.0, size), rng.uniform(0, 2, size)
    limit = rng.uniform(0.5, 10.0, size)
    tau = float(rng.choice([0.0, 0.02]))
    pid = PIDController(kp, ki, kd, T, limit, derivative_filter=tau, anti_windup=anti_windup)
    integral, rate_f = np.zeros(n), None
    for _ in range(15):
        q, qd = rng.uniform(-1, 1, n), rng.uniform(-2, 2, n)
        q_ref, qd_ref = rng.uniform(-1, 1, (3, n)), rng.uniform(-2, 2, (3, n))
        u = pid.step(q, qd, q_ref, qd_ref)
        error, rate = q_ref[0] - q, qd_ref[0] - qd
        if rate_f is not None:
            rate = P.filtered_rate(rate, rate_f, tau / (tau + T))
        new_integral = integral + T * error
        u_raw = P.pid_output(error, new_integral, rate, kp, ki, kd)
        if anti_windup == "conditional":
            hold = (np.abs(u_raw) > limit) & (error * u_raw > 0.0)
            new_integral = np.where(hold, integral, new_integral)
            u_raw = P.pid_output(error, new_integral, rate, kp, ki, kd)
        integral, rate_f = new_integral, rate
        np.testing.assert_allclose(pid.last.error_rate, rate, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(pid.last.integral, integral, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(pid.last.u_unsaturated, u_raw, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(u, np.clip(u_raw, -limit, limit), rtol=1e-12, atol=1e-12)
        assert pid.last.saturated == bool(np.any(np.abs(u_raw) > limit))


# --- the plant: in-place RK4, saturation, payload switch, sensors --------------------------


def test_plant_step_equals_the_copying_integrator():
    params, unc = ArmParameters.ericc_like(), Uncertainty.realistic()
    unc = unc.replace(payload_mass=1.0, payload_time=0.05, position_noise=0.0,
                      velocity_noise=0.0, position_resolution=0.0, velocity_resolution=0.0,
                      disturbance_amplitude=((0.5, 0.2),), disturbance_frequency=(1.0,),
                      disturbance_phase=((0.0, 1.0),))
    plant = AnalyticPlant(params, unc, seed=0)
    plant.reset([0.1, -0.3])
    x = plant._x.copy()
    rng = np.random.default_rng(0)
    for k in range(12):
        u = rng.uniform(-15.0, 15.0, 2)
        theta = plant._theta_payload if k * T >= 0.05 - 1e-9 * T else plant._theta_free
        # the plant's amplifier multiplies the saturated command before the motor equations
        applied = plant._gain * np.clip(u, -params.voltage_limit, params.voltage_limit)
        x = integrate(theta, x, applied, k * T,
                      T / plant.substeps, plant.substeps, plant._amp, plant._omega,
                      plant._phase, plant._coulomb, plant._stribeck, plant.smoothing,
                      plant._inductance,
                      plant._locked)
        m = plant.step(u)
        np.testing.assert_array_equal(m.q, x[:2])
        np.testing.assert_array_equal(m.qd, x[2:4])
        np.testing.assert_array_equal(plant.applied_voltage,
                                      np.clip(u, -params.voltage_limit, params.voltage_limit))


@pytest.mark.parametrize("dt, payload_time", [(0.01, 0.3), (0.01, 0.0), (0.003, 0.1),
                                              (0.01, 0.305), (0.007, 0.7)])
def test_payload_switch_is_the_first_sample_at_its_time(dt, payload_time):
    unc = Uncertainty(payload_mass=1.0, payload_time=payload_time)
    plant = AnalyticPlant(ArmParameters.ericc_like(), unc, dt=dt, substeps=1)
    plant.reset([0.0, 0.0])
    for k in range(120):
        assert plant.payload_on == (k * dt >= payload_time - 1e-9 * dt), k
        plant.step([0.0, 0.0])


@pytest.mark.parametrize("u", [[np.nan, 0.0], [0.0, np.inf], [0.0, 0.0, 0.0], "ab", [[1.0, 2.0]]])
def test_bad_voltage_raises_and_leaves_the_plant_unchanged(u):
    plant = AnalyticPlant(ArmParameters.ericc_like(), seed=0)
    plant.reset([0.1, 0.2])
    plant.step([1.0, 1.0])
    state, time = plant.state, plant.time
    with pytest.raises(ValueError, match="u"):
        plant.step(u)
    np.testing.assert_array_equal(plant.state[0], state[0])
    assert plant.time == time


@pytest.mark.parametrize("noise", [(1e-3, 2e-2), (0.0, 2e-2), (1e-3, 0.0), (0.0, 0.0)])
def test_sensor_stream_is_one_draw_per_noisy_channel(noise):
    unc = Uncertainty(position_noise=noise[0], velocity_noise=(noise[1], 0.5 * noise[1]),
                      position_resolution=(1e-3, 0.0), velocity_resolution=2e-3)
    sensors = SensorModel(unc, np.random.default_rng(7))
    rng = np.random.default_rng(7)
    q, qd = np.array([0.1234, -0.5]), np.array([0.3, 1.7])
    for _ in range(NOISE_BLOCK + 10):
        m = sensors.read(q, qd)
        expected = []
        for x, std, step in ((q, unc.position_noise, unc.position_resolution),
                             (qd, unc.velocity_noise, unc.velocity_resolution)):
            y = x.copy()
            if np.any(np.array(std) > 0.0):
                y += np.array(std) * rng.standard_normal(2)
            expected.append(quantize(y, np.array(step)))
        np.testing.assert_array_equal(m.q, expected[0])
        np.testing.assert_array_equal(m.qd, expected[1])


# --- the simulation: the windows it passes are the reference's -----------------------------


def test_simulation_passes_the_reference_windows():
    ref = generate(np.tile([[0.3, -0.2]], (30, 1)), T, 0.5, 2.0, initial_position=[0.0, 0.0])

    class Recorder:
        def __init__(self):
            self.windows = []

        def reset(self):
            self.windows.clear()

        def step(self, q, qd, q_ref, qd_ref):
            self.windows.append((np.array(q_ref), np.array(qd_ref)))
            return np.zeros(2)

    controller = Recorder()
    result = simulate(AnalyticPlant(ArmParameters.ericc_like(), seed=0), controller, ref)
    assert len(controller.windows) == ref.n_samples
    for k, (q_rows, qd_rows) in enumerate(controller.windows):
        expected = ref.window(k)
        np.testing.assert_array_equal(q_rows, expected[0])
        np.testing.assert_array_equal(qd_rows, expected[1])
    assert np.isnan(result.sigma_tilde).all()
    assert math.isclose(result.dt, T)
