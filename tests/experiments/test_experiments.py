"""`emran reproduce` end to end, and the closed-loop properties every scenario must have."""

import json
import re

import numpy as np
import pytest

from emran.cli import main
from emran.experiments.results_file import validate_results
from emran.experiments.runner import SETTLE_SAMPLES
from emran.metrics import fraction_inside, iae
from emran.study import controllers as ctl
from emran.study.closed_loop import DT
from emran.study.paper_arm import paper_controller
from emran.study.paper_setup import PaperSetup
from emran.study.scenarios import SCENARIOS
from emran.trajectory import paper_reference

SLIDING = ("NN-SMC (cold start)", "SMC", "TDE-SMC")
ALL = (*SLIDING, "PID")


@pytest.fixture(scope="module")
def experiment():
    exp = PaperSetup("analytic", quick=True)
    exp.reference = paper_reference(DT, duration=15.0)
    return exp


def _controller(exp, name, scenario):
    estimator = ctl.new_network(True, 0) if name == "NN-SMC (cold start)" else None
    return paper_controller(name, exp.model, exp.bounds[scenario], exp.params.voltage_limit,
                                 estimator)


@pytest.fixture(scope="module")
def loops(experiment):
    """Every controller on every scenario over 15 s of the test reference (seed 0)."""
    return {(name, sc): experiment.run(_controller(experiment, name, sc), sc, 0)
            for sc in SCENARIOS for name in ALL}


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("name", ALL)
def test_closed_loop_stays_bounded_finite_and_saturated(loops, experiment, scenario, name):
    res = loops[(name, scenario)]
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.u))
    assert np.all(np.abs(res.u) <= experiment.params.voltage_limit + 1e-12)
    # bounded: a diverging loop leaves by many radians; the standard SMC, a soft regulator, lags
    # the disturbance scenario by up to ~45 deg (PAPER-NOTES section 3), which is not divergence
    assert np.abs(res.tracking_error).max() < np.radians(90.0)


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("name", SLIDING)
def test_computed_sector_contains_the_loop(loops, scenario, name):
    """PAPER-NOTES 9 and issue 4: the sector sized from our arm's bounds holds the closed loop
    in at least 90 % of the samples after the first 2 s."""
    res = loops[(name, scenario)]
    assert fraction_inside(res.inside, start=SETTLE_SAMPLES) >= 0.9


def test_network_learns_inside_the_loop(loops):
    """From an empty network (output 0), the NN-SMC learns an estimate and, cancelling what it
    learned, tracks at least twice as well as the same law without an estimator. (With the
    shipped thresholds it may hold no neuron here: the filter learns the bias a0 of (1).)"""
    nn = loops[("NN-SMC (cold start)", "no_payload")]
    smc = loops[("SMC", "no_payload")]
    assert np.any(nn.n_hat[1:] != 0.0)
    assert np.all(iae(nn.tracking_error, DT) < 0.5 * iae(smc.tracking_error, DT))


def test_retuning_picks_the_smallest_summed_iae_and_skips_unstable_loops():
    tried = {0.5: [9.0, 9.0], 1.0: [5.0, 1.0], 2.0: [3.0, 4.0], 8.0: None, 16.0: [np.inf, 1.0]}
    assert ctl.best_pid_scale(tried) == 1.0
    with pytest.raises(ValueError, match="tried"):
        ctl.best_pid_scale({1.0: None})


@pytest.mark.slow  # a reproduction, end to end
def test_reproduce_quick_end_to_end(quick_run):
    code, out = quick_run.code, quick_run.out
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert results["version"] == 2 and results["plant"] == "analytic"
    assert results["units"]["iae"] == "deg*s"
    for ctrl in ("NN-SMC", "SMC", "PID"):
        for sc in ("no_payload", "payload"):
            for joint in ("q2", "q3"):
                cell = results["table3"][ctrl][sc][joint]
                assert cell["mean"] > 0 and cell["std"] >= 0
    for ctrl in ("AEKF-EMRAN SMC", "EKF-EMRAN SMC"):
        assert set(results["table5"][ctrl]) == {"q2", "q3"}
    assert set(results["baselines"]["TDE-SMC"]) == {"no_payload", "payload", "disturbance"}
    assert results["sector"]["rho_s"] > 0
    assert all(0 <= v <= 1 for v in results["sector"]["fraction_inside"].values())
    net = results["network"]
    assert 1 <= net["final_neurons"] <= net["max_neurons"]
    assert len(net["residual_mse"]) == 2 and len(net["whiteness"]["passed"]) == 2
    assert net["whiteness"]["level"] == 0.005
    assert set(results["paper"]["table3"]) == {"NN-SMC", "SMC", "PID"}
    # the IAE on the sensor readings, same shape as the true-position tables
    measured = results["iae_measured"]
    for name in ("table3", "table5", "baselines"):
        assert json.dumps(_shape(measured[name])) == json.dumps(_shape(results[name]))
    assert all(set(f) >= {"id", "claim", "holds", "values"} for f in results["findings"])
    assert (out / "results.md").read_text().startswith("# emran reproduce")
    tuned = results["tuned"]
    assert set(tuned["baselines"]) >= {"Boundary-layer SMC", "Computed torque", "TDE-SMC"}
    tuning = results["tuning"]
    assert {t["trials"] for t in tuning["controllers"].values()} == {
        tuning["trials_per_controller"]}


@pytest.mark.slow  # a reproduction, end to end
def test_reproduce_writes_what_report_reads(quick_run, tmp_path):
    """The schema emran report checks a file against takes what emran reproduce writes."""
    out = quick_run.out
    validate_results(json.loads((out / "results.json").read_text()))
    assert main(["report", str(out / "results.json"), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fig02_neurons.png").is_file()  # the figures came along


def _shape(tree):
    return {k: _shape(v) for k, v in tree.items()} if isinstance(tree, dict) else None


@pytest.mark.slow  # a reproduction, end to end
def test_report_references_existing_images(quick_run):
    out = quick_run.out
    html = (out / "report.html").read_text()
    images = re.findall(r"<img src='([^']+)'", html)
    assert len(images) >= 13
    for name in images:
        assert (out / name).is_file()
    assert any((out / "timeseries").glob("*.csv"))
    assert not list(out.glob(".emran-partial-*"))
    assert "&amp;" not in html  # entities are not escaped twice


def test_bad_option_exits_non_zero_with_a_message(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--plant", "bullet"])
    assert exc.value.code != 0
    err = capsys.readouterr().err
    assert "--plant" in err and len(err.strip().splitlines()) == 1


def test_unwritable_out_dir_fails_cleanly(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["reproduce", "--quick", "--out", str(blocker / "out")]) == 1
    assert "--out" in capsys.readouterr().err
