"""The equal-budget tuner on a tiny budget (2 trials, 3-s references): structure, not results."""

import json

import numpy as np
import pytest

from emran.cli import main
from emran.experiments import tuning as tu
from emran.metrics import iae
from emran.study import paper_arm, paper_setup, registry
from emran.study import settings as st
from emran.study import spaces as sp
from emran.study.closed_loop import DT
from emran.study.scenarios import ACCELERATION_MARGIN, SPEED_MARGIN
from emran.trajectory import PAPER_MAX_ACCELERATION, PAPER_MAX_VELOCITY, WORKSPACE

DURATION = 3.0


@pytest.fixture(scope="module")
def experiment():
    """The reproduction's experiment, its sectors on a coarse workspace grid (speed only: the
    procedure is what is tested here)."""
    def coarse_bounds(model, uncertainty, dt):
        return model.bounds(WORKSPACE[:, 0], WORKSPACE[:, 1],
                            np.full(2, SPEED_MARGIN * PAPER_MAX_VELOCITY), uncertainty, dt=dt,
                            qdd_max=np.full(2, ACCELERATION_MARGIN * PAPER_MAX_ACCELERATION),
                            n_grid=3, n_speed_grid=2)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(paper_arm, "sector_bounds", coarse_bounds)  # its sectors, computed now
        return paper_setup.PaperSetup("analytic", quick=True)


@pytest.fixture(scope="module")
def document(experiment):
    return tu.tune(2, seed=3, duration=DURATION, n_training=1, exp=experiment,
                   command="test")


def test_every_controller_gets_the_same_budget(document):
    assert set(document["controllers"]) == set(registry.BUILT_IN)
    for name, entry in document["controllers"].items():
        assert len(entry["trials"]) == 2
        objectives = [t["objective"] for t in entry["trials"]]
        assert entry["best_objective"] == min(objectives)
        assert entry["sampler_seed"] == 3 + registry.BUILT_IN.index(name)
        assert entry["settings"] == sp.settings_from(
            name, entry["trials"][entry["best_trial"]]["params"])
        for trial in entry["trials"]:
            assert set(trial["params"]) == set(sp.SPACES[name])
            for key, space in sp.SPACES[name].items():
                value = trial["params"][key]
                if isinstance(space, sp.Choice):
                    assert value in space.options
                else:
                    assert space[0] <= value <= space[1]


def test_seeds_disjoint_from_the_tests_and_the_test_reference_unused(document):
    assert document["training_seed"] >= 100 and document["validation_seed"] >= 100
    assert document["training_seed"] != document["validation_seed"]
    assert document["duration_s"] == DURATION


def test_seeded_tuner_repeats_itself(experiment, document):
    again = tu.tune(2, seed=3, duration=DURATION, n_training=1, exp=experiment,
                    controllers=("SMC", "PID"))
    for name in ("SMC", "PID"):
        assert again["controllers"][name]["trials"] == document["controllers"][name]["trials"]


def test_settings_file_round_trips_and_is_checked(tmp_path, document):
    path = st.save(document, tmp_path / "s.json")
    assert st.load(path) == json.loads(json.dumps(document))
    bad = dict(document, version=99)
    st.save(bad, tmp_path / "bad.json")
    with pytest.raises(ValueError, match="version"):
        st.load(tmp_path / "bad.json")
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(ValueError, match="emran-settings"):
        st.load(tmp_path / "x.json")


def test_tuned_settings_build_every_controller(experiment, document):
    for name, entry in document["controllers"].items():
        estimator = None
        controller = registry.get(name).build(experiment.model, experiment.bounds["payload"],
                                              DT, entry["settings"], estimator)
        assert controller is not None


def test_objective_ranks_cells_equally_and_penalises_failures_and_size():
    ref = [{"iae": [2.0, 4.0]}, {"iae": [1.0, 1.0]}]
    assert tu.objective([{"iae": [2.0, 4.0]}, {"iae": [1.0, 1.0]}], ref) == 4.0
    assert tu.objective([{"iae": [1.0, 2.0]}, {"iae": [1.0, 1.0]}], ref) == 3.0
    assert tu.objective([{"iae": [1.0, 2.0]}, {"iae": None}], ref) == tu.FAILED
    assert tu.objective([{"iae": [2.0, 4.0]}, {"iae": [1.0, 1.0]}], ref,
                        tu.NEURON_TARGET + 5) == pytest.approx(4.0 * 1.5)


