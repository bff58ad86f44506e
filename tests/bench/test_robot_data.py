"""The robot-data benchmark (emran.bench.robot_data): its streams, its score and its verdicts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from emran.bench import datasets, robot_data
from emran.bench.robot_data import HOLD_OUT, held_out, normalised_mse, verdict
from emran.extras import installed


def test_predicting_each_joints_mean_scores_one_and_a_perfect_fit_zero():
    """nMSE = mean over joints of MSE_j / var_j: joints of very different scales count alike."""
    rng = np.random.default_rng(0)
    Y = rng.normal(size=(400, 2)) * np.array([100.0, 0.01])
    assert normalised_mse(np.broadcast_to(Y.mean(axis=0), Y.shape), Y) == pytest.approx(1.0)
    assert normalised_mse(Y, Y) == 0.0
    # joint 0 perfect, joint 1 its mean: (0 + 1) / 2, whatever the scales
    half = Y.copy()
    half[:, 1] = Y[:, 1].mean()
    assert normalised_mse(half, Y) == pytest.approx(0.5)
    assert normalised_mse(np.full_like(Y, np.nan), Y) == math.inf


def test_every_fifth_row_is_held_out_and_a_changed_stream_is_scored_after_its_change():
    X = np.arange(40.0)[:, None]
    s = held_out("s", X, 2 * X)
    assert s.order == "recorded"
    np.testing.assert_array_equal(s.X_test[:, 0], np.arange(HOLD_OUT - 1, 40, HOLD_OUT))
    assert set(s.X[:, 0]).isdisjoint(s.X_test[:, 0])
    assert s.X.shape[0] + s.X_test.shape[0] == 40
    np.testing.assert_array_equal(np.diff(s.X[:, 0]) > 0, True)  # recorded order kept
    assert s.change is None
    late = held_out("s", X, 2 * X, change=20)
    np.testing.assert_array_equal(late.X_test[:, 0], [24, 29, 34, 39])
    np.testing.assert_array_equal(late.X, s.X)
    assert late.X[late.change, 0] == 20  # the first training row of the changed function
    assert late.X[late.change - 1, 0] == 18  # (row 19 is held out)
    assert late.shuffled(0).change is None  # no row of a shuffled stream marks it


def _jump_stream(N=1500):
    """A slow path through a 2-D box, revisited; the target jumps by 1 at the middle."""
    t = np.linspace(0.0, 6.0, N)
    X = np.c_[np.sin(2 * np.pi * t), np.cos(2 * np.pi * 1.5 * t)]
    Y = np.c_[np.sin(2 * X[:, 0]) + X[:, 1] + np.where(np.arange(N) >= N // 2, 1.0, 0.0)]
    return held_out("jump", X, Y, change=N // 2)


def test_told_the_change_the_learner_forgets_and_scores_better_after_it():
    """test_nmse's ``forget``: the nets forget at the stream's change, which a learner that
    forgets nothing follows only as a least-squares fit does (PAPER-NOTES 33)."""
    from emran import EMRANConfig

    stream, cfg = _jump_stream(), EMRANConfig.trajectory(max_neurons=10)
    told = robot_data.test_nmse(cfg, stream, forget=0.1)
    assert told < 0.5 * robot_data.test_nmse(cfg, stream)
    with pytest.raises(ValueError, match="forget: jump \\(shuffled\\) marks no change"):
        robot_data.test_nmse(cfg, stream.shuffled(0), forget=0.1)


def test_a_shuffled_stream_holds_the_same_rows_and_the_same_test():
    X = np.arange(60.0).reshape(30, 2)
    s = held_out("s", X, X[:, :1])
    t = s.shuffled(3)
    assert t.order == "shuffled"
    assert sorted(map(tuple, t.X)) == sorted(map(tuple, s.X))
    np.testing.assert_array_equal(t.Y[:, 0], t.X[:, 0])  # rows move with their targets
    np.testing.assert_array_equal(t.X_test, s.X_test)
    assert not np.array_equal(t.X, s.X)


def _write_sarcos(path, rows, header=None):
    names = header or [f"{k}{j}" for k in ("q", "qd", "qdd", "tau") for j in range(1, 8)]
    lines = [",".join(names)] + [",".join(str(v) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")


def test_the_sarcos_reader_splits_inputs_and_torques(tmp_path):
    table = np.arange(28 * 20, dtype=float).reshape(20, 28)
    _write_sarcos(tmp_path / "s.csv", table)
    X, Y = datasets.sarcos(tmp_path / "s.csv")
    np.testing.assert_array_equal(X, table[:, :21])
    np.testing.assert_array_equal(Y, table[:, 21:])


@pytest.mark.parametrize("change, message", [
    (lambda rows, path: _write_sarcos(path, rows, header=["a"] * 28), "expected the header"),
    (lambda rows, path: _write_sarcos(path, [*rows[:3], ["x"] * 28]), "line 5: not a number"),
    (lambda rows, path: _write_sarcos(path, [*rows[:3], [1.0] * 27]), "line 5: expected 28"),
    (lambda rows, path: _write_sarcos(path, [*rows[:3], [math.inf] * 28]), "28 finite"),
    (lambda rows, path: _write_sarcos(path, rows[:5]), "at least 14 rows"),
])
def test_a_foreign_sarcos_file_is_refused_by_name(tmp_path, change, message):
    rows = np.ones((20, 28)).tolist()
    change(rows, tmp_path / "s.csv")
    with pytest.raises(ValueError, match=message) as err:
        datasets.sarcos(tmp_path / "s.csv")
    assert "s.csv" in str(err.value)


def test_a_sarcos_file_longer_than_the_limit_is_refused_not_read_whole(tmp_path, monkeypatch):
    """The row after the limit is malformed: a reader that read everything before counting
    would report it, not the limit."""
    monkeypatch.setattr(datasets, "SARCOS_MAX_ROWS", 30)
    _write_sarcos(tmp_path / "s.csv", [*np.ones((30, 28)).tolist(), ["x"] * 28])
    with pytest.raises(ValueError, match="more than 30 rows"):
        datasets.sarcos(tmp_path / "s.csv")


def test_a_sarcos_line_longer_than_the_limit_is_refused_before_it_is_read_whole(tmp_path):
    path = tmp_path / "s.csv"
    _write_sarcos(path, np.ones((20, 28)))
    with open(path, "a") as fh:
        fh.write("1," * 10**6 + "\n")
    with pytest.raises(ValueError, match=f"line 22: longer than {datasets.SARCOS_MAX_LINE}"):
        datasets.sarcos(path)


@pytest.mark.parametrize("call, message", [
    (lambda: robot_data.sarcos_streams(rows=-5), "rows: expected None or an integer >= 10"),
    (lambda: robot_data.sarcos_streams(rows=True), "rows: expected"),
    (lambda: robot_data.pinocchio_stream("puma560", references=0),
     "references: expected an integer >= 1"),
])
def test_stream_sizes_are_checked_by_name(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def _rows(ours, peer, floor, diagnosis=None):
    rows = {"EMRAN": {"kind": "ours", "test_nmse": ours},
            "peer": {"kind": "peer", "test_nmse": peer},
            "linear ridge (batch floor)": {"kind": "batch", "test_nmse": floor}}
    if diagnosis is not None:
        rows["EMRAN diagnosis"] = {"kind": "diagnosis", "test_nmse": diagnosis}
    return rows


def test_the_verdict_names_the_best_rows_and_says_met_or_missed_from_the_figures():
    met = verdict("S", "recorded", _rows(0.05, 0.08, 0.1))
    assert "no worse: met" in met and "below it: met" in met and "0.05" in met
    missed = verdict("S", "recorded", _rows(0.4, 0.08, 0.1))
    assert "no worse: **missed**" in missed and "below it: **missed**" in missed
    tie = verdict("S", "recorded", _rows(0.1, 0.1, 0.1))  # no worse holds, below does not
    assert "no worse: met" in tie and "below it: **missed**" in tie


def test_a_row_added_after_the_results_never_decides_a_verdict():
    """A diagnosis row better than everything is left out: the verdict is the protocol's."""
    text = verdict("S", "recorded", _rows(0.4, 0.08, 0.1, diagnosis=0.01))
    assert "**EMRAN**" in text and "no worse: **missed**" in text and "0.01" not in text


