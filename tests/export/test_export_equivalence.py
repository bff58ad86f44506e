"""The C library against the Python it ports: learner state after long streams, controller
voltages on a closed loop. Both run the same data; differences are rounding at most."""


import numpy as np
import pytest

from emran.control import GuardedEstimator, SlidingModeController, TimeDelayEstimator
from emran.control.estimators import DelayResidualEstimator
from emran.export import binding
from emran.export.learner_file import read_learner
from emran.network import EMRAN, EMRANConfig
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.sim import simulate
from emran.study.controllers import network_config
from emran.study.scenarios import sector_bounds
from emran.trajectory import paper_reference

RTOL = 1e-12
DT = 0.01



def drifting_stream(n_samples, seed):
    """A 4-input, 2-output stream whose inputs wander (old neurons fall silent and are pruned,
    new regions grow neurons) with a little label noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples)
    drift = np.c_[np.sin(2e-4 * t), np.cos(3e-4 * t), np.sin(5e-5 * t + 1.0), np.cos(1e-4 * t)]
    X = 1.5 * drift + 0.3 * rng.standard_normal((n_samples, 4))
    Y = np.c_[np.sin(X[:, 0] + X[:, 1]) * X[:, 2], np.cos(X[:, 3]) - 0.5 * X[:, 0]]
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def relative_difference(py_arrays, c_arrays):
    worst = 0.0
    for key, a in py_arrays.items():
        b = c_arrays[key]
        assert a.shape == b.shape, key
        if a.size:
            scale = max(float(np.max(np.abs(a))), 1e-300)
            worst = max(worst, float(np.max(np.abs(a.astype(float) - b.astype(float)))) / scale)
    return worst


# 10^5 steps for the winner update (a few seconds); the full update costs O((n + C b)^2) a step
# in both languages (tens of microseconds at C = 12 neurons in Python), so 10^4 steps keep the
# test under ten seconds while growth and pruning still happen many times.
@pytest.mark.parametrize(("winner", "adaptive", "steps"), [
    (True, True, 100_000), (True, False, 100_000), (False, True, 10_000), (False, False, 10_000)])
def test_learner_state_matches_python(lib, tmp_path, winner, adaptive, steps):
    cfg = EMRANConfig.paper(winner_only=winner, adaptive=adaptive, max_neurons=12,
                            distance_threshold=0.5, prune_threshold=2e-2, prune_window=50,
                            input_scale=(1.0, 2.0, 1.0, 0.5))
    X, Y = drifting_stream(steps, seed=11)
    py, c = EMRAN(4, 2, cfg, seed=0), binding.CNetwork(lib, 4, 2, cfg)
    grown = pruned = 0
    for x, y in zip(X, Y, strict=True):
        step = py.learn_one(x, y)
        code = c.learn_one(x, y)
        assert code == int(step.grew) + 4 * step.pruned
        grown, pruned = grown + step.grew, pruned + step.pruned
    assert grown > 12 and pruned > 0  # the stream exercised growth, the cap and pruning
    py.save(tmp_path / "py.npz")
    _, _, py_arrays = read_learner(tmp_path / "py.npz")
    assert relative_difference(py_arrays, c.arrays()) <= RTOL
    x = X[-1] + 0.1
    np.testing.assert_allclose(c.predict_one(x), py.predict_one(x), rtol=RTOL, atol=0)


@pytest.mark.parametrize("config", [
    EMRANConfig.online(), EMRANConfig.trajectory(),
    EMRANConfig.paper(joint_output_weights=True, linear_tail=True, prune_window=50,
                      prune_threshold=2e-2, distance_threshold=0.5),
    EMRANConfig.paper(linear_tail=True, tail_per_output=True, noise_estimator="vb",
                      process_noise_ratio=1e-2, gate_probability=0.99),
], ids=["online", "trajectory", "joint-tail", "per-output-vb"])
def test_a_learner_of_each_later_format_exports_and_continues_as_the_python(lib, tmp_path,
                                                                              config):
    """Formats 3-5 (the tail, the statistics, the joint block, the q ceiling, the per-output
    tail): the file's state loads into the exported C, which then learns as the Python."""
    X, Y = drifting_stream(6000, seed=12)
    py = EMRAN(4, 2, config.replace(max_neurons=24)).partial_fit(X[:3000], Y[:3000])
    py.save(tmp_path / "py.npz")
    meta, cfg, arrays = read_learner(tmp_path / "py.npz")
    assert int(np.load(tmp_path / "py.npz")["format_version"]) > 2 and "tail" in arrays
    c = binding.CNetwork(lib, 4, 2, cfg)
    c.load_arrays(arrays)
    assert relative_difference(arrays, c.arrays()) == 0.0  # read back as it was written
    for x, y in zip(X[3000:], Y[3000:], strict=True):
        step = py.learn_one(x, y)
        assert c.learn_one(x, y) == int(step.grew) + 2 * int(step.gated) + 4 * step.pruned
    py.save(tmp_path / "after.npz")
    assert py.n_neurons > 3
    assert relative_difference(read_learner(tmp_path / "after.npz")[2], c.arrays()) <= RTOL


