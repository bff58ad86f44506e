"""The compiled closed loop against simulate() on the same run: every sample within 1e-9."""

import numpy as np
import pytest

from emran.study import run
from emran.study.closed_loop import DT, run_closed_loop
from emran.study.compiled import compiled_supported, simulate_compiled
from emran.study.run import RunSpec, prepare

SERIES = ("q", "qd", "q_measured", "qd_measured", "u", "sigma_tilde", "n", "n_hat")


@pytest.mark.parametrize("controller, scenario, truth, seed", [
    ("SMC", "no_payload", {}, 0),
    ("TDE-SMC", "no_payload", {"mass_error": (0.1, -0.05), "coulomb_friction": (0.4, 0.1)}, 3),
    ("SMC", "payload", {"payload_mass": 2.5, "payload_time": 2.345}, 1),
    ("TDE-SMC", "payload", {"payload_time": 0.5, "payload_drop_time": 2.0}, 4),
    ("TDE-SMC", "disturbance", {"armature_inductance": 1e-3, "position_noise": 0.0}, 7),
    ("TDE-SMC", "payload", {"velocity_noise": 0.0, "velocity_resolution": 0.0}, 2),
])
def test_compiled_loop_gives_the_samples_of_simulate(controller, scenario, truth, seed):
    spec = RunSpec(controller, scenario=scenario, truth=truth, duration=4.0, seed=seed)
    params, unc, ctrl, ref = prepare(spec)
    assert compiled_supported("analytic", ctrl)
    expected = run_closed_loop(ctrl, "analytic", params, unc, seed, ref)
    params, unc, ctrl, ref = prepare(spec)
    got = simulate_compiled(params, unc, seed, ctrl, ref, DT)
    for name in SERIES:
        np.testing.assert_allclose(getattr(got, name), getattr(expected, name), rtol=0,
                                   atol=1e-9, err_msg=name)
    assert np.array_equal(got.inside, expected.inside)
    assert np.array_equal(got.time, expected.time)


def test_other_controllers_and_plants_take_simulate():
    for name in ("NN-SMC", "TDE+NN-SMC", "PID", "boundary-layer SMC"):
        spec = RunSpec(name, {"training_runs": 0} if "NN" in name else {}, duration=1.0)
        assert not compiled_supported("analytic", prepare(spec)[2])
    assert not compiled_supported("mujoco", prepare(RunSpec("SMC", duration=1.0))[2])
    with pytest.raises(ValueError, match="controller: the compiled loop"):
        spec = RunSpec("PID", duration=1.0)
        params, unc, ctrl, ref = prepare(spec)
        simulate_compiled(params, unc, 0, ctrl, ref, DT)


def test_a_run_that_leaves_the_finite_numbers_gives_a_row_not_an_error(monkeypatch):
    def diverge(spec):
        raise ValueError("q must be finite")

    monkeypatch.setattr(run, "simulate_spec", diverge)
    row = run.execute(RunSpec("SMC", duration=1.0))
    assert list(row) == run.row_columns(2)
    assert row["finite"] is False and row["iae"] == np.inf and row["iae_2"] == np.inf
