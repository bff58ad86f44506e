"""The closed-loop and controller benchmark cases run in quick mode: structure only, no timing."""

import json
import math

import numpy as np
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
        for name in ("NN-SMC", "TDE-SMC", "TDE+NN-SMC", "SMC", "Computed torque",
                     "Boundary-layer SMC", "PID"):
            cell = data["table"][f"{name}/{scenario}"]
            assert len(cell["iae"]) == 2 and all(math.isfinite(v) for v in cell["iae"])
            assert len(cell["tv"]) == 2 and cell["us_per_step"] > 0
    assert set(data["sweeps"]) == {"noise", "speed", "disturbance"}
    for sweep in data["sweeps"].values():
        assert len(sweep["values"]) >= 2
        for name in controllers.SWEPT:
            assert len(sweep["iae"][name]) == len(sweep["values"])
    chosen = data["tuning"]["chosen"]
    assert chosen["Computed torque"] in (5.0, 20.0)
    assert "Findings" in section.text and "Tuning" in section.text
    json.dumps(data, default=str)


def test_quick_mode_writes_no_figure(controllers_section, figure_dir):
    assert "png" not in controllers_section.text
    assert not any(figure_dir.iterdir())


def test_the_gridded_controllers_are_the_registered_ones_at_their_grid_point():
    """The computed torque at omega is critically damped (Kp = omega^2, Kd = 2 omega) and the
    boundary-layer SMC at (Lambda_c, K / phi) has its layer phi = K / (K / phi), both built by
    the registry, as the tuner and the sweeps build them."""
    arm = controllers.Arm.paper(duration=1.0, coarse_bounds=True)
    bounds = arm.bounds(arm.scenarios["no_payload"].uncertainty)
    tuned = {"Computed torque": 7.0, "Boundary-layer SMC": (20.0, 160.0)}
    ct = controllers.build("Computed torque", arm, bounds, {}, tuned)
    assert np.array_equal(ct.kp, [49.0, 49.0]) and np.array_equal(ct.kd, [14.0, 14.0])
    bl = controllers.build("Boundary-layer SMC", arm, bounds, {}, tuned)
    gain = bounds.rho_f + bounds.rho_g * math.sqrt(2) * bounds.voltage_limit
    assert np.array_equal(bl.lambda_c, [20.0, 20.0])
    assert np.allclose(bl.gain, gain, rtol=1e-15)
    assert np.allclose(bl.boundary_layer, gain / 160.0, rtol=1e-15)
