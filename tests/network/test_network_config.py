"""EMRANConfig by hand: Table I, the presets' documented values, every bound at its edge.

Each check names the field and the expectation of the docstring, so a bound moved off its edge
(``<`` for ``<=``), a preset value changed or a check dropped fails here.
"""

import json
import math
import re

import pytest

from emran import EMRANConfig
from emran.network.config import DEFAULT_CAPACITY
from emran.network.parts import LinearTail

# Table I of the paper (section IV), read off the paper's text, and the settings the
# docstring gives the paper's configuration (AEKF-EMRAN, winner strategy, constant E3).
TABLE_I = dict(error_threshold=4e-4, rms_threshold=3e-4, distance_threshold=0.3, rms_window=48,
               prune_threshold=3e-3, prune_window=100, overlap=0.4, p0=0.2,
               measurement_noise0=1e-3, process_noise0=8e-3)


def test_the_paper_preset_is_table_i():
    cfg = EMRANConfig.paper()
    assert {name: getattr(cfg, name) for name in TABLE_I} == TABLE_I
    assert cfg.adaptive and cfg.winner_only and cfg.pruning
    assert cfg.update_rule == "ekf" and cfg.noise_estimator == "windowed"
    assert cfg.distance_decay is None and cfg.gate_probability is None
    # the capacity is not Table I's (the paper sets none): PAPER-NOTES 27
    assert cfg.max_neurons == DEFAULT_CAPACITY and cfg.input_scale is None
    assert not (cfg.linear_tail or cfg.relative_thresholds or cfg.joint_output_weights)
    assert cfg.process_noise_ratio is None
    assert EMRANConfig() == cfg


def test_the_presets_hold_their_documented_values():
    mran = EMRANConfig.mran()
    assert (mran.winner_only, mran.adaptive, mran.distance_decay, mran.distance_max,
            mran.distance_min) == (False, False, 0.999, 1.0, 0.1)
    assert mran.error_threshold == TABLE_I["error_threshold"]
    ran = EMRANConfig.ran()
    assert (ran.error_threshold, ran.rms_threshold, ran.distance_decay, ran.distance_max,
            ran.distance_min, ran.overlap, ran.update_rule, ran.learning_rate, ran.adaptive,
            ran.winner_only, ran.pruning) == (0.02, 0.0, 0.999, 0.7, 0.07, 0.87, "lms", 0.02,
                                              False, False, False)
    online = EMRANConfig.online()
    assert (online.noise_estimator, online.linear_tail, online.relative_thresholds,
            online.error_threshold, online.rms_threshold, online.distance_threshold,
            online.overlap, online.measurement_noise0, online.process_noise0, online.p0,
            online.prune_window, online.max_neurons, online.process_noise_ratio) == (
        "vb", True, True, 1.0, 0.6, 0.35, 0.5, 1e-2, 1e-4, 0.02, 500, 25, 1e-3)
    assert online.adaptive and online.winner_only and online.gate_probability is None


@pytest.mark.parametrize("preset", ["paper", "online", "mran", "ran"])
def test_a_preset_takes_changes_over_its_own_values(preset):
    cfg = getattr(EMRANConfig, preset)(overlap=0.25, max_neurons=7)
    assert (cfg.overlap, cfg.max_neurons) == (0.25, 7)
    with pytest.raises(ValueError, match="overlap must be > 0"):
        getattr(EMRANConfig, preset)(overlap=0.0)


CLOSED_AT_ZERO = ["error_threshold", "rms_threshold", "process_noise0", "process_noise_floor",
                  "drift_gain", "prune_threshold"]
OPEN_AT_ZERO = ["distance_threshold", "distance_max", "distance_min", "overlap", "p0",
                "measurement_noise0", "learning_rate", "measurement_noise_floor", "width_floor",
                "noise_forgetting", "drift_smoothing"]
AT_MOST_ONE = ["prune_threshold", "noise_forgetting", "drift_smoothing"]
TINY = 5e-324


@pytest.mark.parametrize("name", CLOSED_AT_ZERO)
def test_a_bound_closed_at_zero_takes_zero_and_refuses_below(name):
    """The message states the whole range: no upper bound where the field has none."""
    assert getattr(EMRANConfig(**{name: 0.0}), name) == 0.0
    upper = re.escape(" and <= 1") if name in AT_MOST_ONE else ""
    with pytest.raises(ValueError, match=rf"^{name} must be >= 0{upper}, got -5e-324$"):
        EMRANConfig(**{name: -TINY})


