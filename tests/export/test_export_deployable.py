"""What `emran reproduce` leaves for `emran export --from`: every sliding mode controller as the
exporter reads it (its settings and its trained learner, exactly), the others listed with the
reason, and the export from a results folder that builds."""

import json
import subprocess

import numpy as np
import pytest

from emran.cli import main
from emran.control import (
    DelayResidualEstimator,
    GuardedEstimator,
    PIDController,
    SlidingModeController,
    TimeDelayEstimator,
)
from emran.export.deployable import FOLDER, MANIFEST, c_estimator, find, write_deployable
from emran.export.settings import ControllerSettings
from emran.network import EMRAN
from emran.robots import ArmParameters, NominalModel, Uncertainty
from emran.study.controllers import network_config
from emran.study.scenarios import sector_bounds

DT = 0.01


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory):
    """A results folder's controllers/ as write_deployable leaves it, and the controllers."""
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    bounds = sector_bounds(model, Uncertainty.realistic(params).replace(payload_mass=2.0), DT)
    net = EMRAN(6, 2, network_config().replace(max_neurons=12), seed=3)
    rng = np.random.default_rng(0)
    for _ in range(200):
        net.learn_one(rng.normal(0, 0.3, 6), rng.normal(0, 0.05, 2))
    assert net.n_neurons > 0
    controllers = {
        "SMC": SlidingModeController.from_bounds(model, bounds, DT),
        "TDE-SMC": SlidingModeController.from_bounds(model, bounds, DT,
                                                     estimator=TimeDelayEstimator(2)),
        "NN-SMC": SlidingModeController.from_bounds(model, bounds, DT, estimator=net),
        "TDE+NN-SMC": SlidingModeController.from_bounds(
            model, bounds, DT, estimator=DelayResidualEstimator(net, 2), outside="zero"),
        "guarded NN-SMC": SlidingModeController.from_bounds(
            model, bounds, DT, estimator=GuardedEstimator(net, 2)),
        "PID": PIDController.paper(DT, params.voltage_limit),
    }
    folder = tmp_path_factory.mktemp("results")
    manifest = write_deployable(folder, {"paper": {name: (c, bounds)
                                                   for name, c in controllers.items()}})
    return folder, manifest, controllers, bounds, net


def test_every_controller_is_listed_with_its_files_or_its_reason(results_dir):
    folder, manifest, controllers, *_ = results_dir
    entries = manifest["controllers"]["paper"]
    assert list(entries) == list(controllers)
    assert [entries[n].get("estimator") for n in ("SMC", "TDE-SMC", "NN-SMC", "TDE+NN-SMC")] \
        == ["none", "tde", "nn", "tde+nn"]
    assert entries["guarded NN-SMC"]["estimator"] == "nn" and entries["guarded NN-SMC"]["guarded"]
    assert not any(entries[n]["guarded"] for n in ("SMC", "TDE-SMC", "NN-SMC", "TDE+NN-SMC"))
    assert "PIDController" in entries["PID"]["not_exportable"]
    assert json.loads((folder / FOLDER / MANIFEST).read_text()) == manifest
    on_disk = sorted(p.name for p in (folder / FOLDER).iterdir())
    named = sorted({MANIFEST} | {e[k] for e in entries.values() for k in ("settings", "network")
                                 if e.get(k)})
    assert on_disk == named  # nothing of a refused controller is left behind
    assert all(" " not in name and "," not in name and "=" not in name for name in on_disk)


def test_the_files_are_the_controller_exactly(results_dir):
    folder, _, controllers, bounds, net = results_dir
    for name, kind in (("NN-SMC", "nn"), ("TDE+NN-SMC", "tde+nn"), ("TDE-SMC", "tde"),
                       ("guarded NN-SMC", "nn")):
        settings_path, network_path = find(folder, name)
        assert ControllerSettings.read(settings_path) == ControllerSettings.from_controller(
            controllers[name], bounds, kind, guarded=name.startswith("guarded"))
        assert (network_path is None) == (kind == "tde")
        if network_path is not None:
            loaded = EMRAN.load(network_path)
            x = np.linspace(-0.4, 0.4, 6)
            assert np.array_equal(loaded.predict_one(x), net.predict_one(x))
            assert loaded.n_neurons == net.n_neurons
    assert ControllerSettings.read(find(folder, "TDE+NN-SMC")[0]).outside == "zero"


def test_c_estimator_refuses_what_the_c_library_lacks():
    class Other:
        def predict_one(self, x):
            return np.zeros(2)

        def learn_one(self, x, y):
            return None

    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    bounds = sector_bounds(model, Uncertainty.realistic(params), DT)
    smc = SlidingModeController.from_bounds(model, bounds, DT, estimator=Other())
    with pytest.raises(ValueError, match="Other is not an EMRAN"):
        c_estimator(smc)
    guard = GuardedEstimator(EMRAN(6, 2, network_config(), seed=0), 2)
    guard.learn_one(np.zeros(6), np.array([0.1, 0.2]))  # a guard that has a record already
    smc = SlidingModeController.from_bounds(model, bounds, DT, estimator=guard)
    with pytest.raises(ValueError, match="its guard has a record already"):
        c_estimator(smc)


def test_export_from_a_results_folder_builds(results_dir, tmp_path, capsys):
    folder, *_ = results_dir
    out = tmp_path / "controller"
    assert main(["export", "--from", str(folder), "--controller", "NN-SMC", "--out",
                 str(out)]) == 0
    header = (out / "emran_model.h").read_text()
    assert "paper-NN-SMC.settings.json" in header and "paper-NN-SMC.network.npz" in header
    done = subprocess.run(["make", "-s", "-C", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("argv, message", [
    (["--controller", "PID"], "PID (paper settings) cannot be exported: the C library"),
    (["--controller", "Nope"], "--controller: expected one of"),
    (["--controller", "NN-SMC", "--pass", "tuned"], "--pass: expected one of ['paper']"),
    ([], "--controller: required with --from"),
    (["--controller", "NN-SMC", "--settings", "x.json"], "not both"),
])
def test_export_from_refuses_in_one_line(results_dir, tmp_path, capsys, argv, message):
    folder, *_ = results_dir
    code = main(["export", "--from", str(folder), "--out", str(tmp_path / "c"), *argv])
    err = capsys.readouterr().err
    assert code == 1 and message in err and err.count("\n") == 1
    assert not (tmp_path / "c").exists()


def test_export_from_a_folder_without_controllers_says_how_to_get_them(tmp_path, capsys):
    code = main(["export", "--from", str(tmp_path), "--controller", "NN-SMC", "--out",
                 str(tmp_path / "c")])
    assert code == 1
    assert f"run `emran reproduce --out {tmp_path}` first" in capsys.readouterr().err


def test_a_manifest_naming_a_path_is_refused(results_dir, tmp_path):
    folder, manifest, *_ = results_dir
    (tmp_path / FOLDER).mkdir()
    bad = json.loads(json.dumps(manifest))
    bad["controllers"]["paper"]["SMC"]["settings"] = "../../etc/passwd"
    (tmp_path / FOLDER / MANIFEST).write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="settings must be a file name"):
        find(tmp_path, "SMC")
