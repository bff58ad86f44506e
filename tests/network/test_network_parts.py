"""A learner is composed of parts (emran.network.parts): each checks its own parameters against
the one table of settings, a configuration gives its parts back, and a learner file records
its parts and the state arrays they own (format 6); the files of formats 1 to 5 still load."""

import dataclasses
import json
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import legacy_learners
from emran import EMRAN, EMRANConfig
from emran.network import parts as pt
from emran.network.emran import FORMAT_VERSION, saved_arrays

VARIANTS = [cls for slot in pt.SLOTS.values() for cls in slot.variants]


def test_every_setting_is_declared_once_with_its_constraint_and_owned_by_a_part():
    fields = {f.name for f in dataclasses.fields(EMRANConfig)}
    assert set(pt.SETTINGS) == fields
    owned = {name for cls in (*VARIANTS, pt.DistanceSchedule)
             for name in (*cls.SETTING.values(), *cls.MODE)}
    # distance_threshold is E3 as a number, the thresholds' "distance"; the rest by name
    assert fields - owned == {"distance_threshold"}


@pytest.mark.parametrize("cls", VARIANTS, ids=lambda c: c.__name__)
def test_each_parts_defaults_are_valid_and_a_bad_parameter_is_refused_naming_the_part(cls):
    part = cls()
    assert pt.part_from_dict(cls.slot, json.loads(json.dumps(part.to_dict()))) == part
    for attr, name in cls.SETTING.items():
        bad = "x" if name != "input_scale" else ()
        with pytest.raises(ValueError, match=rf"^{cls.__name__}: {attr} must be"):
            cls(**{attr: bad})