@pytest.mark.parametrize("name", OPEN_AT_ZERO)
def test_a_bound_open_at_zero_refuses_zero_and_takes_the_smallest_double(name):
    upper = re.escape(" and <= 1") if name in AT_MOST_ONE else ""
    with pytest.raises(ValueError, match=rf"^{name} must be > 0{upper}, got 0.0$"):
        EMRANConfig(**{name: 0.0})
    changes = {name: TINY}
    if name == "distance_max":  # distance_min <= distance_max is checked only with a decay
        changes["distance_min"] = TINY
    assert getattr(EMRANConfig(**changes), name) == TINY


@pytest.mark.parametrize("name", AT_MOST_ONE)
def test_an_upper_bound_of_one_is_closed(name):
    assert getattr(EMRANConfig(**{name: 1.0}), name) == 1.0
    with pytest.raises(ValueError, match=rf"^{name} must be .* and <= 1, got"):
        EMRANConfig(**{name: math.nextafter(1.0, 2.0)})


def test_the_optional_numbers_are_checked_only_when_set():
    assert EMRANConfig(distance_decay=1.0).distance_decay == 1.0
    for name, bad in (("distance_decay", 0.0), ("distance_decay", 1.5),
                      ("gate_probability", 0.0), ("gate_probability", 1.5),
                      ("process_noise_ratio", 0.0), ("process_noise_ratio", -1.0)):
        with pytest.raises(ValueError, match=rf"^{name} must be > 0"):
            EMRANConfig(**{name: bad})
    with pytest.raises(ValueError, match=r"^gate_probability must be > 0 and < 1 \(or None\)"):
        EMRANConfig(gate_probability=1.0)
    assert EMRANConfig(gate_probability=math.nextafter(1.0, 0.0)).gate_probability < 1.0
    assert EMRANConfig(process_noise_ratio=1e9).process_noise_ratio == 1e9
    assert EMRANConfig(process_noise_ratio=None).process_noise_ratio is None


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, True, "0.1", None, [0.1]])
@pytest.mark.parametrize("name", ["error_threshold", "overlap", "prune_threshold", "drift_gain",
                                  "distance_decay", "gate_probability", "process_noise_ratio"])
def test_a_number_that_is_not_a_finite_real_is_refused_by_name(name, bad):
    if bad is None and name in ("distance_decay", "gate_probability", "process_noise_ratio"):
        assert getattr(EMRANConfig(**{name: bad}), name) is None  # None means "off" here
        return
    with pytest.raises(ValueError, match=rf"^{name} must be a finite number, got"):
        EMRANConfig(**{name: bad})


def test_an_integer_number_is_taken_as_a_number():
    assert EMRANConfig(overlap=2).overlap == 2
    assert EMRANConfig(error_threshold=0).error_threshold == 0


@pytest.mark.parametrize("name,low", [("rms_window", 1), ("prune_window", 1),
                                      ("measurement_noise_window", 1),
                                      ("process_noise_window", 1), ("gate_patience", 1),
                                      ("scale_window", 2), ("max_neurons", 1)])
def test_an_integer_field_takes_its_lowest_value_and_refuses_below(name, low):
    assert getattr(EMRANConfig(**{name: low}), name) == low
    for bad in (low - 1, float(low), True, "3"):
        with pytest.raises(ValueError, match=rf"^{name} must be an integer >= {low}, got"):
            EMRANConfig(**{name: bad})


@pytest.mark.parametrize("name", ["adaptive", "winner_only", "pruning", "linear_tail",
                                  "relative_thresholds", "joint_output_weights",
                                  "tail_per_output"])
def test_a_flag_must_be_a_bool(name):
    for bad in (1, 0, "True", None):
        with pytest.raises(ValueError, match=rf"^{name} must be a bool, got"):
            EMRANConfig(**{name: bad})


