"""The run core and the sweep on an n-joint robot (the Puma 560: MuJoCo truth, Pinocchio
nominal model, through simulate()): a tiny sweep's rows, its draws, its store, its refusals."""

import json
import math

import numpy as np
import pytest

from emran.metrics import iae
from emran.study.robot_setup import RobotSetup
from emran.study.run import RunSpec, execute, row_columns
from emran.sweep import load_spec
from emran.sweep.engine import run_serial
from emran.sweep.store import ResultStore
from emran.trajectory import joint_space_reference

TINY = {
    "draws": 2, "seed": 3, "duration": 0.5, "plant": "mujoco", "robots": ["puma560"],
    "controllers": [{"name": "SMC"}, {"name": "PID"},
                    {"name": "NN-SMC", "settings": {"training_runs": 0}}],
    "uncertainty": {"mass_error": {"uniform": [-0.1, 0.1]}},
    "scenarios": {"no_payload": {},
                  "disturbance": {"uncertainty": {
                      "disturbance_amplitude": {"uniform": [0.05, 0.1]},
                      "disturbance_frequency": {"fixed": 0.5}}}},
}


@pytest.fixture(scope="module")
def rows():
    return run_serial(load_spec(TINY).expand())


def test_a_tiny_puma_sweep_gives_six_joint_rows_on_its_draws(rows):
    assert len(rows) == 2 * 2 * 3  # draws x scenarios x controllers
    for row in rows:
        assert list(row) == row_columns(6) and row["n_joints"] == 6 and row["finite"]
        assert all(math.isfinite(row[f"iae_{j}"]) and row[f"iae_{j}"] > 0 for j in range(1, 7))
        assert row["iae"] == pytest.approx(sum(row[f"iae_{j}"] for j in range(1, 7)))
        truth = json.loads(row["truth"])
        assert len(truth["mass_error"]) == 6
        assert all(-0.1 <= e <= 0.1 for e in truth["mass_error"])
        if row["scenario"] == "disturbance":
            # 5 % to 10 % of the Puma's 10 V input limit on each of the six joints
            assert all(0.5 <= a <= 1.0 for a in truth["disturbance_amplitude"][0])
    # each draw has its own errors, the same for every controller of the cell (paired)
    cells = {(r["scenario"], r["draw"]): r["truth"] for r in rows}
    assert len(set(cells.values())) == 4
    assert all(r["truth"] == cells[r["scenario"], r["draw"]] for r in rows)
    # its network learned during the run: its estimate changed the loop of the same law
    # without one, and under the disturbance it grew (with the shipped thresholds a small
    # n leaves it without neurons, its filter learning the bias a0 of (1))
    smc = {(r["scenario"], r["draw"]): r["iae"] for r in rows if r["controller"] == "SMC"}
    nn = [r for r in rows if r["controller"] == "NN-SMC"]
    assert all(r["iae"] != smc[r["scenario"], r["draw"]] for r in nn)
    assert all(r["neurons_max"] >= 1 for r in nn if r["scenario"] == "disturbance")


def test_the_row_is_the_robot_setups_own_run():
    """The run core's Puma row against RobotSetup.run, the n-joint reproduction's path."""
    spec = RunSpec("SMC", robot="puma560", plant="mujoco", scenario="payload", duration=0.5,
                   seed=4)
    row = execute(spec)
    setup = RobotSetup("puma560")
    ref = joint_space_reference(setup.robot.home, setup.robot.q_limits, 0.01, 0.5)
    result = setup.run(setup.controller("SMC", "payload"), "payload", 4, ref)
    expected = iae(result.tracking_error, 0.01)
    np.testing.assert_allclose([row[f"iae_{j + 1}"] for j in range(6)], expected, rtol=1e-12)


def test_store_keeps_every_column_of_a_chunk_that_mixes_robots(rows, tmp_path):
    two_link = execute(RunSpec("SMC", duration=0.5))
    store = ResultStore(tmp_path)
    store.create({"spec": {"source": "mixed"}})
    store.write([two_link, rows[0]])
    frame = store.read().set_index("robot")
    assert frame.loc["puma560", "iae_6"] == rows[0]["iae_6"]
    assert np.isnan(frame.loc["ericc_like", "iae_6"])
    assert frame.loc["ericc_like", "iae_2"] == two_link["iae_2"]


@pytest.mark.parametrize("change, message", [
    ({"plant": "analytic"}, "plant: 'puma560' runs on mujoco, got 'analytic'"),
    ({"controller": "PID", "settings": {"scale": 2.0}}, "takes its gains from the robot"),
    ({"truth": {"mass_error": (0.1, 0.1)}}, "mass_error"),
    ({"robot": "puma561"}, "robot: expected one of"),
])
def test_bad_n_joint_specs_are_refused_before_any_run(change, message):
    fields = {"controller": "SMC", "robot": "puma560", "plant": "mujoco", **change}
    with pytest.raises(ValueError, match=message):
        RunSpec(**fields)


def test_a_sweep_spec_with_an_n_joint_robot_on_the_analytic_plant_is_refused():
    with pytest.raises(ValueError, match=r"robots\[0\]: plant: 'puma560' runs on mujoco"):
        load_spec({**TINY, "plant": "analytic"})


def test_the_puma_example_spec_expands_to_six_joint_runs():
    from pathlib import Path

    spec = load_spec(Path(__file__).parents[2] / "examples" / "sweep_puma560.toml")
    runs = spec.expand(1)
    assert {r.robot for r in runs} == {"puma560"} and len(runs) == 3 * 5
    assert all(len(dict(r.truth)["mass_error"]) == 6 for r in runs)