def test_a_row_told_the_change_has_a_verdict_of_its_own_and_stays_out_of_the_streams():
    rows = {**_rows(0.4, 0.08, 0.1), "EMRAN told": {"kind": "told", "test_nmse": 0.05}}
    unaided = verdict("S", "recorded", rows)
    assert "**EMRAN**" in unaided and "0.05" not in unaided and "told" not in unaided
    told = verdict("S", "recorded", rows, kind="told")
    assert told.startswith("- S, recorded, told the change (no peer is): best EMRAN row "
                           "**EMRAN told** test nMSE 0.05")
    assert "no worse: met" in told and "below it: met" in told


@pytest.mark.parametrize("simpler, says", [(0.02, "**the simpler method is as good**"),
                                            (0.05, "**the simpler method is as good**"),
                                            (0.2, "the units add to it")])
def test_the_verdict_sets_the_best_row_beside_the_simpler_method_and_says_which_wins(simpler,
                                                                                    says):
    """The quadratic tail alone (PAPER-NOTES 38): never the best EMRAN row, always named beside
    it; a tie goes to the simpler method."""
    rows = {**_rows(0.05, 0.08, 0.1), "tail alone": {"kind": "simpler", "test_nmse": simpler}}
    text = verdict("S", "recorded", rows)
    assert "**EMRAN** test nMSE 0.05" in text
    assert text.endswith(f"tail alone {simpler:.3g} ({says}).")