@pytest.mark.parametrize("winner", [True, False], ids=["winner", "full"])
def test_a_saved_state_loads_into_the_c_whole_and_a_bad_one_not_at_all(lib, tmp_path, winner):
    """emran_net_load: every array of a file, in either covariance layout, lands where the
    state reads it (the C then continues as the Python), and a state with a non-finite entry
    anywhere in a covariance, or a width that is not positive, is refused with nothing
    changed."""
    cfg = EMRANConfig.paper(winner_only=winner, max_neurons=12, distance_threshold=0.5)
    X, Y = drifting_stream(1500, seed=13)
    py = EMRAN(4, 2, cfg).partial_fit(X[:1000], Y[:1000])
    assert py.n_neurons > 3
    py.save(tmp_path / "py.npz")
    arrays = read_learner(tmp_path / "py.npz")[2]
    c = binding.CNetwork(lib, 4, 2, cfg)
    c.load_arrays(arrays)
    assert relative_difference(arrays, c.arrays()) == 0.0
    key = "P_blocks" if winner else "P_full"
    for bad in ({key: np.where(np.arange(arrays[key].size).reshape(arrays[key].shape)
                               == arrays[key].size - 1, np.nan, arrays[key])},
                {"P_lambda0" if winner else "P_full": np.full_like(
                    arrays["P_lambda0" if winner else "P_full"], np.inf)},
                {"widths": np.r_[arrays["widths"][:-1], 0.0]}):
        before = c.arrays()
        with pytest.raises(ValueError, match="inconsistent"):
            c.load_arrays({**arrays, **bad})
        assert relative_difference(before, c.arrays()) == 0.0
    for x, y in zip(X[1000:], Y[1000:], strict=True):
        step = py.learn_one(x, y)
        assert c.learn_one(x, y) == int(step.grew) + 4 * step.pruned
    py.save(tmp_path / "after.npz")
    assert relative_difference(read_learner(tmp_path / "after.npz")[2], c.arrays()) <= RTOL


def test_bad_input_changes_nothing(lib):
    cfg = EMRANConfig.paper(max_neurons=4)
    c = binding.CNetwork(lib, 2, 1, cfg)
    c.learn_one(np.array([0.1, 0.2]), np.array([1.0]))
    before = c.arrays()
    for x, y, message in (([np.nan, 0.0], [1.0], "x must"), ([0.0, 0.0], [np.inf], "y must"),
                          ([0.0, 0.0], [1e200], "overflows")):
        with pytest.raises(ValueError, match=message):
            c.learn_one(np.array(x), np.array(y))
    after = c.arrays()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    with pytest.raises(ValueError, match="max_neurons is out of range"):
        binding.CNetwork(lib, 2, 1, cfg, max_neurons=0)


