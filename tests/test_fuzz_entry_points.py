"""Bad values on the public entry points, under hypothesis: a ValueError or TypeError naming the
argument, and the object's state unchanged (the next good call behaves as if the bad one never
happened)."""

import contextlib
import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.cli import build_parser
from emran.control import (
    BoundaryLayerSMC,
    ComputedTorqueController,
    PIDController,
    SlidingModeController,
    TimeDelayEstimator,
)
from emran.robots import AnalyticPlant, ArmParameters, MujocoPlant, NominalModel, Uncertainty

T = 0.01
PARAMS = ArmParameters.ericc_like()
MODEL = NominalModel(PARAMS)
CONTROLLERS = {
    "SMC": lambda: SlidingModeController(MODEL, T, voltage_limit=10.0, rho_s=0.5, g_norm=12.0,
                                         estimator=TimeDelayEstimator(2)),
    "PID": lambda: PIDController.paper(T, 10.0),
    "CT": lambda: ComputedTorqueController.from_bandwidth(MODEL, T, 10.0, bandwidth=10.0),
    "BL": lambda: BoundaryLayerSMC(MODEL, T, 10.0, lambda_c=5.0, gain=20.0, boundary_layer=0.2),
}
ARGS = ("q", "qd", "q_ref", "qd_ref")
GOOD = (np.array([0.1, -0.2]), np.array([0.05, 0.0]), np.full((3, 2), 0.1), np.zeros((3, 2)))

# values that are wrong for every argument: wrong shapes, non-numbers, a non-finite reference
wrong = st.one_of(st.text(max_size=4), st.none(), st.just(object()),
                  st.integers(0, 4).map(lambda n: np.zeros((n, 5))),
                  st.lists(st.floats(-1, 1), min_size=3, max_size=3))


@settings(deadline=None, max_examples=80)
@given(name=st.sampled_from(sorted(CONTROLLERS)), which=st.sampled_from(ARGS), value=wrong)
def test_a_bad_step_argument_is_named_and_changes_nothing(name, which, value):
    controller, twin = CONTROLLERS[name](), CONTROLLERS[name]()
    controller.step(*GOOD)
    twin.step(*GOOD)
    before = controller.last
    args = list(GOOD)
    args[ARGS.index(which)] = value
    with pytest.raises((ValueError, TypeError), match=which):
        controller.step(*args)
    assert controller.last is before
    np.testing.assert_array_equal(controller.step(*GOOD), twin.step(*GOOD))


@settings(deadline=None, max_examples=30)
@given(name=st.sampled_from(sorted(CONTROLLERS)), which=st.sampled_from(("q_ref", "qd_ref")),
       bad=st.sampled_from([np.nan, np.inf, -np.inf]), row=st.integers(0, 2))
def test_a_non_finite_reference_is_a_caller_error_named_before_any_change(name, which, bad,
                                                                          row):
    controller = CONTROLLERS[name]()
    controller.step(*GOOD)
    before = controller.last
    args = [a.copy() for a in GOOD]
    args[ARGS.index(which)][row, 1] = bad
    with pytest.raises(ValueError, match=which):
        controller.step(*args)
    assert controller.last is before


PLANTS = {"analytic": AnalyticPlant, "mujoco": MujocoPlant}


@settings(deadline=None, max_examples=40)
@given(kind=st.sampled_from(sorted(PLANTS)),
       u=st.one_of(wrong, st.sampled_from([[np.nan, 0.0], [0.0, np.inf]])))
def test_a_plant_refuses_a_bad_voltage_naming_it_and_does_not_move(kind, u):
    plant = PLANTS[kind](PARAMS, Uncertainty(), dt=T, seed=0)
    plant.reset([0.1, 0.2])
    plant.step([1.0, -1.0])
    q, qd = plant.state
    time = plant.time
    with pytest.raises((ValueError, TypeError), match="u"):
        plant.step(u)
    np.testing.assert_array_equal(plant.state[0], q)
    np.testing.assert_array_equal(plant.state[1], qd)
    assert plant.time == time


@settings(deadline=None, max_examples=30)
@given(kind=st.sampled_from(sorted(PLANTS)),
       q=st.one_of(wrong, st.sampled_from([[np.nan, 0.0], [0.0, -np.inf]])))
def test_a_plant_refuses_a_bad_initial_state_naming_it(kind, q):
    plant = PLANTS[kind](PARAMS, Uncertainty(), dt=T, seed=0)
    with pytest.raises((ValueError, TypeError), match="q"):
        plant.reset(q)


@settings(deadline=None, max_examples=30)
@given(name=st.sampled_from(["payload_mass", "payload_time", "payload_drop_time",
                             "mass_error", "position_noise"]),
       value=st.one_of(st.sampled_from([np.nan, np.inf, -1.0, -2.0]), st.text(max_size=3)))
def test_an_uncertainty_refuses_bad_values_naming_them(name, value):
    with pytest.raises((ValueError, TypeError), match=name):
        Uncertainty(**{name: value})


OPTIONS = {"reproduce": ["--seeds", "--plant", "--out"], "bench": ["--out"],
           "faults": ["--out", "--robot"]}


@settings(deadline=None, max_examples=80)
@given(command=st.sampled_from(sorted(OPTIONS)), junk=st.lists(
    st.one_of(st.sampled_from(["--seeds", "--plant", "--quick", "--nope", "-x", "0", "-1",
                               "nan", "mujoco", "--out"]), st.text(max_size=5)), max_size=4))
def test_the_command_line_either_parses_or_exits_with_status_2_and_a_message(command, junk):
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            args = build_parser().parse_args([command, *junk])
    except SystemExit as stop:
        assert stop.code == 2
        assert "error" in err.getvalue()
    else:
        if command == "reproduce":
            assert args.seeds is None or args.seeds >= 1
            assert args.plant in ("analytic", "mujoco")
        for name in ("out", "readme", "storage", "settings"):
            value = getattr(args, name, None)
            assert value is None or value.strip()  # a path argument is never empty


@pytest.mark.parametrize("argv, option", [
    (["reproduce", "--seeds", "0"], "--seeds"), (["reproduce", "--seeds", "two"], "--seeds"),
    (["reproduce", "--plant", "puma"], "--plant"), (["faults"], "--out"),
    (["faults", "--out", ""], "--out"), (["sweep-report", "d", "--readme", " "], "--readme"),
    (["tune", "--trials", "1", "--out", "s.json", "--storage", ""], "--storage"),
])
def test_a_bad_option_names_itself(argv, option, capsys):
    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(argv)
    assert stop.value.code == 2 and option in capsys.readouterr().err
