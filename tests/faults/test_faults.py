"""emran faults: the injected faults do what they say, the scores are computed right, and the
quick run through the CLI writes a whole faults.json with no bad voltage anywhere."""

import json
import math

import numpy as np
import pytest

from emran.cli import main
from emran.control import SlidingModeController
from emran.faults import Fault, FaultyPlant, LearnerReset, findings, recovery_time
from emran.faults.injection import SPIKE_POSITION, SPIKE_VELOCITY
from emran.faults.report import README_END, README_START, readme_section, survival_table
from emran.network import EMRAN, EMRANConfig
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty

DT = 0.01
PARAMS = ArmParameters.ericc_like()


def readings(fault, n=12, u=None):
    """(readings, true states, applied voltages) of a faulted and a clean plant, same seed."""
    truth = Uncertainty(position_noise=1e-4, velocity_noise=1e-3)
    clean = AnalyticPlant(PARAMS, truth, dt=DT, seed=3)
    faulty = FaultyPlant(AnalyticPlant(PARAMS, truth, dt=DT, seed=3), fault, 1e-3, 1e-3)
    u = np.array([2.0, -1.0]) if u is None else u
    out = [(faulty.reset(np.zeros(2)), clean.reset(np.zeros(2)))]
    applied = []
    for k in range(n):
        uk = u * (1 + 0.1 * k)
        out.append((faulty.step(uk), clean.step(uk)))
        applied.append((faulty.plant.applied_voltage.copy(), clean.applied_voltage.copy()))
    return out, applied


def test_a_position_spike_is_one_sample_of_10_deg_on_joint_2():
    out, _ = readings(Fault("position spike", 4, 5))
    for k, (bad, good) in enumerate(out):
        offset = SPIKE_POSITION if k == 4 else 0.0
        np.testing.assert_allclose(bad.q - good.q, [offset, 0.0], atol=1e-12)
        np.testing.assert_array_equal(bad.qd, good.qd)


def test_a_tachometer_spike_and_a_stuck_tachometer():
    out, _ = readings(Fault("tachometer spike", 2, 3))
    np.testing.assert_allclose(out[2][0].qd - out[2][1].qd, [SPIKE_VELOCITY, 0.0], atol=1e-12)
    out, _ = readings(Fault("tachometer stuck", 3, 7))
    for k in range(3, 7):
        assert out[k][0].qd[0] == out[2][1].qd[0]  # the last good reading of joint 2
        assert out[k][0].qd[1] == out[k][1].qd[1]
    assert out[7][0].qd[0] == out[7][1].qd[0]


def test_a_dropout_holds_every_reading_and_then_reads_again():
    out, _ = readings(Fault("sensor dropout", 3, 8))
    for k in range(3, 8):
        np.testing.assert_array_equal(out[k][0].q, out[2][1].q)
        np.testing.assert_array_equal(out[k][0].qd, out[2][1].qd)
    np.testing.assert_array_equal(out[8][0].q, out[8][1].q)


def test_actuator_faults_change_what_the_arm_receives_only_inside_the_window():
    u = np.array([8.0, -7.0])
    _, applied = readings(Fault("actuator saturation", 2, 4), n=6, u=u)
    for k, (bad, good) in enumerate(applied):
        expected = np.clip(good, -5.0, 5.0) if 2 <= k < 4 else good
        np.testing.assert_allclose(bad, expected)
    _, applied = readings(Fault("actuator gain loss", 3, 6), n=6, u=u)
    for k, (bad, good) in enumerate(applied):
        np.testing.assert_allclose(bad, 0.7 * good if k >= 3 else good)
    _, applied = readings(Fault("missed sample", 2, 4), n=6, u=u)
    # the voltage of sample 1 is held at 2, the one of 2 arrives at 3, then on time again
    np.testing.assert_allclose([a for a, _ in applied],
                               [applied[0][1], applied[1][1], applied[1][1], applied[2][1],
                                applied[4][1], applied[5][1]])


def test_the_plant_picks_up_and_drops_the_payload_on_the_samples_given():
    plant = AnalyticPlant(PARAMS, Uncertainty(payload_mass=2.0, payload_time=0.03,
                                              payload_drop_time=0.06), dt=DT, seed=0)
    plant.reset(np.zeros(2))
    carried = []
    for _ in range(8):
        carried.append(plant.payload_on)
        plant.step(np.zeros(2))
    assert carried == [False, False, False, True, True, True, False, False]
    with pytest.raises(ValueError, match="payload_drop_time"):
        Uncertainty(payload_mass=1.0, payload_time=2.0, payload_drop_time=1.0)


