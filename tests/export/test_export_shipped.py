"""Every sliding mode controller `emran reproduce` ships, of both passes (the paper's settings
and the equal-budget tuned ones, with the guard, the noise filter and the gate each was tuned
with), exports with `emran export --from`, builds, and runs as the Python runs it: 60 s of the
paper's reference with the 2 kg payload, every voltage equal to 1e-12 of U_M."""

import json

import numpy as np
import pytest

from emran.cli import main
from emran.control import GuardedEstimator
from emran.export.deployable import c_estimator
from emran.export.settings import ControllerSettings
from emran.robots import AnalyticPlant, ArmParameters
from emran.study.paper_setup import PaperSetup
from emran.trajectory import paper_reference
from exported import attach

pytestmark = pytest.mark.slow  # every shipped controller compiled: the long tier

DT = 0.01
RTOL = 1e-12


@pytest.fixture(scope="module")
def shipped(quick_run):
    assert quick_run.code == 0
    return quick_run.out, quick_run.deployable


def test_every_shipped_sliding_mode_controller_is_exportable(shipped):
    out, _ = shipped
    manifest = json.loads((out / "controllers" / "controllers.json").read_text())
    refused = {(p, n): e["not_exportable"] for p, entries in manifest["controllers"].items()
               for n, e in entries.items() if "not_exportable" in e}
    # only the controllers that are not the sliding mode law (27)-(33) stay behind
    assert refused and all("sliding mode law (27)-(33) only" in r for r in refused.values())
    assert {n for _, n in refused} == {"PID", "Boundary-layer SMC", "Computed torque"}
    tuned = manifest["controllers"]["tuned"]
    # the shipped NN-SMC: its network behind the guard, under the time-delay prior
    assert tuned["NN-SMC"] == {**tuned["NN-SMC"], "estimator": "tde+nn", "guarded": True}
    assert any(e.get("guarded") is False for e in manifest["controllers"]["paper"].values())


SLIDING_MODE = ("SMC", "TDE-SMC", "NN-SMC", "EKF-EMRAN SMC", "TDE+NN-SMC")
"""The sliding mode controllers of both passes (the shipped settings' names)."""


def _guard(estimator):
    """The GuardedEstimator inside ``estimator`` (behind the time-delay prior), or None."""
    inner = getattr(estimator, "estimator", None)
    return inner if isinstance(inner, GuardedEstimator) else (
        estimator if isinstance(estimator, GuardedEstimator) else None)


@pytest.mark.parametrize("pass_name", ["paper", "tuned"])
@pytest.mark.parametrize("name", SLIDING_MODE)
def test_exported_controller_runs_as_the_python_one(shipped, tmp_path, pass_name, name):
    out, deployable = shipped
    python, _ = deployable[pass_name][name]
    kind, guarded, network = c_estimator(python)
    folder = tmp_path / "controller"
    assert main(["export", "--from", str(out), "--controller", name, "--pass", pass_name,
                 "--out", str(folder)]) == 0
    _, c_net, c_ctrl = attach(folder, tmp_path, network.config if network else None)
    assert bool(c_ctrl.struct.set.guarded) == guarded
    setup = PaperSetup("analytic", quick=True)
    truth = setup.scenarios["payload"].uncertainty
    assert truth.payload_mass == 2.0
    plant = AnalyticPlant(ArmParameters.ericc_like(), truth, dt=DT, seed=7)
    ref = paper_reference(DT)
    m = plant.reset(ref.q[0], ref.qd[0])
    limit = float(np.max(python.voltage_limit))
    guard = _guard(python.estimator)
    assert (guard is not None) == guarded
    worst, trusted = 0.0, 0
    for k in range(len(ref.q) - 2):
        u = python.step(m.q, m.qd, ref.q[k : k + 3], ref.qd[k : k + 3])
        f, g = python.model.f_and_g(m.q, m.qd)
        u_c = c_ctrl.step(m.q, m.qd, ref.q[k : k + 3], f, g)
        worst = max(worst, float(np.max(np.abs(u_c - u))))
        trusted += guard is not None and guard.trusted
        m = plant.step(u)
    assert k + 1 == 5998  # 60 s at 100 Hz
    assert worst <= RTOL * limit, f"{pass_name} {name}: largest voltage gap {worst:.3g} V"
    if network is not None:  # the learner went on learning in both, identically
        assert c_net.n_neurons == network.n_neurons
        np.testing.assert_allclose(c_net.predict_one(np.full(6, 0.1)),
                                   network.predict_one(np.full(6, 0.1)), rtol=1e-9, atol=1e-12)
    if guard is not None:  # the guard kept the same record
        np.testing.assert_allclose(c_ctrl.struct.guard[:5], guard.state, rtol=1e-9, atol=0)
    print(f"{pass_name} {name}: {kind}, guarded {guarded}, gap {worst:.2e} V, trusted "
          f"{trusted} samples, {network.n_neurons if network else 0} neurons")


def test_the_puma_nn_smc_exports_and_runs_as_the_python_one(tmp_path):
    """The shipped NN-SMC on the Puma 560 (6 joints: the guard and the prior for n joints, the
    C's Gaussian elimination against LAPACK): trained, exported, 60 s beside the Python on the
    MuJoCo truth with the rated payload."""
    from emran.robots import RobotPlant
    from emran.study.robot_setup import RobotSetup
    from emran.trajectory import joint_space_reference

    setup = RobotSetup("puma560", quick=True)
    python = setup.controller("NN-SMC", "payload", {"AEKF": setup.train(0, runs=1)}, 0)
    kind, guarded, network = c_estimator(python)
    assert (kind, guarded, network.n_outputs) == ("tde+nn", True, 6)
    network.save(tmp_path / "net.npz")
    (tmp_path / "smc.json").write_text(ControllerSettings.from_controller(
        python, setup.bounds["payload"], kind, guarded).to_json())
    folder = tmp_path / "controller"
    assert main(["export", "--network", str(tmp_path / "net.npz"), "--settings",
                 str(tmp_path / "smc.json"), "--out", str(folder)]) == 0
    _, c_net, c_ctrl = attach(folder, tmp_path, network.config)
    plant = RobotPlant(setup.robot, setup.scenarios["payload"], dt=DT, seed=7)
    ref = joint_space_reference(setup.robot.home, setup.robot.q_limits, DT, 60.0)
    m = plant.reset(ref.q[0], ref.qd[0])
    worst, steps = 0.0, 0
    for k in range(len(ref.q) - 2):
        u = python.step(m.q, m.qd, ref.q[k : k + 3], ref.qd[k : k + 3])
        f, g = python.model.f_and_g(m.q, m.qd)
        u_c = c_ctrl.step(m.q, m.qd, ref.q[k : k + 3], f, g)
        worst, steps = max(worst, float(np.max(np.abs(u_c - u)))), steps + 1
        m = plant.step(u)
    assert steps == 5998
    print(f"Puma NN-SMC: gap {worst:.2e} V, {network.n_neurons} neurons")
    assert worst <= RTOL * float(np.max(python.voltage_limit))
    np.testing.assert_allclose(c_ctrl.struct.guard[:9], python.estimator.estimator.state,
                               rtol=1e-9, atol=1e-15)
