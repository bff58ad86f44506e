"""emran sweep on a real LocalCluster (2 worker processes, a small sweep of 1-s runs): the
dataset equals a serial run's, survives an interrupt and a killed worker, and keeps its schema."""

import dataclasses
import json
import os
import signal

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from emran.cli import main
from emran.study import run
from emran.study.compiled import compilations
from emran.study.run import TIMING_COLUMNS, RunSpec, execute, row_columns
from emran.sweep import load_spec
from emran.sweep.engine import cluster_client, evaluate, run_serial, run_sweep
from emran.sweep.report import README_END, README_START, readme_section, summarise, write_report
from emran.sweep.store import OLD_REASON, ResultStore, row_schema

pytestmark = pytest.mark.slow  # Dask clusters: the long tier

SMALL = {
    "draws": 3, "seed": 7, "duration": 1.0,
    "controllers": [{"name": "SMC"}, {"name": "TDE-SMC"},
                    {"name": "PID", "settings": {"scale": 4.0}},
                    {"name": "NN-SMC", "settings": {"training_runs": 0}}],
    "uncertainty": {"mass_error": {"uniform": [-0.1, 0.1]}, "sensor_noise": {"fixed": 1.5}},
    "scenarios": {"no_payload": {},
                  "disturbance": {"uncertainty": {
                      "disturbance_amplitude": {"uniform": [0.0, 0.1]},
                      "disturbance_frequency": {"loguniform": [0.1, 1.0]}}}},
}


def _comparable(frame):
    return (frame.drop(columns=list(TIMING_COLUMNS)).sort_values("spec_hash")
            .reset_index(drop=True))


@pytest.fixture(scope="module")
def spec():
    return load_spec(SMALL)


@pytest.fixture(scope="module")
def serial(spec):
    return _comparable(pd.DataFrame(run_serial(spec.expand())))


@pytest.fixture(scope="module")
def client():
    with cluster_client(workers=2) as c:
        yield c


def test_sweep_equals_serial_and_skips_finished_runs(spec, serial, client, tmp_path):
    counts = run_sweep(spec, tmp_path, client, chunk=5)
    assert counts == {"total": 24, "skipped": 0, "ran": 24}
    pd.testing.assert_frame_equal(_comparable(ResultStore(tmp_path).read()), serial)
    assert len(ResultStore(tmp_path).parts()) == 5  # 24 rows in chunks of 5
    again = run_sweep(spec, tmp_path, client, chunk=5)
    assert again == {"total": 24, "skipped": 24, "ran": 0}
    # numba's on-disk cache, written by the serial run here, is what the workers loaded
    assert sum(client.run(compilations).values()) == 0


def test_interrupted_sweep_resumes_to_the_same_rows(spec, serial, client, tmp_path):
    seen = []

    def interrupt(row):
        seen.append(row)
        if len(seen) == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path, client, chunk=3, on_row=interrupt)
    kept = ResultStore(tmp_path).finished()
    assert kept == {row["spec_hash"] for row in seen}  # the chunk in progress was written
    assert not list((tmp_path / "rows").glob(".*"))  # no temporary file left behind
    counts = run_sweep(spec, tmp_path, client, chunk=3)
    assert counts["skipped"] == 7 and counts["ran"] == 24 - 7
    pd.testing.assert_frame_equal(_comparable(ResultStore(tmp_path).read()), serial)


def test_worker_killed_mid_sweep_costs_only_its_runs(spec, serial, client, tmp_path):
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    killed = []

    def kill_once(row):
        if not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    counts = run_sweep(spec, tmp_path, client, chunk=4, on_row=kill_once)
    assert killed and counts["ran"] == 24
    assert victim not in client.run(os.getpid).values()
    pd.testing.assert_frame_equal(_comparable(ResultStore(tmp_path).read()), serial)