def test_evaluate_runs_takes_a_list_of_runs(experiment):
    ref = tu.validation_reference(DURATION)
    runs = [tu.Run("TDE-SMC", {"sliding": st.TABLE2}, sc, ref, tu.VALIDATION_SEED)
            for sc in ("no_payload", "payload")]
    rows = tu.evaluate_runs(experiment, runs)
    assert len(rows) == 2 and all(len(r["iae"]) == 2 for r in rows)
    assert rows == tu.evaluate_runs(experiment, runs)  # seeded


def test_bad_budget_is_refused():
    with pytest.raises(ValueError, match="trials"):
        tu.tune(0)
    with pytest.raises(ValueError, match="controllers"):
        tu.tune(1, controllers=("LQR",))


def test_cli_tune_writes_a_settings_file(tmp_path, monkeypatch, experiment):
    monkeypatch.setattr(tu, "PaperSetup", lambda *a, **k: experiment)
    out = tmp_path / "settings.json"
    assert main(["tune", "--trials", "1", "--duration", str(DURATION), "--out", str(out)]) == 0
    document = st.load(out)
    assert document["trials"] == 1 and document["command"].startswith("emran tune --trials 1")
    assert all(len(e["trials"]) == 1 for e in document["controllers"].values())


def test_shipped_settings_are_one_recorded_run():
    document = st.shipped()
    trials = {len(e["trials"]) for e in document["controllers"].values()}
    assert trials == {document["trials"]}
    assert set(document["controllers"]) == set(registry.BUILT_IN)
    assert document["command"].startswith("emran tune --trials")


def test_a_killed_tuner_on_a_cluster_resumes_to_the_uninterrupted_settings(experiment,
                                                                          tmp_path):
    from emran.sweep.engine import cluster_client

    storage = tmp_path / "tune.journal"
    arguments = dict(seed=4, duration=DURATION, n_training=1, exp=experiment,
                     controllers=("SMC", "PID"), batch=2)

    def killed_after_five(done, total, message):
        if done == 5:  # SMC's 3 trials and PID's first batch told
            raise KeyboardInterrupt

    with cluster_client(workers=2) as client:
        with pytest.raises(KeyboardInterrupt):
            tu.tune(3, storage=storage, client=client, progress=killed_after_five,
                    **arguments)
        seen = []
        resumed = tu.tune(3, storage=storage, client=client,
                          progress=lambda done, total, message: seen.append(done), **arguments)
    assert seen == [6]  # only PID's last trial ran again
    straight = tu.tune(3, **arguments)  # in this process, in memory, never interrupted
    assert resumed["controllers"] == straight["controllers"]
    assert resumed["batch"] == 2 and all(len(e["trials"]) == 3
                                         for e in resumed["controllers"].values())