@pytest.mark.parametrize("make, message", [
    (lambda: pt.WindowedNoise(measurement_window=0),
     "WindowedNoise: measurement_window must be an integer >= 1, got 0"),
    (lambda: pt.VariationalNoise(forgetting=1.5),
     "VariationalNoise: forgetting must be > 0 and <= 1, got 1.5"),
    (lambda: pt.InnovationGate(probability=1.0),
     "InnovationGate: probability must be > 0 and < 1 (or None), got 1.0"),
    (lambda: pt.InnovationGate(probability=None), "InnovationGate: probability must be a"),
    (lambda: pt.DistanceSchedule(start=0.1, end=0.2), "DistanceSchedule: end must be <= start"),
    (lambda: pt.DistanceSchedule(decay=None),
     "DistanceSchedule: decay must be a number in (0, 1], got None"),
    (lambda: pt.AbsoluteThresholds(distance=0.0),
     "AbsoluteThresholds: distance must be > 0, got 0.0"),
    (lambda: pt.Network(input_scale=(1.0, -1.0)), "Network: input_scale must be None or"),
])
def test_a_parts_refusal_names_the_part_its_parameter_and_the_expectation(make, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        make()


def test_a_part_in_the_wrong_slot_or_an_unknown_slot_is_refused_by_name():
    with pytest.raises(ValueError, match="^noise must be one of WindowedNoise, FixedNoise, "
                                         "VariationalNoise, got WinnerUpdate"):
        EMRANConfig.compose(noise=pt.WinnerUpdate())
    with pytest.raises(ValueError, match="^update must be one of .*, got None"):
        EMRANConfig.compose(update=None)
    with pytest.raises(ValueError, match=r"^unknown slots \['noise_model'\]"):
        EMRANConfig.compose(noise_model=pt.FixedNoise())
    with pytest.raises(ValueError, match="tail_per_output needs"):  # a rule across parts
        EMRANConfig.compose(update=pt.JointOutputUpdate(),
                            tail=pt.LinearTail(per_output=True))


def test_the_presets_are_their_parts():
    online = EMRANConfig.online()
    assert online.noise == pt.VariationalNoise(measurement_noise0=1e-2, process_noise0=1e-4,
                                               ratio=1e-3)
    assert online.thresholds == pt.RelativeThresholds(error=1.0, rms=0.6, distance=0.35)
    assert (online.prune, online.gate, online.tail) == (pt.Pruning(window=500), None,
                                                       pt.LinearTail())
    assert online.network == pt.Network(overlap=0.5, p0=0.02, max_neurons=25)
    trajectory = EMRANConfig.trajectory()
    assert type(trajectory.noise) is pt.FixedNoise and trajectory.noise.measurement_noise == 0.1
    assert type(trajectory.update) is pt.JointOutputUpdate
    ran = EMRANConfig.ran()
    assert ran.update == pt.LMSUpdate(learning_rate=0.02) and ran.prune is None
    assert ran.thresholds.distance == pt.DistanceSchedule(start=0.7, end=0.07, decay=0.999)
    assert EMRANConfig.compose(**EMRANConfig.mran().parts) == EMRANConfig.mran()


FLAT = st.fixed_dictionaries({
    "adaptive": st.booleans(), "noise_estimator": st.sampled_from(["windowed", "vb"]),
    "update": st.sampled_from(["winner", "joint", "full", "lms"]),
    "linear_tail": st.booleans(), "tail_per_output": st.booleans(),
    "relative_thresholds": st.booleans(), "pruning": st.booleans(),
    "gate_probability": st.sampled_from([None, 0.9, 0.999]),
    "distance_decay": st.sampled_from([None, 0.99, 1.0]),
    "error_threshold": st.floats(0.0, 2.0), "distance_threshold": st.floats(0.01, 2.0),
    "measurement_noise0": st.floats(1e-6, 1.0), "noise_forgetting": st.floats(0.5, 1.0),
    "measurement_noise_window": st.integers(1, 60), "process_noise_ratio":
        st.sampled_from([None, 1e-3]), "scale_window": st.integers(2, 2000),
    "overlap": st.floats(0.1, 2.0), "learning_rate": st.floats(1e-3, 1.0),
})


def _config(flat):
    flat = dict(flat)
    update = flat.pop("update")
    flat["winner_only"] = update in ("winner", "joint")
    flat["joint_output_weights"] = update == "joint"
    flat["update_rule"] = "lms" if update == "lms" else "ekf"
    if update == "lms":
        flat["adaptive"] = False
    flat["tail_per_output"] &= flat["linear_tail"] and update == "winner"
    return EMRANConfig(**flat)


@settings(deadline=None, max_examples=200)
@given(FLAT)
def test_a_config_composed_from_its_parts_keeps_every_setting_a_part_uses(flat):
    cfg = _config(flat)
    again = EMRANConfig.compose(**cfg.parts)
    assert again.parts == cfg.parts
    for name, value in pt.settings_of(cfg.parts).items():
        assert getattr(again, name) == getattr(cfg, name) == value, name
    # and a learner of it learns as one of the config: the settings no part uses are unread
    X, Y = legacy_learners.stream(2, 60, 2, 1)
    a, b = EMRAN(2, 1, cfg), EMRAN(2, 1, again)
    np.testing.assert_array_equal(a.learn_many(X, Y).predictions,
                                  b.learn_many(X, Y).predictions)
    for key in saved_arrays(cfg):  # the state the parts own (a window unread by vb is not)
        np.testing.assert_array_equal(a.state_arrays()[key], b.state_arrays()[key], key)


def test_a_fixed_noise_learner_holds_its_noise_and_a_windowed_one_estimates_it():
    X, Y = legacy_learners.stream(1, 200, 2, 1)
    fixed = EMRAN(2, 1, EMRANConfig.compose(noise=pt.FixedNoise(measurement_noise=0.05)))
    windowed = EMRAN(2, 1, EMRANConfig.compose(noise=pt.WindowedNoise(measurement_noise0=0.05)))
    for net in (fixed, windowed):
        net.partial_fit(X, Y)
    np.testing.assert_allclose(fixed.measurement_noise, [0.05], rtol=1e-15)
    assert abs(windowed.measurement_noise[0] - 0.05) > 1e-3


@pytest.mark.parametrize("case", list(legacy_learners.CASES))
def test_a_file_records_its_parts_and_holds_the_arrays_they_own(tmp_path, case):
    net = legacy_learners.learner(case)
    net.save(tmp_path / "net.npz")
    with np.load(tmp_path / "net.npz") as f:
        assert int(f["format_version"]) == FORMAT_VERSION
        meta = json.loads(str(f["meta"]))
        held = set(f.files) - {"format_version", "meta", "checksum"}
    assert set(meta["parts"]) == set(pt.SLOTS) and "config" not in meta
    assert held == set(saved_arrays(net.config))
    owned = {key for part in net.config.parts.values() if part is not None
             for key in part.state()}
    assert held == owned
    loaded = EMRAN.load(tmp_path / "net.npz", backend="numpy")
    assert loaded.config.parts == net.config.parts
    X, Y = legacy_learners.stream(7, 80, net.n_inputs, net.n_outputs)
    a, b = net.learn_many(X, Y), loaded.learn_many(X, Y)
    np.testing.assert_array_equal(a.predictions, b.predictions)
    for key, value in net.state_arrays().items():
        np.testing.assert_array_equal(value, loaded.state_arrays()[key], err_msg=key)


def test_a_file_with_an_array_its_parts_do_not_own_or_without_one_they_do_is_refused(tmp_path):
    net = legacy_learners.learner("paper-vb-gate")  # the vb estimator: no windows of (20)-(21)
    net.save(tmp_path / "net.npz")
    with np.load(tmp_path / "net.npz") as f:
        arrays = {k: f[k] for k in f.files if k != "checksum"}
    from emran.network import state_checksum

    def write(name, content):
        content = dict(content, checksum=np.array(state_checksum(content)))
        with open(tmp_path / name, "wb") as fh:
            np.savez(fh, **content)
        return tmp_path / name

    extra = write("extra.npz", {**arrays, "process_noise_window": np.full(50, 8e-3)})
    with pytest.raises(ValueError, match="has an array 'process_noise_window' that"):
        EMRAN.load(extra)
    arrays.pop("vb_state")
    with pytest.raises(ValueError, match="has no array 'vb_state'"):
        EMRAN.load(write("short.npz", arrays))


@pytest.mark.parametrize("kind, message", [
    ({"kind": "kalman"}, "part 'noise' has unknown kind 'kalman'"),
    ({"kind": "vb", "window": 3}, r"part 'noise' \(VariationalNoise\) has unknown parameters"),
    ("vb", "part 'noise' must be an object with a 'kind'"),
    ({"forgetting": 0.9}, "part 'noise' must be an object with a 'kind'"),
    ({"kind": "vb", "forgetting": 2.0}, "VariationalNoise: forgetting must be"),
])
def test_a_file_whose_parts_are_not_valid_is_refused_as_an_invalid_header(tmp_path, kind,
                                                                           message):
    from emran.network import state_checksum

    net = legacy_learners.learner("paper-vb-gate")
    net.save(tmp_path / "net.npz")
    with np.load(tmp_path / "net.npz") as f:
        arrays = {k: f[k] for k in f.files if k != "checksum"}
    meta = json.loads(str(arrays["meta"]))
    meta["parts"]["noise"] = kind
    arrays["meta"] = np.array(json.dumps(meta))
    arrays["checksum"] = np.array(state_checksum(arrays))
    with open(tmp_path / "bad.npz", "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(ValueError, match="has an invalid header: " + message):
        EMRAN.load(tmp_path / "bad.npz")


@pytest.mark.parametrize("case", list(legacy_learners.CASES))
def test_a_file_of_formats_2_to_5_loads_as_the_learner_it_was_and_goes_on_alike(case):
    """The files emran wrote before format 6 (tests/legacy_learners.py): each loads with the
    state a learner of its settings reaches now on the same samples, and goes on alike."""
    version, m, n, _ = legacy_learners.CASES[case]
    loaded = EMRAN.load(legacy_learners.FOLDER / f"{case}.npz", backend="numpy")
    now = legacy_learners.learner(case)
    assert loaded.config == now.config
    for key, value in now.state_arrays().items():
        np.testing.assert_allclose(loaded.state_arrays()[key], value, rtol=1e-12, atol=1e-15,
                                   err_msg=key)
    X, Y = legacy_learners.stream(8, 100, m, n)
    np.testing.assert_allclose(loaded.learn_many(X, Y).predictions,
                               now.learn_many(X, Y).predictions, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("p", [0.5, 0.9, 0.999])
def test_the_gates_bound_is_the_chi_square_quantile_and_patience_ends_a_run(p):
    gate = pt.InnovationGate(probability=p, patience=3)
    assert gate.bound(2) == pytest.approx(-2.0 * np.log1p(-p), rel=1e-12)  # 2 dof, by hand
    assert gate.bound(1) < gate.bound(2) < gate.bound(6)
    bound = gate.bound(2)
    assert gate.rejects(np.nextafter(bound, np.inf), bound, 2)
    assert not gate.rejects(bound, bound, 0)  # on the bound: learned
    assert not gate.rejects(10 * bound, bound, 3)  # the patience-th: learned anyway


def test_an_optional_slot_says_it_may_be_none():
    with pytest.raises(ValueError, match=r"^prune must be None or one of Pruning, got Network"):
        EMRANConfig.compose(prune=pt.Network())
    with pytest.raises(ValueError, match=r"^thresholds must be one of AbsoluteThresholds, "
                                         r"RelativeThresholds, got Network"):
        EMRANConfig.compose(thresholds=pt.Network())


@pytest.mark.parametrize("thresholds", [
    pt.RelativeThresholds(distance=pt.DistanceSchedule(start=2.0, end=0.2, decay=0.99)),
    pt.AbsoluteThresholds(error=0.05, rms=0.03,
                          distance=pt.DistanceSchedule(start=1.0, end=0.1, decay=0.99))])
def test_a_scheduled_e3_decays_alike_in_the_reference_and_the_c_step(thresholds):
    """E3(k) = max(start decay^k, end) with either thresholds: the numpy reference (the part's
    own step) and the C grow the same neurons at the same samples."""
    cfg = EMRANConfig.compose(thresholds=thresholds, tail=pt.LinearTail())
    X, Y = legacy_learners.stream(4, 300, 2, 1)
    a, b = EMRAN(2, 1, cfg, backend="numpy"), EMRAN(2, 1, cfg, backend="c")
    ga, gb = a.learn_many(X, Y).grew, b.learn_many(X, Y).grew
    np.testing.assert_array_equal(ga, gb)
    assert 3 < ga.sum() < 100
    np.testing.assert_allclose(a.predict(X[:20]), b.predict(X[:20]), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("case", ["ran", "mran", "joint-fixed", "paper"])
def test_the_covariance_is_the_updates_blocks_placed_in_w(case):
    """``EMRAN.covariance`` by the update part: the full P as held (MRAN, and RAN's LMS,
    which keeps it unread), or the blocks placed at their parameters' rows of w (10)."""
    net = legacy_learners.learner(case)
    P, state, L = net.covariance, net.state_arrays(), net.n_neurons
    b = net.n_inputs + net.n_outputs + 1
    nl = state["bias"].size + state["tail"].size
    assert P.shape == (nl + L * b,) * 2
    if net.config.winner_only:
        no = state["P_lambda0"].shape[0]
        out = np.r_[np.arange(nl), (nl + b * np.arange(L)[:, None]
                                    + np.arange(net.n_outputs)).ravel()][:no]
        np.testing.assert_array_equal(P[np.ix_(out, out)], state["P_lambda0"])
        own = b - state["P_blocks"].shape[1]  # the rows of each block start after lambda_z
        for z in range(L):
            rows = nl + b * z + np.arange(own, b)
            np.testing.assert_array_equal(P[np.ix_(rows, rows)], state["P_blocks"][z])
    else:
        np.testing.assert_array_equal(P, state["P_full"])


def test_a_learner_with_input_scales_records_them_and_goes_on_alike(tmp_path):
    cfg = EMRANConfig.compose(network=pt.Network(input_scale=(2.0, 0.5)), tail=pt.LinearTail())
    X, Y = legacy_learners.stream(5, 200, 2, 1)
    net = EMRAN(2, 1, cfg, backend="numpy").partial_fit(X[:100], Y[:100])
    net.save(tmp_path / "net.npz")
    loaded = EMRAN.load(tmp_path / "net.npz", backend="numpy")
    assert loaded.config.input_scale == (2.0, 0.5) and loaded.config.parts == cfg.parts
    np.testing.assert_array_equal(net.learn_many(X[100:], Y[100:]).predictions,
                                  loaded.learn_many(X[100:], Y[100:]).predictions)


@pytest.mark.parametrize("winner_only", [False, True])
def test_an_lms_learner_prunes_alike_in_the_reference_and_the_c_step(winner_only):
    """Platt's LMS with the pruning of (15) on (RAN has none): the LMS part hands the gone
    neurons' covariance to the update it keeps, in the reference as in the C."""
    cfg = EMRANConfig.ran(pruning=True, prune_window=5, prune_threshold=0.2,
                          winner_only=winner_only)
    X, Y = legacy_learners.stream(6, 400, 2, 1)
    a, b = EMRAN(2, 1, cfg, backend="numpy"), EMRAN(2, 1, cfg, backend="c")
    sa, sb = a.learn_many(X, Y), b.learn_many(X, Y)
    assert sa.pruned.sum() > 0
    np.testing.assert_array_equal(sa.n_neurons, sb.n_neurons)
    np.testing.assert_allclose(sa.predictions, sb.predictions, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-9, atol=1e-12)
