"""`emran export`: the header carries the trained learner and the settings exactly; the folder
builds and runs; the C state read back loads into Python and continues identically."""

import json
import subprocess

import numpy as np
import pytest

from emran.cli import main
from emran.control import SlidingModeController
from emran.export.learner_file import read_learner, write_learner
from emran.export.settings import ControllerSettings
from emran.network import EMRAN, EMRANConfig
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.sim import simulate
from emran.study.controllers import network_config
from emran.study.scenarios import sector_bounds
from emran.trajectory import paper_reference
from exported import attach

DT = 0.01


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """An NN-SMC run 15 s on the arm with a payload: its network file and settings file."""
    folder = tmp_path_factory.mktemp("trained")
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    truth = Uncertainty.realistic(params).replace(payload_mass=2.0)
    bounds = sector_bounds(model, truth, DT)
    net = EMRAN(6, 2, network_config().replace(max_neurons=24), seed=0)
    smc = SlidingModeController.from_bounds(model, bounds, DT, estimator=net)
    simulate(AnalyticPlant(params, truth, dt=DT, seed=1), smc, paper_reference(DT, 15.0))
    assert net.n_neurons > 0
    net.save(folder / "net.npz")
    settings = ControllerSettings.from_controller(smc, bounds, "nn")
    (folder / "smc.json").write_text(settings.to_json())
    return folder, net, smc, model, params, truth


def _export(folder, out):
    code = main(["export", "--network", str(folder / "net.npz"), "--settings",
                 str(folder / "smc.json"), "--out", str(out)])
    assert code == 0
    return out


def test_header_state_round_trips_and_continues(trained, tmp_path):
    folder, net, *_ = trained
    out = _export(folder, tmp_path / "out")
    _, c_net, _ = attach(out, tmp_path, net.config)
    meta, _, saved = read_learner(folder / "net.npz")
    back = c_net.arrays()
    for key, value in saved.items():
        assert np.array_equal(value, back[key]), key  # decimal text in C reads back exactly
    write_learner(tmp_path / "back.npz", meta, net.config, back)
    loaded = EMRAN.load(tmp_path / "back.npz")
    rng = np.random.default_rng(5)
    for _ in range(300):  # all three keep learning the same way
        x, y = rng.normal(0.0, 0.3, 6), rng.normal(0.0, 0.01, 2)
        a, b = net.learn_one(x, y), loaded.learn_one(x, y)
        c_net.learn_one(x, y)
        assert np.array_equal(a.prediction, b.prediction)
    net.save(tmp_path / "after.npz")
    _, _, after = read_learner(tmp_path / "after.npz")
    for key, value in after.items():
        assert np.array_equal(value, c_net.arrays()[key]), key


@pytest.mark.parametrize("preset", ["online", "trajectory"])
def test_a_later_format_learner_exports_whole_and_continues(trained, tmp_path, preset):
    """Formats 3-5 through the header: the tail, the input statistics, the per-output tail
    blocks and the q ceiling are written into C and read back exactly, then learn as the
    Python."""
    folder, net, *_ = trained
    later = EMRAN(6, 2, getattr(EMRANConfig, preset)(max_neurons=24), seed=0)
    rng = np.random.default_rng(3)
    X = rng.normal(0.0, 0.3, (600, 6))
    later.partial_fit(X, np.c_[np.sin(X[:, 0]) + X[:, 3], X[:, 1] * X[:, 2]])
    assert later.n_neurons > 0 and later.config.linear_tail
    (tmp_path / "src").mkdir()
    later.save(tmp_path / "src" / "net.npz")
    (tmp_path / "src" / "smc.json").write_text((folder / "smc.json").read_text())
    out = _export(tmp_path / "src", tmp_path / "out")
    _, c_net, _ = attach(out, tmp_path, later.config)
    _, _, saved = read_learner(tmp_path / "src" / "net.npz")
    assert "tail" in saved and "input_stats" in saved
    back = c_net.arrays()
    for key, value in saved.items():
        assert np.array_equal(value, back[key]), key
    for _ in range(300):
        x, y = rng.normal(0.0, 0.3, 6), rng.normal(0.0, 0.1, 2)
        step = later.learn_one(x, y)
        assert c_net.learn_one(x, y) == int(step.grew) + 2 * int(step.gated) + 4 * step.pruned
    later.save(tmp_path / "after.npz")
    for key, value in read_learner(tmp_path / "after.npz")[2].items():
        assert np.array_equal(value, c_net.arrays()[key]), key


def test_header_controller_follows_the_python_one(trained, tmp_path):
    folder, net, smc, model, params, truth = trained
    net_copy = EMRAN.load(folder / "net.npz")
    out = _export(folder, tmp_path / "out")
    _, _, ctrl = attach(out, tmp_path, net.config)
    python = SlidingModeController(model, smc.dt, smc.voltage_limit, smc.rho_s, smc.g_norm,
                                   smc.Lambda, smc.alpha, smc.theta, net_copy, smc.outside)
    plant = AnalyticPlant(params, truth, dt=DT, seed=2)
    ref = paper_reference(DT, 5.0)
    m = plant.reset(ref.q[0], ref.qd[0])
    worst = 0.0
    for k in range(len(ref.q) - 2):
        u = python.step(m.q, m.qd, ref.q[k : k + 3], ref.qd[k : k + 3])
        f, g = model.f_and_g(m.q, m.qd)
        worst = max(worst, float(np.max(np.abs(ctrl.step(m.q, m.qd, ref.q[k : k + 3], f, g)
                                              - u))))
        m = plant.step(u)
    assert worst <= 1e-12 * float(np.max(smc.voltage_limit))


def test_exported_folder_builds_and_runs(trained, tmp_path):
    folder = trained[0]
    out = _export(folder, tmp_path / "out")
    assert {p.name for p in out.iterdir()} == {"emran_model.h", "emran.h", "emran_net.c",
                                               "emran_smc.c", "Makefile", "main.c"}
    subprocess.run(["make", "-C", str(out)], check=True, capture_output=True)
    done = subprocess.run([str(out / "main")], capture_output=True, text=True, check=True)
    error = float(done.stdout.split("after 10 s: ")[1].split(" rad")[0])
    assert error < 0.05  # the example's loop tracks its ramp


@pytest.mark.parametrize(("change", "message"), [
    ({"alpha": 1.5}, "alpha must satisfy"), ({"estimator": "tde"}, "uses no network"),
    ({"Lambda": [1.2, 0.5]}, "eigenvalues"), ({"version": 3}, '"version" one of (1, 2)'),
    ({"guarded": 1}, "guarded must be true or false")])
def test_bad_settings_are_refused(trained, tmp_path, capsys, change, message):
    folder = trained[0]
    data = {**json.loads((folder / "smc.json").read_text()), **change}
    (tmp_path / "bad.json").write_text(json.dumps(data))
    code = main(["export", "--network", str(folder / "net.npz"), "--settings",
                 str(tmp_path / "bad.json"), "--out", str(tmp_path / "out")])
    assert code == 1 and message in capsys.readouterr().err
    assert not (tmp_path / "out" / "emran_model.h").exists()