def test_evaluate_keeps_the_order_and_equals_serial(spec, serial, client):
    specs = spec.expand()[:5][::-1]
    rows = pd.DataFrame(evaluate(client, specs + specs[:1]))
    assert list(rows["spec_hash"]) == [s.hash for s in specs + specs[:1]]
    expected = serial.set_index("spec_hash").loc[[s.hash for s in specs]]
    got = rows.iloc[:5].drop(columns=list(TIMING_COLUMNS)).set_index("spec_hash")
    pd.testing.assert_frame_equal(got, expected)


@pytest.mark.parametrize("change, message", [
    ({"draws": 0}, "draws: expected an integer >= 1"),
    ({"plant": "gazebo"}, "plant: expected one of"),
    ({"robots": ["r2d2"]}, "robots[0]:"),
    ({"controllers": [{"name": "SMC", "settings": {"gain": 2.0}}]}, "controllers[0]: settings"),
    ({"controllers": [{"name": "PID", "settings": {"scale": "big"}}]}, "'scale' of 'PID'"),
    ({"uncertainty": {"mass_eror": {"uniform": [0, 1]}}}, "uncertainty.mass_eror: unknown"),
    ({"uncertainty": {"mass_error": {"uniform": [1, 0]}}}, "low <= high"),
    ({"uncertainty": {"mass_error": {"beta": [1, 2]}}}, "unknown distribution 'beta'"),
    ({"scenarios": {"windy": {}}}, "scenarios.windy: base: expected one of"),
    ({"scenarios": {"windy": {"base": "storm"}}}, "scenarios.windy: base: expected one of"),
    ({"scenarios": {"payload": {"base": "no_payload"}}}, "scenarios.payload: is the paper"),
    ({"scenarios": {"a b": {"base": "payload"}}}, "scenarios.a b: a name of letters"),
    ({"scenarios": {"windy": {"base": "payload", "speed": 2}}}, "only 'base' and an"),
    ({"scenarios": {"no_payload": {"uncertainty": {
        "disturbance_amplitude": {"fixed": 0.1}}}}}, "drawn together"),
])
def test_bad_spec_is_rejected_naming_the_field(change, message):
    with pytest.raises(ValueError) as info:
        load_spec({**SMALL, **change})
    assert message in str(info.value)


