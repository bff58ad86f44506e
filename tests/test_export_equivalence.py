"""The C library against the Python it ports: learner state after long streams, controller
voltages on a closed loop. Both run the same data; differences are rounding at most."""


import numpy as np
import pytest

from emran.control import SlidingModeController, TimeDelayEstimator
from emran.control.estimators import DelayResidualEstimator
from emran.export import binding, build
from emran.export.learner_file import read_learner
from emran.network import EMRAN, EMRANConfig
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.sim import simulate
from emran.study.controllers import network_config
from emran.study.scenarios import sector_bounds
from emran.trajectory import paper_reference

RTOL = 1e-12
DT = 0.01


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    try:
        build.find_compiler()
    except RuntimeError as err:
        pytest.skip(str(err))
    return binding.CLibrary(build.compile_shared(tmp_path_factory.mktemp("clib")))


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
        assert code == int(step.grew) + 2 * step.pruned
        grown, pruned = grown + step.grew, pruned + step.pruned
    assert grown > 12 and pruned > 0  # the stream exercised growth, the cap and pruning
    py.save(tmp_path / "py.npz")
    _, _, py_arrays = read_learner(tmp_path / "py.npz")
    assert relative_difference(py_arrays, c.arrays()) <= RTOL
    x = X[-1] + 0.1
    np.testing.assert_allclose(c.predict_one(x), py.predict_one(x), rtol=RTOL, atol=0)


def test_bad_input_changes_nothing(lib):
    cfg = EMRANConfig.paper(max_neurons=4)
    c = binding.CNetwork(lib, 2, 1, cfg)
    c.learn_one(np.array([0.1, 0.2]), np.array([1.0]))
    before = c.arrays()
    for x, y, message in (([np.nan, 0.0], [1.0], "x must"), ([0.0, 0.0], [np.inf], "y must")):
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