def test_the_named_choices_and_their_combinations():
    with pytest.raises(ValueError, match="update_rule must be one of"):
        EMRANConfig(update_rule="EKF")
    with pytest.raises(ValueError, match="noise_estimator must be one of"):
        EMRANConfig(noise_estimator="kalman")
    assert EMRANConfig(noise_estimator="vb").noise_estimator == "vb"
    with pytest.raises(ValueError, match="adaptive must be False when update_rule is 'lms'"):
        EMRANConfig(update_rule="lms")
    assert EMRANConfig(update_rule="lms", adaptive=False).update_rule == "lms"
    assert EMRANConfig(joint_output_weights=True).joint_output_weights
    for changes in (dict(winner_only=False), dict(update_rule="lms", adaptive=False)):
        with pytest.raises(ValueError, match="joint_output_weights needs winner_only=True"):
            EMRANConfig(joint_output_weights=True, **changes)
    assert EMRANConfig(linear_tail=True, tail_per_output=True).tail_per_output
    for changes in (dict(linear_tail=False), dict(winner_only=False),
                    dict(joint_output_weights=True)):
        with pytest.raises(ValueError, match="tail_per_output needs linear_tail=True"):
            EMRANConfig(**{"linear_tail": True, "tail_per_output": True, **changes})


def test_the_tail_degree_is_one_or_two_and_needs_the_tail():
    assert EMRANConfig(linear_tail=True, tail_degree=2).tail_degree == 2
    assert EMRANConfig().tail_degree == 1  # without the tail the degree reads nothing
    for bad in (0, 3, 2.0, True, "2"):
        with pytest.raises(ValueError, match=r"^tail_degree must be an integer in \[1, 2\], "):
            EMRANConfig(linear_tail=True, tail_degree=bad)
    with pytest.raises(ValueError, match="tail_degree=2 needs linear_tail=True"):
        EMRANConfig(tail_degree=2)
    part = EMRANConfig.compose(tail=LinearTail(degree=2)).tail
    assert part == LinearTail(degree=2) and part.settings()["tail_degree"] == 2


def test_the_decaying_schedule_needs_its_minimum_below_its_maximum():
    assert EMRANConfig(distance_decay=0.9, distance_min=0.5, distance_max=0.5).distance_min == 0.5
    with pytest.raises(ValueError, match="distance_min must be <= distance_max"):
        EMRANConfig(distance_decay=0.9, distance_min=0.6, distance_max=0.5)
    # without a decay the schedule's bounds are unused, and not compared
    assert EMRANConfig(distance_min=0.6, distance_max=0.5).distance_decay is None


def test_the_input_scale_becomes_a_tuple_of_floats():
    cfg = EMRANConfig(input_scale=[2, 0.5])
    assert cfg.input_scale == (2.0, 0.5) and all(type(s) is float for s in cfg.input_scale)
    assert EMRANConfig(input_scale=(TINY,)).input_scale == (TINY,)
    for bad in ("ab", (), (1.0, 0.0), (1.0, -2.0), (math.inf,), (True,), (1.0, "2"), 3.0,
                (math.nan,)):
        with pytest.raises(ValueError, match=r"^input_scale must be None or a non-empty tuple"):
            EMRANConfig(input_scale=bad)


def test_replace_validates_again_and_leaves_the_original():
    cfg = EMRANConfig.mran()
    assert cfg.replace(overlap=0.7).overlap == 0.7 and cfg.overlap == 0.4
    assert cfg.replace(overlap=0.7).distance_decay == 0.999
    with pytest.raises(ValueError, match="rms_window must be an integer >= 1"):
        cfg.replace(rms_window=0)


def test_json_round_trip_and_its_refusals():
    cfg = EMRANConfig.online(input_scale=(1.5, 2.0), gate_probability=0.99, distance_decay=0.5,
                             distance_min=0.1, distance_max=0.2)
    text = cfg.to_json()
    data = json.loads(text)
    assert list(data) == sorted(data) and data["input_scale"] == [1.5, 2.0]
    back = EMRANConfig.from_json(text)
    assert back == cfg and back.input_scale == (1.5, 2.0)
    assert EMRANConfig.from_json(EMRANConfig.paper().to_json()) == EMRANConfig.paper()
    with pytest.raises(ValueError, match="config JSON must be an object"):
        EMRANConfig.from_json("[1, 2]")
    with pytest.raises(ValueError, match=r"config JSON has unknown fields \['E9', 'zeta'\]"):
        EMRANConfig.from_json(json.dumps({**data, "zeta": 1, "E9": 2}))
    with pytest.raises(ValueError, match="overlap must be > 0"):
        EMRANConfig.from_json(json.dumps({**data, "overlap": 0}))
    partial = EMRANConfig.from_json(json.dumps({"overlap": 0.9}))
    assert partial == EMRANConfig.paper(overlap=0.9)