class Lockstep:
    """The Python controller drives the plant; the C controller gets the same measurements and
    the same model terms each sample, and its voltage is recorded beside the Python's."""

    def __init__(self, python, c_controller, model):
        self.python, self.c, self.model = python, c_controller, model
        self.estimator = python.estimator
        self.gaps = []

    def reset(self):
        self.python.reset()

    @property
    def last(self):
        return self.python.last

    def step(self, q, qd, q_ref, qd_ref):
        u = self.python.step(q, qd, q_ref, qd_ref)
        f, g = self.model.f_and_g(q, qd)
        u_c = self.c.step(q, qd, q_ref, f, g)
        self.gaps.append(np.max(np.abs(u_c - u)))
        return u


def _c_network(lib, net):
    cfg = net.config
    return binding.CNetwork(lib, net.n_inputs, net.n_outputs, cfg)


@pytest.mark.parametrize("kind", ["none", "tde", "nn", "tde+nn"])
def test_controller_voltages_match_python(lib, kind):
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    truth = Uncertainty.realistic(params).replace(payload_mass=2.0)
    bounds = sector_bounds(model, truth, DT)
    cfg = network_config().replace(max_neurons=40)
    net = EMRAN(6, 2, cfg, seed=0) if kind in ("nn", "tde+nn") else None
    estimator = {"none": None, "tde": TimeDelayEstimator(2), "nn": net,
                 "tde+nn": DelayResidualEstimator(net, 2) if net else None}[kind]
    python = SlidingModeController.from_bounds(model, bounds, DT, estimator=estimator)
    settings = binding.smc_settings_struct(
        2, DT, python.Lambda, python.alpha, python.theta, python.rho_s, python.g_norm,
        python.voltage_limit, python.outside, kind)
    c_net = _c_network(lib, net) if net is not None else None
    twin = Lockstep(python, binding.CController(lib, settings, c_net), model)
    result = simulate(AnalyticPlant(params, truth, dt=DT, seed=3), twin, paper_reference(DT))
    assert len(twin.gaps) == 6000  # 60 s at 100 Hz
    scale = np.max(np.abs(result.u))
    assert max(twin.gaps) <= RTOL * scale
    assert result.inside.any()  # the law's inside-sector branch ran
    if net is not None:
        assert result.n_neurons.max() > 0 and c_net.n_neurons == net.n_neurons


