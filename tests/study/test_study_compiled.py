"""The compiled closed loop against simulate() on the same run: every sample within 1e-9."""

from types import SimpleNamespace

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.sim import network_of
from emran.study import run
from emran.study.closed_loop import DT, run_closed_loop
from emran.study.compiled import compiled_supported, simulate_compiled
from emran.study.controllers import sliding_mode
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


def _saved_state(network, path):
    """Every array of the learner's saved format (its whole state)."""
    network.save(path)
    with np.load(path) as archive:
        return {name: archive[name] for name in archive.files}


def _same_run(got, expected):
    for name in SERIES:
        np.testing.assert_allclose(getattr(got, name), getattr(expected, name), rtol=0,
                                   atol=1e-9, err_msg=name)
    assert np.array_equal(got.inside, expected.inside)
    assert np.array_equal(got.n_neurons, expected.n_neurons)


def _assert_same_network(a, b, tmp_path):
    """The two learners hold the same state (the saved arrays, bit for bit)."""
    state_a, state_b = _saved_state(a, tmp_path / "a.npz"), _saved_state(b, tmp_path / "b.npz")
    assert sorted(state_a) == sorted(state_b)
    for name in state_a:
        assert np.array_equal(state_a[name], state_b[name]), name


@pytest.mark.parametrize("controller, settings, scenario, truth, seed", [
    ("NN-SMC", {"training_runs": 0}, "payload", {"payload_time": 1.0}, 3),
    ("TDE+NN-SMC", {"training_runs": 0}, "disturbance", {}, 5),
    # the disturbance: with the shipped thresholds this trained network grows in it, not
    # in the no-payload run
    ("NN-SMC", {"training_runs": 1, "training_duration": 3.0}, "disturbance",
     {"mass_error": (0.2, 0.1)}, 1),
    ("TDE+NN-SMC", {"training_runs": 1, "training_duration": 3.0}, "payload", {}, 0),
])
def test_compiled_network_loop_gives_the_samples_and_network_of_simulate(
        controller, settings, scenario, truth, seed, tmp_path):
    spec = RunSpec(controller, settings, scenario=scenario, truth=truth, duration=4.0,
                   seed=seed)
    params, unc, ctrl_a, ref = prepare(spec)
    assert compiled_supported("analytic", ctrl_a)
    expected = run_closed_loop(ctrl_a, "analytic", params, unc, seed, ref)
    ctrl_b = prepare(spec)[2]
    got = simulate_compiled(params, unc, seed, ctrl_b, ref, DT)
    _same_run(got, expected)
    assert expected.n_neurons.max() > 0  # the network learned: the comparison is not vacuous
    _assert_same_network(network_of(ctrl_a), network_of(ctrl_b), tmp_path)


def _greedy_controller(max_neurons):
    """An NN-SMC whose network grows on almost every sample (past its first capacity)."""
    params, unc, ctrl, ref = prepare(RunSpec("SMC", duration=3.0))
    config = EMRANConfig.paper().replace(error_threshold=1e-9, rms_threshold=1e-9,
                                         distance_threshold=1e-6, max_neurons=max_neurons)
    estimator = EMRAN(6, 2, config=config)
    return params, unc, sliding_mode(ctrl.model, SimpleNamespace(
        rho_s=ctrl.rho_s, g_M=ctrl.g_norm, rho_g=0.0, voltage_limit=ctrl.voltage_limit), DT,
        estimator=estimator), ref


@pytest.mark.parametrize("max_neurons", [None, 5])
def test_a_network_that_fills_its_buffers_grows_as_in_simulate(max_neurons, tmp_path):
    params, unc, ctrl_a, ref = _greedy_controller(max_neurons)
    expected = run_closed_loop(ctrl_a, "analytic", params, unc, 2, ref)
    ctrl_b = _greedy_controller(max_neurons)[2]
    got = simulate_compiled(params, unc, 2, ctrl_b, ref, DT)
    _same_run(got, expected)
    # the unbounded network outgrew the first buffers (16 neurons): the loop resumed after
    # make_room; the bounded one stopped at its limit
    assert expected.n_neurons.max() == (5 if max_neurons else expected.n_neurons.max())
    assert expected.n_neurons.max() > (4 if max_neurons else 16)
    _assert_same_network(ctrl_a.estimator, ctrl_b.estimator, tmp_path)


def test_other_controllers_and_plants_take_simulate():
    for name in ("PID", "boundary-layer SMC"):
        assert not compiled_supported("analytic", prepare(RunSpec(name, duration=1.0))[2])
    nn = prepare(RunSpec("NN-SMC", {"training_runs": 0}, duration=1.0))[2]
    nn.estimator = EMRAN(6, 2, config=network_of(nn).config, backend="numpy")
    assert not compiled_supported("analytic", nn)  # another rounding than the kernels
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
    assert row["finite"] is False and row["diverged"] is True
    assert row["reason"] == "ValueError: q must be finite"
    assert np.isnan(row["iae"]) and np.isnan(row["iae_2"])  # no measure of a lost run


def test_without_the_c_library_every_run_goes_through_simulate(monkeypatch):
    # an install without a C compiler has no C controller for the loop to call
    from emran.study import compiled

    params, unc, ctrl, ref = prepare(RunSpec("SMC", scenario="no_payload", duration=1.0))
    assert compiled_supported("analytic", ctrl)
    monkeypatch.setattr(compiled, "step_c", None)
    assert not compiled_supported("analytic", ctrl)
