"""The closed-loop and controller benchmark cases run in quick mode: structure only, no timing."""

import json
import math

import pytest

from emran.bench import closed_loop, controllers
from emran.bench._timing import Section


@pytest.fixture(scope="module")
def closed_loop_section():
    return closed_loop.run(quick=True, peers=False)


@pytest.fixture(scope="module")
def figure_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("figures")


@pytest.fixture(scope="module")
def controllers_section(figure_dir):
    return controllers.run(quick=True, peers=False, figure_dir=figure_dir)


def test_closed_loop_reports_every_controller_plant_and_part(closed_loop_section):
    section = closed_loop_section
    assert isinstance(section, Section)
    data = section.data
    assert set(data["loop"]) == set(closed_loop.CONTROLLERS)
    for loop in data["loop"].values():
        for kind in ("analytic", "mujoco"):
            median, low, high = loop[kind]["us_per_step"]
            assert 0 < low <= median <= high
    for part in ("plant (analytic)", "plant (mujoco)", "nominal f + g", "reference window"):
        assert data["parts"][part][0] > 0
    assert data["parts"]["NN-SMC"]["estimator"][0] > 0
    assert isinstance(data["neurons"], int) and data["neurons"] >= 0
    assert "Targets" in section.text and "cProfile" in section.text
    json.dumps(data, default=str)


def test_controllers_section_has_every_controller_scenario_and_sweep(controllers_section):
    section = controllers_section
    data = section.data
    for scenario in ("no_payload", "payload", "disturbance"):
        for name in ("NN-SMC", "TDE-SMC", "TDE+NN-SMC", "SMC", "computed torque",
                     "boundary-layer SMC", "PID"):
            cell = data["table"][f"{name}/{scenario}"]
            assert len(cell["iae"]) == 2 and all(math.isfinite(v) for v in cell["iae"])
            assert len(cell["tv"]) == 2 and cell["us_per_step"] > 0
    assert set(data["sweeps"]) == {"noise", "speed", "disturbance"}
    for sweep in data["sweeps"].values():
        assert len(sweep["values"]) >= 2
        for name in controllers.SWEPT:
            assert len(sweep["iae"][name]) == len(sweep["values"])
    chosen = data["tuning"]["chosen"]
    assert chosen["computed torque"] in (5.0, 20.0)
    assert "Findings" in section.text and "Tuning" in section.text
    json.dumps(data, default=str)


def test_quick_mode_writes_no_figure(controllers_section, figure_dir):
    assert "png" not in controllers_section.text
    assert not any(figure_dir.iterdir())
