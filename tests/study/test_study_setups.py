"""Every robot runs through a setup (emran.study.setups): the 2-link arms with the paper's
definitions, the others with RobotSetup's rules; both answer the run core's questions alike,
and the run core reads the registry, not the kind of robot."""

import numpy as np
import pytest

from emran.robots import BUILT_IN_ROBOTS, TWO_LINK_ARMS, NominalModel
from emran.study import setups
from emran.study.closed_loop import DT
from emran.study.paper_arm import PaperArmSetup, paper_controller
from emran.study.robot_setup import RobotSetup
from emran.study.run import RunSpec, joint_count
from emran.study.scenarios import paper_scenarios, sector_bounds
from emran.trajectory import paper_reference

QUESTIONS = ("plant_params", "model", "scenarios", "voltage_limit", "input_limit", "workspace",
             "n_joints", "sector", "sector_for", "test_reference", "training_reference",
             "online_network", "spec_controller", "settings", "PLANTS", "DEFAULT_PLANT",
             "FIXED_GAINS", "PER_JOINT_SURFACE", "LIBRARIES")


def test_each_built_in_robot_has_the_setup_of_its_kind_and_an_unknown_one_is_named():
    for name in BUILT_IN_ROBOTS:
        expected = PaperArmSetup if name in TWO_LINK_ARMS else RobotSetup
        assert setups.setup_class(name) is expected, name
    with pytest.raises(ValueError, match=r"^robot: expected one of .*, got 'r2d2'"):
        setups.setup_class("r2d2")


@pytest.mark.parametrize("robot", ["ericc_like", "puma560"])
def test_both_setups_answer_the_run_cores_questions(robot):
    setup = setups.setup_for(robot)
    missing = [q for q in QUESTIONS if not hasattr(setup, q)]
    assert not missing
    n = joint_count(robot)
    assert setup.n_joints == n and setup.voltage_limit.shape == (n,)
    assert set(setup.scenarios) == {"no_payload", "payload", "disturbance"}
    assert setup.DEFAULT_PLANT in setup.PLANTS
    reference = setup.test_reference(1.0)
    assert reference.q.shape[1] == n
    assert setup.sector("payload").g_min > 0


def test_the_paper_arms_setup_is_the_papers_definitions():
    setup = PaperArmSetup("ericc_like")
    params = TWO_LINK_ARMS["ericc_like"]()
    model = NominalModel(params)
    for name, scenario in paper_scenarios(params).items():
        assert setup.scenarios[name] == scenario.uncertainty
        assert setup.sector(name) == sector_bounds(model, scenario.uncertainty, DT)
    np.testing.assert_array_equal(setup.voltage_limit, [params.voltage_limit] * 2)
    np.testing.assert_array_equal(setup.input_limit,
                                  [params.voltage_limit / params.amplifier_gain] * 2)
    np.testing.assert_array_equal(setup.test_reference(5.0).q, paper_reference(DT, 5.0).q)
    with pytest.raises(ValueError, match="^name: expected one of"):
        PaperArmSetup("puma560")


def test_a_spec_is_checked_against_the_setup_the_registry_gives(monkeypatch):
    class AnalyticOnly(PaperArmSetup):
        PLANTS = ("analytic",)
        FIXED_GAINS = ("PID",)

    monkeypatch.setitem(setups.SETUPS, "siciliano", AnalyticOnly)
    with pytest.raises(ValueError, match=r"^plant: 'siciliano' runs on analytic, got 'mujoco'"):
        RunSpec("SMC", robot="siciliano", plant="mujoco")
    with pytest.raises(ValueError, match="the PID takes its gains from the robot"):
        RunSpec("PID", {"scale": 2.0}, robot="siciliano", plant="analytic")
    RunSpec("PID", robot="siciliano", plant="analytic")  # its own gains: accepted


def test_the_paper_controllers_are_their_kinds_with_the_papers_settings():
    arm = setups.setup_for("ericc_like")
    bounds, limit = arm.sector("payload"), arm.voltage_limit
    retuned = paper_controller("PID (retuned)", arm.model, bounds, limit, pid_scale=3.0)
    paper = paper_controller("PID", arm.model, bounds, limit)
    np.testing.assert_allclose(retuned.kp, 3.0 * paper.kp)
    np.testing.assert_allclose(paper.kp, [50.0, 30.0])  # Table IV
    law = paper_controller("SMC", arm.model, bounds, limit)
    assert law.alpha == 0.95 and law.estimator is None  # Table II
    with pytest.raises(ValueError, match="pid_scale: required"):
        paper_controller("PID (retuned)", arm.model, bounds, limit)
    with pytest.raises(ValueError, match="estimator: 'NN-SMC \\(cold start\\)' needs one"):
        paper_controller("NN-SMC (cold start)", arm.model, bounds, limit)
    with pytest.raises(ValueError, match="estimator: 'TDE-SMC' needs none"):
        paper_controller("TDE-SMC", arm.model, bounds, limit, estimator=object())