@pytest.mark.parametrize("kind", ["nn", "tde+nn"])
def test_guarded_controller_voltages_match_python(lib, tmp_path, kind):
    """The guard in C (emran_smc_settings.guarded) decides each sample as GuardedEstimator:
    the prior while the network has no record or was gated, its output clipped to the
    targets' range, or its output as it is; the NN-SMC's run goes through all three."""
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    truth = Uncertainty.realistic(params).replace(payload_mass=2.0)
    bounds = sector_bounds(model, truth, DT)
    net = EMRAN(6, 2, network_config().replace(max_neurons=40, gate_probability=0.9), seed=0)
    # trained first without the guard (a deployed network is a trained one): its output then
    # beats the prior early, while the guard's range is still that of the few targets seen
    pretraining = DelayResidualEstimator(net, 2) if kind == "tde+nn" else net
    simulate(AnalyticPlant(params, truth, dt=DT, seed=4),
             SlidingModeController.from_bounds(model, bounds, DT, estimator=pretraining),
             paper_reference(DT))
    guard = GuardedEstimator(net, 2)
    estimator = DelayResidualEstimator(guard, 2) if kind == "tde+nn" else guard
    python = SlidingModeController.from_bounds(model, bounds, DT, estimator=estimator)
    settings = binding.smc_settings_struct(
        2, DT, python.Lambda, python.alpha, python.theta, python.rho_s, python.g_norm,
        python.voltage_limit, python.outside, kind, guarded=True)
    c_net = _c_network(lib, net)
    net.save(tmp_path / "trained.npz")
    c_net.load_arrays(read_learner(tmp_path / "trained.npz")[2])
    c_ctrl = binding.CController(lib, settings, c_net)
    decided = {"prior": 0, "clipped": 0, "as it is": 0}

    class Watch(Lockstep):
        def step(self, q, qd, q_ref, qd_ref):
            u = super().step(q, qd, q_ref, qd_ref)
            raw = net.predict_one(self.python.last.chi)
            rule = ("prior" if not guard.trusted else
                    "clipped" if np.any(np.abs(raw) > guard.bound) else "as it is")
            decided[rule] += 1
            return u

    twin = Watch(python, c_ctrl, model)
    simulate(AnalyticPlant(params, truth, dt=DT, seed=3), twin, paper_reference(DT))
    assert max(twin.gaps) <= RTOL * float(np.max(python.voltage_limit))
    # the network earns little on top of the time-delay estimate (PAPER-NOTES 25): under that
    # prior the run sees the prior and the output as it is, without the clip
    rules = decided if kind == "nn" else {k: decided[k] for k in ("prior", "as it is")}
    assert min(rules.values()) > 0, decided
    assert net.n_gated > 0  # the gate rule ran too
    np.testing.assert_array_equal(np.array(c_ctrl.struct.guard[:5]), guard.state)


def test_guarded_needs_a_network_estimate(lib):
    settings = binding.smc_settings_struct(2, DT, [0.9, 0.9], 0.9, 0.3, 0.5, 30.0, 10.0,
                                           estimator="tde", guarded=True)
    with pytest.raises(ValueError, match="b'guarded'"):
        binding.CController(lib, settings)