def test_the_verdicts_open_with_how_often_the_simpler_method_is_as_good():
    def rows(ours, simpler, us):
        return {"EMRAN": {"kind": "ours", "test_nmse": ours, "us_per_sample": us},
                "tail alone": {"kind": "simpler", "test_nmse": simpler, "us_per_sample": 10.0}}
    results = {"A": {"recorded": rows(0.03, 0.02, 40.0), "shuffled": rows(0.03, 0.04, 20.0)},
               "B": {"recorded": rows(0.05, 0.05, 30.0)}}
    (line,) = robot_data.simpler_summary(results)
    assert line.startswith("- **A simpler method is as good on 2 of 3 streams:**")
    assert "costs 3x its time a sample (median)" in line
    assert robot_data.simpler_summary({"A": {"recorded": _rows(0.05, 0.08, 0.1)}}) == []


def test_a_told_row_is_not_set_beside_the_simpler_method():
    rows = {**_rows(0.4, 0.08, 0.1), "EMRAN told": {"kind": "told", "test_nmse": 0.05},
            "tail alone": {"kind": "simpler", "test_nmse": 0.06}}
    assert "tail alone" not in verdict("S", "recorded", rows, kind="told")
    assert "tail alone 0.06" in verdict("S", "recorded", rows)


def test_the_tail_alone_row_grows_no_unit_and_is_the_trajectory_presets_quadratic_tail():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, (300, 2))
    Y = np.c_[X[:, 0] * X[:, 1], np.sin(3 * X[:, 0])]
    stream = held_out("s", X, Y)
    rows = {name: make() for name, kind, make in robot_data.roster(stream, None, peers=False)
            if kind == "simpler"}
    assert list(rows) == ["the quadratic tail alone (no units), one per joint"]
    model = rows["the quadratic tail alone (no units), one per joint"]
    model.learn_many(X, Y)
    assert [net.n_neurons for net in model.nets] == [0, 0]
    assert [net.config.tail_degree for net in model.nets] == [2, 2]
    # the product x0 x1 is one of its features (a linear map of x explains none of it): in
    # one pass, all but the prior's shrinkage of it
    residual = model.nets[0].predict_many(X)[:, 0] - Y[:, 0]
    assert np.mean(residual**2) < 0.1 * np.var(Y[:, 0])


