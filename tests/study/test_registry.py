"""The registry of controllers: a controller declared once, in this file alone, is tuned by
`emran tune` and swept by `emran sweep` (in the sweep's worker processes too, which find it
through EMRAN_PLUGINS); declarations are checked before anything runs."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from emran.cli import main
from emran.control import PIDController
from emran.study import registry
from emran.study.run import RunSpec
from emran.study.spaces import Choice

TESTS = Path(__file__).resolve().parent


def build_pd(model, bounds, dt, settings, estimator=None):
    """A PD law on the measured error, the toy of this file."""
    return PIDController(kp=settings["kp"], ki=0.0, kd=settings["kd"], dt=dt,
                         voltage_limit=bounds.voltage_limit)


TOY = registry.ControllerKind(
    "PD (toy)", build=build_pd, space={"kp": (5.0, 500.0, True), "kd": (0.05, 5.0, True)},
    sweep_settings={"kp": (float, 60.0), "kd": (float, 1.5)})


def declare_toy():
    """What EMRAN_PLUGINS names: registers the toy (once per process)."""
    if TOY.name not in registry.names():
        registry.register(TOY)


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setenv(registry.PLUGINS_ENV, "test_registry:declare_toy")
    monkeypatch.setenv("PYTHONPATH", str(TESTS))  # the workers import this file by name
    declare_toy()
    yield TOY
    registry.unregister(TOY.name)


def test_the_built_ins_keep_the_order_that_seeds_the_tuner():
    assert registry.names(tuned=True) == registry.BUILT_IN
    assert registry.names(swept=True) == ("NN-SMC", "TDE+NN-SMC", "SMC", "TDE-SMC",
                                          "Boundary-layer SMC", "PID")
    assert registry.get("EKF-EMRAN SMC").network is False
    assert registry.get("TDE+NN-SMC").nests == "TDE-SMC"


def test_a_registered_toy_is_tuned_by_emran_tune(toy, tmp_path, capsys):
    out = tmp_path / "toy.json"
    assert main(["tune", "--trials", "3", "--controllers", toy.name, "--duration", "3",
                 "--out", str(out)]) == 0
    document = json.loads(out.read_text())
    assert list(document["controllers"]) == [toy.name]
    entry = document["controllers"][toy.name]
    assert len(entry["trials"]) == 3
    for trial in entry["trials"]:
        assert 5.0 <= trial["params"]["kp"] <= 500.0 and 0.05 <= trial["params"]["kd"] <= 5.0
    assert entry["settings"] == entry["trials"][entry["best_trial"]]["params"]
    assert 0.0 < entry["best_objective"] < 1e6  # it ran and closed the loop
    # the sampler's seed follows the registry's order, after the built-ins'
    assert entry["sampler_seed"] == len(registry.BUILT_IN)
    assert "--controllers 'PD (toy)'" in document["command"]


def test_a_registered_toy_is_swept_by_emran_sweep_in_worker_processes(toy, tmp_path):
    spec = tmp_path / "toy.toml"
    spec.write_text('draws = 2\nseed = 3\nduration = 2.0\n\n[[controllers]]\nname = "PD (toy)"\n'
                    'settings = { kp = 80.0 }\n\n[[controllers]]\nname = "SMC"\n\n'
                    '[uncertainty]\nmass_error = { uniform = [-0.1, 0.1] }\n\n'
                    '[scenarios.no_payload]\n')
    out = tmp_path / "sweep"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1"]) == 0
    rows = pd.read_parquet(out / "rows")
    toy_rows = rows[rows["controller"] == toy.name]
    assert len(toy_rows) == 2 and not toy_rows["diverged"].any()
    assert np.all(np.isfinite(toy_rows["iae"]))
    # the spec's kp, the registered default kd, as the row records them
    assert json.loads(toy_rows["settings"].iloc[0]) == {"kp": 80.0}


def test_an_unknown_controller_is_refused_in_one_line(capsys, tmp_path):
    assert main(["tune", "--trials", "1", "--controllers", "LQR", "--out",
                 str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--controllers: expected some of ['NN-SMC'" in err
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize(("change", "message"), [
    ({"name": " "}, "name: expected a non-empty string"),
    ({"build": None}, "build: expected a callable"),
    ({"space": {"kp": (0.0, 1.0, True)}}, "'kp' must be (low, high, log)"),
    ({"space": {"kp": (2.0, 1.0, False)}}, "'kp' must be (low, high, log)"),
    ({"space": {"kp": [1.0, 2.0, False]}}, "'kp' must be (low, high, log)"),
    ({"sweep_settings": {"kp": (str, "a")}}, "'kp' must be (int or float, default)"),
    ({"network": "AEKF"}, "network: expected None, True or False"),
    ({"from_sweep": 3}, "from_sweep: expected a callable"),
    ({"sweep_settings": {"kp": (float, 1.0)}, "sweep_aliases": {"gain": "kd"}},
     "sweep_aliases: 'gain' -> 'kd' must name a sweep setting"),
    ({"sweep_settings": {"kp": (float, 1.0), "kd": (float, 1.0)},
      "sweep_aliases": {"kd": "kp"}}, "sweep_aliases: 'kd' -> 'kp' must name a sweep setting"),
])
def test_a_bad_declaration_is_refused(change, message):
    fields = {"name": "bad", "build": build_pd, **change}
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        registry.ControllerKind(**fields)


def test_a_name_is_registered_once_and_a_choice_is_a_space_entry():
    with pytest.raises(ValueError, match="'SMC' is registered already"):
        registry.register(registry.ControllerKind("SMC", build=build_pd))
    with pytest.raises(ValueError, match="'boundary-layer SMC' is registered already"):
        registry.register(registry.ControllerKind("new", build=build_pd,
                                                  aliases=("boundary-layer SMC",)))
    kind = registry.ControllerKind("choice", build=build_pd, space={"k": Choice((1, 2))})
    assert kind.tuned and kind.settings({"k": 2}) == {"k": 2}
    assert "new" not in registry.names()


def test_a_bad_plugin_entry_names_the_variable(monkeypatch):
    monkeypatch.setenv(registry.PLUGINS_ENV, "no_function_here")
    with pytest.raises(ValueError, match="EMRAN_PLUGINS: expected module:function"):
        registry.names()


def test_a_sweep_changes_the_settings_its_setup_gives_as_the_kind_declares():
    pid = registry.get("PID")
    gains = {"kp": [50.0, 30.0], "ki": [15.0, 10.0], "kd": [1.0, 2.0]}
    assert pid.swept(gains, {"scale": 2.0}) == {"kp": [100.0, 60.0], "ki": [30.0, 20.0],
                                                "kd": [2.0, 4.0]}
    assert pid.swept(gains, {}) == gains  # a setup that fixes the gains gives no values
    layer = registry.get("Boundary-layer SMC")
    assert layer.swept({}, {"lambda_c": 5.0, "layer_gain": 9.0}) == {"lambda_c": 5.0,
                                                                     "layer_gain": 9.0}
    network = registry.get("NN-SMC")  # its values decide its training, not its law
    law = {"sliding": {"alpha": 0.9}}
    assert network.swept(law, {"training_runs": 2}) == law
    assert TOY.swept({"kp": 1.0, "kd": 2.0}, {"kp": 3.0}) == {"kp": 3.0, "kd": 2.0}


def test_a_sweep_setting_under_its_older_name_is_the_same_setting():
    old = RunSpec("boundary-layer SMC", {"slope": 10.0, "layer_gain": 100.0})
    assert old == RunSpec("boundary-layer SMC", {"lambda_c": 10.0, "layer_gain": 100.0})
    assert old.setting("lambda_c") == 10.0
    with pytest.raises(ValueError, match="a setting under two names"):
        RunSpec("Boundary-layer SMC", {"slope": 10.0, "lambda_c": 10.0})