def test_the_learner_reset_swaps_in_an_empty_network_at_its_sample():
    net = EMRAN(6, 2, config=EMRANConfig.paper(), seed=0)
    model = NominalModel(PARAMS)
    smc = SlidingModeController(model, DT, voltage_limit=10.0, rho_s=0.5, g_norm=12.0,
                                estimator=net)
    fresh = []
    wrapped = LearnerReset(smc, 3, lambda old: fresh.append(old) or EMRAN(6, 2, seed=1))
    ref = np.zeros((3, 2))
    for k in range(5):
        wrapped.step(np.full(2, 0.02 * k), np.full(2, 0.1), ref, ref)
        assert (smc.estimator is net) == (k < 3)
    assert fresh == [net]


def test_recovery_is_measured_from_the_end_of_the_fault_against_the_band():
    e = np.zeros((400, 2))
    e[:, 0] = 0.1
    e[200:260, 0] = 1.0  # the fault's effect, 0.6 s past the window's end
    clean = np.full((400, 2), 0.1)
    assert math.isclose(recovery_time(e, clean, Fault("payload", 200, 201)), 0.59)
    never = e.copy()
    never[300:, 0] = 1.0
    assert recovery_time(never, clean, Fault("payload", 200, 201)) is None


def cell(survived, recovery=0.1, iae=1.0, non_finite=0, max_u=1.0, in_ws=True):
    return {"iae_during": iae, "iae_during_clean": 1.0, "iae_after": iae,
            "iae_after_clean": 1.0, "recovery_s": recovery, "non_finite_u": non_finite,
            "max_abs_u": max_u, "voltage_limit": 10.0, "in_workspace": in_ws, "neurons": None,
            "survived": survived}


def test_findings_rank_the_losers_first_and_say_why():
    results = {"controllers": ["A", "B"], "settings": {"voltage_limit": 10.0},
               "table": {"spike": {"A": cell(True, 0.2, iae=3.0), "B": cell(False, None)},
                         "drop": {"A": cell(True), "B": cell(True)}}}
    lines = findings(results)
    assert lines[0] == "B survives 1 of 2 faults; not: spike."
    assert lines[1] == "A survives 2 of 2 faults."
    assert "spike: not survived by B (the error did not return to its pre-fault band)." in lines
    assert any(line.startswith("spike: IAE during and after the fault is 3.00 x") for line in lines)
    assert ("drop: no effect (every controller's IAE within 1 % of its fault-free run's)."
            in lines)


def test_the_survival_table_marks_the_lost_cells_and_gives_the_ratios():
    results = {"controllers": ["A", "B"],
               "table": {"spike": {"A": cell(True, iae=3.0), "B": cell(False, None)},
                         "drop": {"A": cell(True), "B": cell(True, iae=0.5)}}}
    assert survival_table(results).splitlines() == [
        "| controller | spike | drop |", "|---|---|---|",
        "| A | 3.00 x | 1.00 x |", "| B | **lost** | 0.50 x |"]


def test_a_readme_without_the_section_is_refused_before_the_run(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{README_END}\n{README_START}\n")  # markers in the wrong order
    assert main(["faults", "--quick", "--out", str(tmp_path / "a"), "--readme",
                 str(readme)]) == 1
    assert "no section" in capsys.readouterr().err and not (tmp_path / "a").exists()
    assert readme.read_text() == f"# x\n{README_END}\n{README_START}\n"


def test_the_quick_run_writes_whole_results_with_no_bad_voltage(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{README_START}\nold\n{README_END}\ntail\n")
    out = tmp_path / "run"
    assert main(["faults", "--quick", "--out", str(out), "--readme", str(readme)]) == 0
    results = json.loads((out / "faults.json").read_text())
    assert sorted(p.name for p in out.iterdir()) == ["faults.html", "faults.json"]
    assert readme.read_text() == (
        "# x\n" + readme_section(results, source=(out / "faults.json").as_posix()) + "\ntail\n")
    assert set(results["table"]) == set(results["faults"]) and len(results["faults"]) == 10
    for row in results["table"].values():
        assert set(row) == set(results["controllers"])
        for c in row.values():
            assert c["non_finite_u"] == 0 and c["max_abs_u"] <= results["settings"][
                "voltage_limit"]
    page = (out / "faults.html").read_text()
    assert page.index("<h2>Summary</h2>") < page.index("<table>")
    assert results["findings"][0] in page.replace("&#x27;", "'")
    assert "survives" in capsys.readouterr().out


def test_an_unknown_robot_is_refused_naming_the_option(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:  # argparse's choices: the 2-link arms' names
        main(["faults", "--robot", "puma", "--out", str(tmp_path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "--robot" in err and "ericc_like" in err and err.count("\n") == 1