def test_cli_rejects_a_bad_spec_before_anything_runs(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('draws = 2\n[[controllers]]\nname = "SMC"\n[uncertainty]\n'
                    'payload_mass = { uniform = [0, "2"] }\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert "uncertainty.payload_mass: uniform takes [a, b]" in capsys.readouterr().err
    assert not out.exists()


ROW_COLUMNS_2 = [
    "spec_hash", "controller", "settings", "robot", "plant", "scenario", "design_scenario",
    "truth", "reference", "reference_seed", "duration", "seed", "draw", "draw_seed",
    "n_joints", "finite", "diverged", "reason",
    "iae_1", "iae_2", "iae", "iae_measured_1", "iae_measured_2", "iae_measured",
    "ise_1", "ise_2", "ise", "max_error_1", "max_error_2", "max_error",
    "control_tv_1", "control_tv_2", "control_tv", "saturation_1", "saturation_2", "saturation",
    "sector_fraction", "neurons_final", "neurons_max", "wall_s", "setup_s",
    "emran_version", "numpy_version", "numba_version", "python_version"]


def test_row_schema_is_stable(tmp_path):
    row = execute(RunSpec("NN-SMC", {"training_runs": 0}, duration=2.5))
    assert list(row) == row_columns(2) == ROW_COLUMNS_2
    store = ResultStore(tmp_path)
    store.create({"spec": {}})
    assert pq.read_schema(store.write([row])) == row_schema(2)
    assert row["neurons_max"] >= row["neurons_final"] >= 0  # a network (-1: none)
    assert execute(RunSpec("SMC", duration=0.5))["neurons_max"] == -1
    assert 0.0 <= row["sector_fraction"] <= 1.0


def test_measured_iae_reads_the_sensors():
    """With ideal sensors the measured IAE is the true one; with noisy ones it is larger."""
    ideal = {name: 0.0 for name in ("position_noise", "velocity_noise", "position_resolution",
                                    "velocity_resolution")}
    clean = execute(RunSpec("TDE-SMC", duration=3.0, truth=ideal))
    assert clean["iae_measured_1"] == pytest.approx(clean["iae_1"], rel=1e-12)
    noisy = execute(RunSpec("TDE-SMC", duration=3.0,
                            truth={**ideal, "position_noise": 2e-3}))
    assert noisy["iae_measured_1"] > 1.1 * noisy["iae_1"]


def test_spec_hash_is_content_and_draws_do_not_depend_on_their_count(spec):
    a = RunSpec("PID", {"scale": 2.0}, duration=1.0)
    assert RunSpec("PID", (("scale", 2),), duration=1).hash == a.hash
    assert RunSpec("PID", {"scale": 2.0}, duration=1.0, seed=1).hash != a.hash
    assert RunSpec.from_json(a.to_json()) == a
    two, three = spec.expand(2), spec.expand(3)
    assert set(two) < set(three)
    # a draw is shared by every controller of its cell
    first = [s for s in three if s.scenario == "disturbance" and s.draw == 1]
    assert len(first) == 4 and len({(s.truth, s.seed) for s in first}) == 1


def test_a_named_cell_draws_on_its_base_design_with_seeds_of_its_own():
    """A condition drawn on a paper scenario's design: the controllers are the base's, the
    draws its own (their seeds follow the cell's name), and the rows carry both names."""
    fast = {"base": "no_payload", "uncertainty": {
        "disturbance_amplitude": {"uniform": [0.02, 0.05]},
        "disturbance_frequency": {"loguniform": [1.0, 10.0]}}}
    spec = load_spec({**SMALL, "draws": 2, "controllers": [{"name": "SMC"}],
                      "scenarios": {"no_payload": {}, "fast_disturbance": fast}})
    runs = spec.expand()
    plain = [s for s in runs if not s.cell]
    fast_runs = [s for s in runs if s.cell == "fast_disturbance"]
    assert len(plain) == len(fast_runs) == 2
    assert {s.scenario for s in fast_runs} == {"no_payload"}
    assert not {s.draw_seed for s in plain} & {s.draw_seed for s in fast_runs}
    frequencies = [dict(s.truth)["disturbance_frequency"] for s in fast_runs]
    assert all(1.0 <= np.min(f) and np.max(f) <= 10.0 for f in frequencies)
    assert "cell" not in json.loads(plain[0].to_json())  # the hash of a spec without cells
    assert dataclasses.replace(plain[0], cell="x").hash != plain[0].hash
    row = execute(dataclasses.replace(fast_runs[0], duration=0.3))
    assert (row["scenario"], row["design_scenario"]) == ("fast_disturbance", "no_payload")
    assert spec.to_json()["scenarios"]["fast_disturbance"]["base"] == "no_payload"
    with pytest.raises(ValueError, match="cell: expected letters"):
        RunSpec("SMC", cell="a/b")


def test_summary_probability_of_best_splits_ties():
    rows = []
    for draw, scores in enumerate([(1.0, 2.0), (3.0, 3.0), (5.0, np.nan)]):
        for name, score in zip(("SMC", "TDE-SMC"), scores, strict=True):
            rows.append({"controller": name, "settings": "{}", "robot": "r",
                         "scenario": "s", "draw": draw, "iae": score,
                         "finite": bool(np.isfinite(score)), "wall_s": 0.1})
    cell = summarise(pd.DataFrame(rows))["cells"]["r/s"]
    assert cell["controllers"]["SMC"]["p_best"] == pytest.approx((1 + 0.5 + 1) / 3)
    assert cell["controllers"]["TDE-SMC"]["p_best"] == pytest.approx(0.5 / 3)
    assert cell["controllers"]["TDE-SMC"]["worst"] == np.inf
    assert cell["controllers"]["TDE-SMC"]["worst_draw"] == 2
    assert cell["controllers"]["SMC"]["median"] == 3.0


def test_findings_open_with_the_sweeps_answer_over_every_cell():
    rows = []
    cells = {"s1": [(1.0, 2.0)] * 3 + [(3.0, 1.0)], "s2": [(2.0, 1.0)]}
    for scenario, draws in cells.items():
        for draw, scores in enumerate(draws):
            for name, score in zip(("SMC", "TDE-SMC"), scores, strict=True):
                rows.append({"controller": name, "settings": "{}", "robot": "r",
                             "scenario": scenario, "draw": draw, "iae": score,
                             "finite": True, "wall_s": 0.1})
    found = summarise(pd.DataFrame(rows))["findings"]
    # SMC: best on 3 of 4 draws of s1 and 0 of 1 of s2, so 3 of 5; worst cases 3 and 2 vs
    # TDE-SMC's 2 and 1
    assert found[0] == ("Over all 2 cells, SMC is the best controller on 60.0 % of 5 paired "
                        "draws and the most often best in 1 of 2 cells; its worst case is 3 "
                        "deg*s, while the smallest worst case over the cells is TDE-SMC's "
                        "(2).")
    assert len(found) == 3 and found[1].startswith("r/s1: SMC is the best controller on 75.0 %")
    assert "the smallest worst case is TDE-SMC's (2)" in found[1]


def test_report_is_rebuilt_from_the_data(spec, client, tmp_path, capsys):
    run_sweep(spec, tmp_path, client)
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{README_START}\nold\n{README_END}\n")
    assert main(["sweep-report", str(tmp_path), "--readme", str(readme)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert readme.read_text() == "# x\n" + readme_section(
        summary, (tmp_path / "summary.json").as_posix()) + "\n"
    assert summary["findings"][0] in readme.read_text()
    readme.write_text("# no section\n")
    assert main(["sweep-report", str(tmp_path), "--readme", str(readme)]) == 1
    assert "no section" in capsys.readouterr().err
    text = (tmp_path / "report.html").read_text()
    for name in ("SMC", "TDE-SMC", "NN-SMC", "ericc_like/no_payload", "ericc_like/disturbance"):
        assert name in text
    assert text.count("data:image/png;base64,") == 2
    assert write_report(tmp_path) == tmp_path / "report.html"


def test_tuning_on_the_cluster_survives_a_restart(client, tmp_path):
    from emran.sweep.tuning import open_study, optimize, spec_evaluator

    def ask(trial):
        scale = trial.suggest_float("scale", 0.5, 16.0, log=True)
        return trial, [RunSpec("PID", {"scale": scale}, duration=1.0, seed=s) for s in (0, 1)]

    def score(trial, rows):
        assert [r["seed"] for r in rows] == [0, 1]
        return rows[0]["iae"] + rows[1]["iae"]

    evaluate_jobs = spec_evaluator(client, score)
    calls = []

    def killed_at_the_second_batch(jobs):
        calls.append(len(jobs))
        if len(calls) == 2:
            raise KeyboardInterrupt  # the tuner dies while the batch runs
        return evaluate_jobs(jobs)

    def run(study, evaluate):
        return optimize(study, 5, ask, evaluate, seed=5, batch=2, n_startup_trials=2)

    path = tmp_path / "study.journal"
    with pytest.raises(KeyboardInterrupt):
        run(open_study(path, "pid"), killed_at_the_second_batch)
    first = open_study(path, "pid").trials
    assert [t.state.name for t in first] == ["COMPLETE", "COMPLETE", "RUNNING", "RUNNING"]
    # the objective is the rows' own figure
    scale, value = first[0].params["scale"], first[0].value
    assert value == pytest.approx(sum(execute(RunSpec("PID", {"scale": scale}, duration=1.0,
                                                      seed=s))["iae"] for s in (0, 1)))
    reopened = run(open_study(path, "pid"), evaluate_jobs)  # a new process would do the same
    states = [t.state.name for t in reopened.trials]
    assert states.count("COMPLETE") == 5 and states.count("FAIL") == 2
    # the resumed study holds the trials of an uninterrupted one (in memory)
    straight = run(open_study(None, "pid"), evaluate_jobs)
    assert ([(t.params["scale"], t.value) for t in straight.trials]
            == [(t.params["scale"], t.value) for t in reopened.trials
                if t.state.name == "COMPLETE"])
    # the killed batch is asked again with the same suggestions
    assert [t.params for t in first[2:]] == [t.params for t in straight.trials[2:4]]


# --------------------------------------------------------------- a sweep survives a bad draw

# a payload drawn from a normal of std 1e300 kg: the draws below 0 carry none (the draw is
# clipped at 0 kg), the others some 1e299 kg, a run that leaves the finite numbers
WILD = {"draws": 6, "seed": 3, "duration": 0.5,
        "controllers": [{"name": "SMC"}, {"name": "TDE-SMC"}],
        "scenarios": {"payload": {"uncertainty": {"payload_mass": {"normal": [0.0, 1e300]}}}}}


def _payload(row) -> float:
    return json.loads(row["truth"])["payload_mass"]


def test_a_bad_draw_is_a_diverged_row_and_the_sweep_goes_on(client, tmp_path):
    wild = load_spec(WILD)
    counts = run_sweep(wild, tmp_path, client, chunk=4)
    assert counts == {"total": 12, "skipped": 0, "ran": 12}  # every draw has its row
    frame = ResultStore(tmp_path).read()
    heavy = frame.apply(_payload, axis=1) > 1e6
    assert heavy.any() and not heavy.all()  # the spec draws both kinds
    assert list(frame["diverged"]) == list(heavy)
    assert list(frame["finite"]) == list(~heavy)
    bad, good = frame[heavy], frame[~heavy]
    assert bad["reason"].str.startswith("non-finite result: q").all()
    assert (good["reason"] == "").all()
    for name in ("iae", "iae_2", "ise", "max_error", "control_tv", "saturation"):
        assert bad[name].isna().all() and np.isfinite(good[name]).all()
    for part in ResultStore(tmp_path).parts():
        assert pq.read_schema(part) == row_schema(2)  # one schema, diverged rows or not
    pd.testing.assert_frame_equal(_comparable(frame),
                                  _comparable(pd.DataFrame(run_serial(wild.expand()))))
    # the report counts and lists them, the controller that diverges most often first
    write_report(tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["diverged"]["runs"] == int(heavy.sum())
    # both controllers diverge on the same draws, so as often: by name, then by draw
    draws = sorted(set(bad["draw"]))
    assert [(r["controller"], r["draw"]) for r in summary["diverged"]["listed"]] == [
        (name, d) for name in ("SMC", "TDE-SMC") for d in draws]
    cell = summary["cells"]["ericc_like/payload"]["controllers"]
    assert cell["SMC"]["diverged"] == cell["TDE-SMC"]["diverged"] == int(heavy.sum()) // 2
    assert summary["findings"][1].startswith(f"{int(heavy.sum())} of 12 runs diverged")
    page = (tmp_path / "report.html").read_text()
    assert "Diverged runs" in page and "non-finite result" in page


@pytest.mark.parametrize("error", [
    OverflowError("math range error"), ZeroDivisionError("float division by zero"),
    FloatingPointError("overflow encountered in multiply"),
    np.linalg.LinAlgError("Singular matrix"), ValueError("u must be finite, got [nan nan]")])
def test_a_run_that_fails_by_arithmetic_is_a_row_saying_why(monkeypatch, error):
    def fail(spec):
        raise error

    monkeypatch.setattr(run, "simulate_spec", fail)
    row = execute(RunSpec("SMC", duration=1.0))
    assert list(row) == row_columns(2)
    assert row["diverged"] is True and row["finite"] is False
    assert row["reason"] == f"{type(error).__name__}: {error}"
    assert all(np.isnan(row[name]) for name in ("iae", "iae_1", "ise_2", "saturation",
                                                "sector_fraction"))
    assert row["neurons_final"] == row["neurons_max"] == -1


@pytest.mark.parametrize("error", [TypeError("unsupported operand"), KeyError("payload"),
                                   AttributeError("no attribute 'q'"), IndexError("index 2")])
def test_a_programming_error_in_a_run_still_fails_loudly(monkeypatch, error):
    def fail(spec):
        raise error

    monkeypatch.setattr(run, "simulate_spec", fail)
    with pytest.raises(type(error)):
        execute(RunSpec("SMC", duration=1.0))


def test_a_measure_that_overflows_makes_the_run_diverged(monkeypatch):
    """Finite samples whose squares overflow: the ISE would be inf in a row that claims to have
    converged."""
    real = run.simulate_spec

    def huge(spec):
        result, setup = real(spec)
        return dataclasses.replace(result, q=result.q_ref + 1e200), setup

    monkeypatch.setattr(run, "simulate_spec", huge)
    row = execute(RunSpec("SMC", duration=0.5))
    assert row["diverged"] is True and np.isnan(row["ise"])
    assert row["reason"].startswith("FloatingPointError: overflow")


def test_a_long_reason_is_cut_to_one_line(monkeypatch):
    def fail(spec):
        raise ValueError("u must be finite, got\n" + "[nan " * 1000 + "]")

    monkeypatch.setattr(run, "simulate_spec", fail)
    reason = execute(RunSpec("SMC", duration=1.0))["reason"]
    assert len(reason) == run.REASON_CHARS and "\n" not in reason
    assert reason.startswith("ValueError: u must be finite, got [nan")


def test_rows_of_an_older_sweep_read_with_their_divergence(tmp_path):
    """A part written before the diverged, reason and design_scenario columns: its rows are
    kept, a run that was not finite reads as diverged, its scenario was its design's."""
    good = execute(RunSpec("SMC", duration=0.5))
    bad = {**good, "spec_hash": "0" * 16, "finite": False, "iae": np.inf}
    store = ResultStore(tmp_path)
    store.create({"spec": {}})
    table = pa.Table.from_pylist([good, bad], schema=row_schema(2))
    old = table.drop_columns(["diverged", "reason", "design_scenario"])
    pq.write_table(old, store.rows_dir / "part-0000000000000000.parquet")
    frame = store.read().set_index("spec_hash")
    assert frame.loc["0" * 16, "diverged"] and frame.loc["0" * 16, "reason"] == OLD_REASON
    assert not frame.loc[good["spec_hash"], "diverged"]
    assert frame.loc[good["spec_hash"], "reason"] == ""
    assert (frame["design_scenario"] == frame["scenario"]).all()


def test_summary_lists_the_diverged_runs_most_frequent_first():
    rows = []
    diverging = {"SMC": {1}, "PID": {0, 2}}  # the PID diverges more often: listed first
    for draw in range(3):
        for name in ("SMC", "PID"):
            lost = draw in diverging[name]
            rows.append({"controller": name, "settings": "{}", "robot": "r", "scenario": "s",
                         "draw": draw, "iae": np.nan if lost else 1.0 + draw,
                         "finite": not lost, "diverged": lost, "truth": "{}",
                         "reason": f"OverflowError: draw {draw}" if lost else "",
                         "wall_s": 0.1})
    summary = summarise(pd.DataFrame(rows))
    listed = summary["diverged"]["listed"]
    assert [(r["controller"], r["draw"]) for r in listed] == [("PID", 0), ("PID", 2),
                                                              ("SMC", 1)]
    assert listed[0]["reason"] == "OverflowError: draw 0" and listed[0]["cell"] == "r/s"
    assert summary["diverged"]["runs"] == 3
    assert summary["cells"]["r/s"]["controllers"]["PID"]["diverged"] == 2
    assert summary["findings"][1] == (
        "3 of 6 runs diverged and count as an infinite IAE: PID in r/s on 2 of 3 draws "
        "(draw 0: OverflowError: draw 0); SMC in r/s on 1 of 3 draws (draw 1: OverflowError: "
        "draw 1).")