def test_cli_tune_refuses_workers_with_a_scheduler(tmp_path, capsys):
    assert main(["tune", "--trials", "1", "--out", str(tmp_path / "s.json"), "--workers", "2",
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "--workers" in capsys.readouterr().err


def _params(name, **changes):
    """The mid-point of every range of ``name``'s space and the first option of every choice."""
    params = {key: space.options[0] if isinstance(space, sp.Choice)
              else float(np.sqrt(space[0] * space[1])) for key, space in sp.SPACES[name].items()}
    return {**params, **changes}


def test_the_network_space_searches_the_filter_gate_and_cap():
    vb = sp.settings_from("NN-SMC", _params("NN-SMC", noise_estimator="vb",
                                            gate_probability=0.999, max_neurons=20))
    config = st.network_config_of(vb, adaptive=True)
    assert (config.noise_estimator, config.gate_probability, config.max_neurons) == (
        "vb", 0.999, 20)
    assert config.noise_forgetting == vb["network"]["noise_forgetting"]
    windowed = sp.settings_from("NN-SMC", _params("NN-SMC", noise_estimator="windowed"))
    # the vb parameters are drawn but not used by the windowed estimator
    assert "noise_forgetting" not in windowed["network"]
    assert st.network_config_of(windowed, True).gate_probability is None
    ekf = sp.settings_from("EKF-EMRAN SMC", _params("EKF-EMRAN SMC", max_neurons=10))
    assert "noise_estimator" not in sp.SPACES["EKF-EMRAN SMC"]
    assert st.network_config_of(ekf, adaptive=False).max_neurons == 10


def test_a_candidate_cap_below_the_safety_cap_is_kept_during_the_search():
    assert tu.search_cap({"network": {"max_neurons": 10}}) == 10
    assert tu.search_cap({"network": {"max_neurons": None}}) == tu.SAFETY_CAP
    assert tu.search_cap({"network": {"max_neurons": 10 * tu.SAFETY_CAP}}) == tu.SAFETY_CAP


def test_the_nested_controller_is_tuned_first_and_its_best_is_the_first_trial(document):
    """Each controller of NESTS starts from the nested controller's best trial, mapped: the same
    surface, the network held near its time-delay prior; the other trials are the search's."""
    inner = document["controllers"]["TDE-SMC"]
    best = inner["trials"][inner["best_trial"]]["params"]
    for name, nested in sp.NESTS.items():
        first = document["controllers"][name]["trials"][0]["params"]
        assert document["controllers"][name]["nests"] == nested == "TDE-SMC"
        assert first == sp.nested_params(name, best)
        assert {key: first[key] for key in sp.SLIDING_SPACE} == best
        assert sp.settings_from(name, first).get("prior", "time_delay") == "time_delay"
        assert document["controllers"][name]["trials"][1]["params"] != first
    assert list(document["controllers"]).index("TDE-SMC") < min(
        list(document["controllers"]).index(name) for name in sp.NESTS)


def test_nested_trial_runs_tde_smc_sample_for_sample_where_the_guard_holds_the_prior(
        experiment, tmp_path):
    """The NN-SMC's nested trial against TDE-SMC with the same surface on the same validation
    runs: wherever its estimate is n(k-1) at every sample (the guard held the prior), the two
    runs' IAEs agree to 1e-9, and the run with no payload is one of them. (Where the guard
    passed the learned bias, the runs differ; PAPER-NOTES 26.)"""
    from emran.network import EMRAN
    from emran.study import controllers as ctl
    from emran.study.scenarios import SCENARIOS
    from emran.trajectory import training_references

    surface = {"lambda_2": 0.9, "lambda_3": 0.85, "alpha": 0.93, "theta_2": 0.2,
               "theta_3": 0.4}
    nested = sp.settings_from("NN-SMC", sp.nested_params("NN-SMC", surface))
    plain = sp.settings_from("TDE-SMC", surface)
    references = training_references(tu.TRAINING_SEED, n=1, dt=DT, duration=DURATION)
    validation = tu.validation_reference(DURATION)
    network, _ = tu.train_network(experiment, "NN-SMC", nested, references, tmp_path)
    held = []
    for scenario in SCENARIOS:
        bounds = experiment.bounds[scenario]
        estimate = ctl.estimate_of("NN-SMC", nested, EMRAN.load(network))
        runs = [experiment.run(registry.get(name).build(experiment.model, bounds, DT, settings,
                                                        est),
                               scenario, tu.VALIDATION_SEED, reference=validation)
                for name, settings, est in (("NN-SMC", nested, estimate),
                                            ("TDE-SMC", plain, None))]
        if np.array_equal(runs[0].n_hat, runs[1].n_hat):
            held.append(scenario)
            np.testing.assert_allclose(iae(runs[0].tracking_error, DT),
                                       iae(runs[1].tracking_error, DT), rtol=1e-9, atol=0)
    assert "no_payload" in held


def test_nested_params_refuse_a_controller_that_nests_none_or_a_partial_trial():
    with pytest.raises(ValueError, match="name"):
        sp.nested_params("PID", {})
    with pytest.raises(ValueError, match="inner"):
        sp.nested_params("NN-SMC", {"lambda_2": 0.9})


def test_a_tuner_killed_in_the_nested_trial_resumes_to_the_uninterrupted_settings(
        experiment, tmp_path, monkeypatch):
    storage = tmp_path / "tune.journal"
    arguments = dict(seed=5, duration=DURATION, n_training=1, exp=experiment,
                     controllers=("NN-SMC",), batch=1)
    evaluate = tu.evaluate_trial

    def killed_in_the_network(job, *shared):
        if job[0] == "NN-SMC":  # the enqueued trial is running
            raise KeyboardInterrupt
        return evaluate(job, *shared)

    monkeypatch.setattr(tu, "evaluate_trial", killed_in_the_network)
    with pytest.raises(KeyboardInterrupt):
        tu.tune(2, storage=storage, **arguments)
    monkeypatch.setattr(tu, "evaluate_trial", evaluate)
    resumed = tu.tune(2, storage=storage, **arguments)
    straight = tu.tune(2, **arguments)
    assert list(resumed["controllers"]) == ["TDE-SMC", "NN-SMC"]
    assert resumed["controllers"] == straight["controllers"]
