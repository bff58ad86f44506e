"""simulate and the reference generator reject bad arguments up front, naming them; files are
written whole."""

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from emran.control import PIDController
from emran.files import write_json, write_text, written_whole
from emran.robots import AnalyticPlant, ArmParameters
from emran.sim import simulate
from emran.trajectory import generate, paper_reference, step_targets

DT = 0.01
PARAMS = ArmParameters.ericc_like()
REF = paper_reference(DT, duration=0.5)


def plant():
    return AnalyticPlant(PARAMS, None, dt=DT, seed=0)


def pid():
    return PIDController.paper(DT, PARAMS.voltage_limit)


@pytest.mark.parametrize("duration", [np.nan, np.inf, -1.0, 0.0, 0.001, 10.0])
def test_a_bad_duration_is_a_value_error_naming_it(duration):
    with pytest.raises(ValueError, match="duration"):
        simulate(plant(), pid(), REF, duration=duration)


@pytest.mark.parametrize("duration", ["1", [0.2], True])
def test_a_duration_that_is_no_number_is_a_type_error_naming_it(duration):
    with pytest.raises(TypeError, match="duration"):
        simulate(plant(), pid(), REF, duration=duration)


@pytest.mark.parametrize("reference", ["paper", 3.0, None, np.zeros((50, 2))])
def test_a_reference_of_the_wrong_kind_is_a_type_error_naming_it(reference):
    with pytest.raises(TypeError, match="reference"):
        simulate(plant(), pid(), reference)


def test_a_three_joint_reference_on_a_two_joint_arm_names_the_reference():
    three = generate(np.zeros((20, 3)), DT, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"reference: it has 3 joints, the plant has 2"):
        simulate(plant(), pid(), three)


def test_nan_inside_a_reference_is_found_before_the_first_sample():
    class Spy(PIDController):
        calls = 0

        def step(self, *args):
            Spy.calls += 1
            return super().step(*args)

    broken = dataclasses.make_dataclass("Broken", [(f.name, object) for f in
                                                   dataclasses.fields(REF)])
    q = REF.q.copy()
    q[40, 1] = np.nan
    values = {f.name: getattr(REF, f.name) for f in dataclasses.fields(REF)}
    with pytest.raises(ValueError, match="q must be finite, not at sample 40"):
        type(REF)(**{**values, "q": q})  # a Reference refuses it at construction
    controller = Spy(kp=1.0, ki=0.0, kd=0.0, dt=DT, voltage_limit=10.0)
    with pytest.raises(ValueError, match="reference: q is not finite at sample 40"):
        simulate(plant(), controller, broken(**{**values, "q": q}))  # a duck-typed one
    assert Spy.calls == 0


def test_objects_without_the_protocol_are_type_errors_naming_them():
    with pytest.raises(TypeError, match="plant"):
        simulate(object(), pid(), REF)
    with pytest.raises(TypeError, match="controller"):
        simulate(plant(), object(), REF)
    with pytest.raises(TypeError, match="reset_controller"):
        simulate(plant(), pid(), REF, reset_controller="no")


bad_number = st.one_of(st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0]),
                       st.text(max_size=3), st.none(),
                       st.lists(st.floats(-10, 10), min_size=2, max_size=2).map(
                           lambda v: [*v, np.nan]))


@settings(deadline=None, max_examples=60)
@given(name=st.sampled_from(["dt", "max_velocity", "max_acceleration", "initial_position",
                             "targets"]), value=bad_number)
def test_the_generator_rejects_bad_values_naming_the_argument(name, value):
    good = dict(targets=np.zeros((10, 2)), dt=DT, max_velocity=1.0, max_acceleration=1.0,
                initial_position=np.zeros(2))
    # None is initial_position's default; any finite position is a fine one
    assume(not (name == "initial_position" and value is None))
    assume(not (name in ("initial_position", "targets") and value in (0.0, -1.0)))
    with pytest.raises((ValueError, TypeError), match=name):
        generate(**{**good, name: value})


@settings(deadline=None, max_examples=40)
@given(name=st.sampled_from(["times", "values", "duration", "dt"]), value=bad_number)
def test_step_targets_rejects_bad_values_naming_the_argument(name, value):
    good = dict(times=[0.0, 0.5], values=[[0.0], [1.0]], duration=1.0, dt=DT)
    with pytest.raises((ValueError, TypeError), match=name):
        step_targets(**{**good, name: value})


def test_a_simulation_result_is_written_whole_and_reads_back(tmp_path):
    result = simulate(plant(), pid(), REF)
    path = result.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[0] == "time" and len(path.read_text().splitlines()) == REF.n_samples + 1
    assert [p.name for p in tmp_path.iterdir()] == ["run.csv"]


def test_an_interrupted_write_leaves_the_previous_file_and_no_partial_one(tmp_path):
    path = write_text(tmp_path / "results.json", "old")
    with pytest.raises(RuntimeError), written_whole(path) as fh:
        fh.write("half of the new")
        raise RuntimeError("interrupted")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]
    with pytest.raises(ValueError):  # JSON refuses NaN before the file is touched
        write_json(path, {"x": float("nan")}, allow_nan=False)
    assert path.read_text() == "old"
    write_json(path, {"x": 1})
    assert json.loads(path.read_text()) == {"x": 1}