def test_only_a_stream_that_changes_has_the_told_row():
    X = np.zeros((50, 2))
    kinds = [[kind for _, kind, _ in robot_data.roster(stream, None, peers=False)]
             for stream in (held_out("s", X, X), held_out("s", X, X, change=25))]
    assert "told" not in kinds[0] and kinds[1].count("told") == 1


@pytest.mark.skipif(not installed("sklearn"), reason="the batch floors need scikit-learn")
def test_on_a_linear_map_the_linear_floor_is_exact_and_every_row_is_scored():
    """A stream whose torques are a linear map of the inputs: the batch linear floor fits it
    to the noise, and every learner of the roster runs the protocol to a finite score."""
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (400, 3))
    Y = X @ np.array([[1.0, -2.0], [0.5, 0.0], [0.0, 3.0]]) * 50.0 + 7.0
    rows = robot_data.evaluate(held_out("linear", X, Y))
    assert rows["linear ridge (batch floor)"]["test_nmse"] < 1e-6
    for name, row in rows.items():
        assert math.isfinite(row["test_nmse"]), name
        if row["kind"] != "batch":
            assert row["us_per_sample"] > 0, name
    # the tail learns a linear map in one pass whatever the units
    assert rows["EMRAN online, one net"]["test_nmse"] < 0.05
    assert rows["EMRAN online, one net, raw units"]["test_nmse"] < 0.05


@pytest.mark.skipif(not installed("pinocchio"), reason="the robots extra")
def test_the_pinocchio_stream_is_the_rigid_body_model_and_the_payload_changes_it_midway(
        monkeypatch):
    """Without noise, tau = B qdd + C qd + G + F_v qd of the robot's own model (computed by
    other Pinocchio calls than the stream's RNEA; F_v the joints' viscous friction, not the
    motors' back-EMF); with the payload change, the training rows before the middle are the
    same, the first after it differs, and the test rows are exactly the held-out rows after
    it."""
    from emran.robots import load
    from emran.robots.pinocchio_model import PinocchioModel

    monkeypatch.setattr(robot_data, "NOISE", dict.fromkeys(robot_data.NOISE, 0.0))
    plain = robot_data.pinocchio_stream("puma560", references=1)
    arm = load("puma560")
    model = PinocchioModel(arm)
    n = model.n_joints
    viscous = np.array(arm.actuation.viscous_damping)
    for k in (0, 100, 1000):
        q, qd, qdd = plain.X[k, :n], plain.X[k, n:2 * n], plain.X[k, 2 * n:]
        tau = (model.inertia(q) @ qdd + model.coriolis(q, qd) @ qd + model.gravity(q)
               + viscous * qd)
        np.testing.assert_allclose(plain.Y[k], tau, rtol=1e-9, atol=1e-9)
    changed = robot_data.pinocchio_stream("puma560", payload_change=True, references=1)
    total = plain.X.shape[0] + plain.X_test.shape[0]
    middle = total // 2
    before = sum(1 for k in range(middle) if k % HOLD_OUT != HOLD_OUT - 1)
    np.testing.assert_array_equal(changed.X, plain.X)
    np.testing.assert_array_equal(changed.Y[:before], plain.Y[:before])
    assert np.abs(changed.Y[before] - plain.Y[before]).max() > 1e-3
    late = (np.arange(total) % HOLD_OUT == HOLD_OUT - 1) & (np.arange(total) >= middle)
    np.testing.assert_array_equal(changed.X_test, plain.X_test[-late.sum():])
    assert 0 < changed.X_test.shape[0] < plain.X_test.shape[0]


def test_the_section_opens_with_its_verdicts(monkeypatch):
    """run() computes one verdict per stream and puts them first."""
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (300, 2))
    stream = held_out("toy", X, np.c_[np.sin(3 * X[:, 0]), X[:, 1]])
    monkeypatch.setattr(robot_data, "streams", lambda quick, path: [stream, stream.shuffled()])
    section = robot_data.run(quick=True)
    assert section.text.startswith("### Verdicts")
    assert section.text.count("- toy, ") == 2
    assert set(section.data["toy"]) == {"recorded", "shuffled"}