def test_lambda_check_decides_the_spectral_radius(lib):
    """The C check (powers of Lambda, no eigenvalues) accepts Lambda iff its spectral radius is
    below 1, as the Python's eigenvalue test."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(300):
        n = int(rng.integers(1, 5))
        lam = rng.normal(0.0, 0.7, (n, n))
        radius = float(np.max(np.abs(np.linalg.eigvals(lam))))
        if abs(radius - 1.0) < 1e-3:
            continue
        settings = binding.smc_settings_struct(n, DT, lam, 0.95, 0.5, 1.0, 10.0, 10.0)
        if radius < 1.0:
            binding.CController(lib, settings)
        else:
            with pytest.raises(ValueError, match="lambda_"):
                binding.CController(lib, settings)
        checked += 1
    assert checked > 250


def test_controller_bad_input_changes_nothing(lib):
    settings = binding.smc_settings_struct(2, DT, (0.92, 0.91), 0.95, (0.16, 0.5), 1.0, 12.0,
                                           10.0, "paper", "tde")
    c = binding.CController(lib, settings)
    q_ref, f, g = np.zeros((3, 2)), np.zeros(2), np.array([[10.0, 1.0], [1.0, 12.0]])
    c.step(np.array([0.1, 0.0]), np.zeros(2), q_ref, f, g)
    before = c.state_bytes()  # the step's scratch is not state
    for args, message in (
            ((np.array([np.nan, 0.0]), np.zeros(2), q_ref, f, g), "q must be finite"),
            ((np.zeros(2), np.zeros(2), q_ref + np.inf, f, g), "q_ref must be finite"),
            ((np.zeros(2), np.zeros(2), q_ref, f, np.ones((2, 2))), "singular")):
        with pytest.raises(ValueError, match=message):
            c.step(*args)
        assert c.state_bytes() == before


class SixJointModel:
    """qddot = f + g u with a state-dependent, coupled g (the LU path of the C solve)."""

    def f(self, q, qd):
        return -0.5 * qd + 0.3 * np.sin(q)

    def g(self, q):
        return 10.0 * np.eye(6) + 0.8 * np.cos(np.add.outer(q, q))


@pytest.mark.parametrize("kind", ["tde", "nn"])
def test_six_joint_controller_matches_python(lib, kind):
    """n > 2: the C Gaussian elimination against the Python's LAPACK solve, on a lockstep run.

    The two solves round differently (1e-16). With Table I's AEKF (process-noise floor 0) this
    synthetic loop amplifies such a difference to 1e-2 V within 600 steps - a Python controller
    against itself with q perturbed by 1e-16 at the first step does the same - so the network
    uses the process-noise floor of the project's tuned AEKF (1e-4, PAPER-NOTES 5), under which
    the loop does not amplify rounding.
    """
    model = SixJointModel()
    cfg = EMRANConfig.paper(max_neurons=12, process_noise_floor=1e-4)
    net = EMRAN(18, 6, cfg, seed=0) if kind == "nn" else None
    python = SlidingModeController(model, DT, 10.0, rho_s=2.0, g_norm=15.0,
                                   lambda_=[0.92] * 6, theta=[0.3] * 6,
                                   estimator=TimeDelayEstimator(6) if kind == "tde" else net)
    settings = binding.smc_settings_struct(6, DT, python.Lambda, python.alpha, python.theta,
                                           python.rho_s, python.g_norm, python.voltage_limit,
                                           "paper", kind)
    c = binding.CController(lib, settings, _c_network(lib, net) if net is not None else None)
    q, qd, worst, inside = np.zeros(6), np.zeros(6), 0.0, 0
    t = DT * np.arange(600)
    ref = 0.3 * np.sin(0.5 * t[:, None] + np.arange(6))
    for k in range(len(t) - 2):
        u = python.step(q, qd, ref[k : k + 3], np.zeros((3, 6)))
        u_c = c.step(q, qd, ref[k : k + 3], model.f(q, qd), model.g(q))
        worst = max(worst, float(np.max(np.abs(u_c - u))))
        inside += python.last.inside
        qdd = model.f(q, qd) + model.g(q) @ u + 0.2 * np.sin(0.3 * t[k] + np.arange(6))
        q, qd = q + DT * qd, qd + DT * qdd
    assert inside > 100
    assert worst <= RTOL * 10.0
    if net is not None:
        assert net.n_neurons > 0 and c.network.n_neurons == net.n_neurons


# The learner's newer options (PAPER-NOTES 16): the "vb" noise estimator and the innovation gate,
# on a stream with 1 % gross outliers so that the gate acts.
@pytest.mark.parametrize(("changes", "steps"), [
    (dict(noise_estimator="vb"), 30_000),
    (dict(gate_probability=0.999), 30_000),
    (dict(noise_estimator="vb", gate_probability=0.99, gate_patience=3), 30_000),
    (dict(winner_only=False, noise_estimator="vb", gate_probability=0.999), 5_000)])
def test_vb_and_gate_match_python(lib, tmp_path, changes, steps):
    cfg = EMRANConfig.paper(max_neurons=12, distance_threshold=0.5, prune_threshold=2e-2,
                            prune_window=50, **changes)
    X, Y = drifting_stream(steps, seed=13)
    outliers = np.random.default_rng(2).random(steps) < 0.01
    Y[outliers] += 50.0
    py, c = EMRAN(4, 2, cfg, seed=0), binding.CNetwork(lib, 4, 2, cfg)
    gated = 0
    for x, y in zip(X, Y, strict=True):
        step = py.learn_one(x, y)
        code = c.learn_one(x, y)
        assert code == int(step.grew) + 2 * int(step.gated) + 4 * step.pruned
        gated += int(step.gated)
    assert (gated > 0) == ("gate_probability" in changes)
    py.save(tmp_path / "py.npz")
    _, _, py_arrays = read_learner(tmp_path / "py.npz")
    assert relative_difference(py_arrays, c.arrays()) <= RTOL
