"""The run core on n-joint robots: every controller closes the loop on the Puma 560 and the Panda
(MuJoCo truth, Pinocchio nominal), and the findings are computed from the results."""

import json

import numpy as np
import pytest

from emran.cli import main
from emran.control import DelayResidualEstimator, GuardedEstimator
from emran.experiments.robot_arm import robot_findings, robot_report, write_robot_outputs
from emran.study.robot_setup import CONTROLLERS, SCENARIOS, RobotSetup, acceleration_gains
from emran.trajectory import joint_space_reference

HORIZON = 3.0


@pytest.fixture(scope="module", params=["puma560", "panda"])
def setup(request):
    return RobotSetup(request.param, quick=True)


def test_every_controller_tracks_the_first_seconds(setup):
    reference = joint_space_reference(setup.robot.home, setup.robot.q_limits, 0.01, HORIZON)
    networks = {"AEKF": setup.new_network(0), "TDE+AEKF": setup.new_network(1)}
    moved = np.abs(reference.q - reference.q[0]).max()
    assert moved > np.radians(5.0)
    for name in CONTROLLERS:
        result = setup.run(setup.controller(name, "payload", networks, 0), "payload", 0,
                           reference)
        error = np.abs(result.tracking_error).max()
        # bounded: every controller keeps the error below the reference's own excursion
        assert np.isfinite(error) and error < moved, name
        assert np.all(np.abs(result.u) <= setup.limit + 1e-12), name
    # the shipped NN-SMC's estimate, as on the 2-link arm: its network behind the guard,
    # under the time-delay prior (PAPER-NOTES 24, 25), on the n joints
    nn = setup.controller("NN-SMC", "no_payload", networks, 0)
    assert isinstance(nn.estimator, DelayResidualEstimator)
    guard = nn.estimator.estimator
    assert isinstance(guard, GuardedEstimator) and guard.n_outputs == setup.n
    assert guard.estimator.n_inputs == 3 * setup.n
    assert guard.estimator is not networks["AEKF"]  # a copy: every run starts the same


def test_the_networks_learn_under_the_estimate_they_serve(setup):
    """Training wraps the network in the estimate it will serve; in a run the guard's range m
    is that of the targets the network learned, the residuals n(k-1) - n(k-2) the time-delay
    estimate leaves (PAPER-NOTES 24), not n itself."""
    net = setup.train(0, runs=1, duration=2.0)
    assert np.any(net.bias != 0.0)  # it learned
    controller = setup.controller("NN-SMC", "no_payload", {"AEKF": net}, 0)
    result = setup.run(controller, "no_payload", 0,
                       joint_space_reference(setup.robot.home, setup.robot.q_limits, 0.01, 2.0))
    n_meas = np.nan_to_num(np.asarray(result.n))  # n(-1) := 0 at the first sample
    guard = controller.estimator.estimator
    residual = np.abs(np.diff(n_meas, axis=0)).max(axis=0)
    np.testing.assert_allclose(guard.bound, residual, rtol=1e-12)


def test_scenarios_differ_from_the_nominal_as_stated(setup):
    scenarios = setup.scenarios
    assert scenarios["no_payload"].payload_mass == 0.0
    assert scenarios["payload"].payload_mass > 0.0
    assert scenarios["disturbance"].has_disturbance
    amplitude = np.array(scenarios["disturbance"].disturbance_amplitude)
    assert amplitude[0] == pytest.approx(0.10 * setup.limit)
    # the payload widens the sector (more uncertainty to cover)
    assert setup.bounds["payload"].rho_f > setup.bounds["no_payload"].rho_f


def test_acceleration_gains_give_table_iv_on_a_unit_arm():
    class Unit:
        def g(self, q):
            return np.eye(2) * 10.3

    gains = acceleration_gains(Unit(), np.zeros(2))
    # g_jj equal to Table II's g_min: Table IV's mean gains come back unchanged
    assert gains["kp"] == pytest.approx([40.0, 40.0])
    assert gains["kd"] == pytest.approx([1.4015, 1.4015])


def _results(nn, tde, smc):
    cell = {name: {"mean": [v, v], "std": [0.0, 0.0]}
            for name, v in (("NN-SMC", nn), ("TDE-SMC", tde), ("SMC", smc), ("PID", 9.0))}
    return {"robot": "x", "joints": ["a", "b"], "actuation": "torque", "source": "s",
            "quick": True, "seeds": [0], "payload_kg": 1.0, "controllers": list(cell),
            "iae": {sc: cell for sc in SCENARIOS}}


def test_findings_put_the_unfavourable_cells_first_and_name_the_best():
    results = _results(nn=2.0, tde=1.0, smc=4.0)
    lines = robot_findings(results)
    assert lines[0].startswith("- no_payload: NN-SMC / TDE-SMC = 2.000")
    assert "does not pay off" in lines[0] and "pays off" in lines[3]
    assert lines[-2].startswith("- disturbance: best TDE-SMC (1 deg*s), then NN-SMC")
    assert lines[-1] == "  - best per joint: a TDE-SMC, b TDE-SMC"
    results["findings"] = lines
    assert "## Findings" in robot_report(results)


def test_outputs_keep_a_diverged_cell_as_null_and_the_report_beside(tmp_path):
    results = _results(nn=2.0, tde=1.0, smc=float("inf"))
    results["iae"]["payload"] = {**results["iae"]["payload"],
                                 "SMC": {"mean": [float("nan"), 3.0]}}
    report = write_robot_outputs(results, tmp_path)
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["iae"]["payload"]["SMC"]["mean"] == [None, 3.0]
    assert saved["iae"]["no_payload"]["SMC"]["mean"] == [None, None]
    assert saved["iae"]["no_payload"]["TDE-SMC"]["mean"] == [1.0, 1.0]
    assert (tmp_path / "report.md").read_text() == report
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md", "results.json"]


def test_cli_lists_the_robots_and_refuses_an_unknown_one(capsys, tmp_path):
    assert main(["robots"]) == 0
    listed = capsys.readouterr().out
    for name, joints, kind in (("puma560", 6, "voltage"), ("panda", 7, "torque"),
                               ("ur5", 6, "torque")):
        line = next(row for row in listed.splitlines() if row.startswith(name))
        assert f" {joints} " in line and kind in line
    with pytest.raises(SystemExit) as stop:  # argparse's choices: exit 2 with one line
        main(["reproduce", "--robot", "abb", "--out", str(tmp_path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'abb'" in err and "puma560" in err and err.count("\n") == 1


def test_a_two_link_setup_runs_on_its_analytic_implementation():
    """The 2-link robots are Robots like the others; their setup picks the analytic model and
    plant (emran.robots.implementation) and builds every controller the same way."""
    from emran.robots import AnalyticPlant, NominalModel
    from emran.robots.implementation import truth_plant

    two_link = RobotSetup("ericc_like", quick=True)
    assert type(two_link.model) is NominalModel
    assert type(truth_plant(two_link.robot)) is AnalyticPlant
    reference = joint_space_reference(two_link.robot.home, two_link.robot.q_limits, 0.01, 2.0)
    moved = np.abs(reference.q - reference.q[0]).max()
    for name in ("TDE-SMC", "PID", "Boundary-layer SMC"):
        result = two_link.run(two_link.controller(name, "no_payload"), "no_payload", 0,
                              reference)
        assert np.abs(result.tracking_error).max() < moved, name
