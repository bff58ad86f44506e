"""ArmParameters and Uncertainty: validation, presets, the ERICC-like calibration figures."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran.robots import (
    ERICC_WORKSPACE,
    ArmParameters,
    NominalModel,
    Uncertainty,
    calibration_figures,
)


@pytest.mark.parametrize(
    "field",
    [
        "lengths",
        "com_distances",
        "link_masses",
        "link_inertias",
        "gear_ratios",
        "rotor_inertias",
        "armature_resistances",
        "torque_constants",
        "back_emf_constants",
    ],
)
def test_nonpositive_pair_field_is_rejected_by_name(field):
    with pytest.raises(ValueError, match=field):
        ArmParameters.ericc_like().replace(**{field: (1.0, 0.0)})


@pytest.mark.parametrize("field", ["elbow_motor_mass", "voltage_limit"])
def test_nonpositive_scalar_field_is_rejected_by_name(field):
    with pytest.raises(ValueError, match=field):
        ArmParameters.ericc_like().replace(**{field: -1.0})


def test_friction_and_gravity_may_be_zero_but_not_negative():
    p = ArmParameters.ericc_like().replace(motor_friction=0.0, gravity=0.0)
    assert p.motor_friction == (0.0, 0.0) and p.gravity == 0.0
    with pytest.raises(ValueError, match="motor_friction"):
        p.replace(motor_friction=-1e-3)
    with pytest.raises(ValueError, match="gravity"):
        p.replace(gravity=-9.81)


def test_wrong_shapes_and_nan_are_rejected():
    with pytest.raises(ValueError, match="lengths"):
        ArmParameters.ericc_like().replace(lengths=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="link_masses"):
        ArmParameters.ericc_like().replace(link_masses=(math.nan, 1.0))
    with pytest.raises(ValueError, match="unknown"):
        ArmParameters.ericc_like().replace(mass=1.0)


def test_siciliano_matches_the_book_inertia_matrix():
    """b11, b12, b22 of PAPER-NOTES section 2 (without the rotor coupling, then with it)."""
    p = ArmParameters.siciliano()
    q3 = 0.7
    c = math.cos(q3)
    b11 = 10 + 50 * 0.25 + 100**2 * 0.01 + 10 + 50 * (1 + 0.25 + 2 * 0.5 * c) + 0.01 + 5 * 1
    b12 = 10 + 50 * (0.25 + 0.5 * c)
    b22 = 10 + 50 * 0.25 + 100**2 * 0.01
    expected = np.array([[b11, b12], [b12, b22]])
    np.testing.assert_allclose(NominalModel(p).inertia([0.3, q3]), expected, rtol=1e-12)
    expected[0, 1] = expected[1, 0] = b12 + 100 * 0.01
    coupled = NominalModel(p.replace(rotor_coupling=True)).inertia([0.3, q3])
    np.testing.assert_allclose(coupled, expected, rtol=1e-12)


def test_siciliano_gravity_matches_the_book():
    p = ArmParameters.siciliano()
    q = np.array([0.4, -0.9])
    g1 = (50 * 0.5 + 5 * 1 + 50 * 1) * 9.81 * math.cos(q[0]) + 50 * 0.5 * 9.81 * math.cos(q.sum())
    g2 = 50 * 0.5 * 9.81 * math.cos(q.sum())
    np.testing.assert_allclose(NominalModel(p).gravity(q), [g1, g2], rtol=1e-12)


def test_ericc_like_calibration_figures_hold():
    """The rules of PAPER-NOTES section 2, with the figures quoted in ``ericc_like``'s docstring."""
    fig = calibration_figures(ArmParameters.ericc_like())
    assert abs(fig["g_min"] - 10.3) < 0.1
    assert np.all(fig["hold_payload"] <= 0.60)
    assert np.all(fig["track_payload"] <= 0.80)
    # the payload matters: the inertia grows by more than a third, gravity at least doubles at q3
    assert np.all(fig["inertia_change"] > 0.33) and np.all(fig["gravity_change"] > 0.5)
    assert fig["g_min_payload"] < 0.75 * fig["g_min"]
    # the docstring's table
    np.testing.assert_allclose(fig["g_min"], 10.32, atol=0.005)
    np.testing.assert_allclose(fig["g_min_payload"], 5.35, atol=0.005)
    np.testing.assert_allclose(fig["hold_payload"], [0.24, 0.14], atol=0.005)
    np.testing.assert_allclose(fig["hold"], [0.12, 0.05], atol=0.005)
    np.testing.assert_allclose(fig["track_payload"], [0.52, 0.33], atol=0.005)
    np.testing.assert_allclose(fig["inertia_change"], [0.70, 0.68], atol=0.005)
    np.testing.assert_allclose(fig["gravity_change"], [0.91, 1.96], atol=0.005)


def test_holding_figure_is_the_worst_gravity_voltage():
    """Hand check at the stretched horizontal pose, where gravity peaks."""
    p = ArmParameters.ericc_like()
    g = NominalModel(p).gravity(np.zeros(2))
    volts = g / np.array(p.motor_gains)
    fig = calibration_figures(p)
    np.testing.assert_allclose(fig["hold"], volts / p.voltage_limit, rtol=1e-9)
    assert ERICC_WORKSPACE.q_min[0] <= 0.0 <= ERICC_WORKSPACE.q_max[0]


def test_uncertainty_defaults_are_none():
    u = Uncertainty()
    assert u.payload_mass == 0.0 and not u.has_disturbance and not u.has_inductance
    p = ArmParameters.ericc_like()
    assert u.truth_parameters(p) == p
    np.testing.assert_array_equal(u.disturbance(1.234), [0.0, 0.0])


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"mass_error": -1.0}, "mass_error"),
        ({"inertia_error": (0.1, -2.0)}, "inertia_error"),
        ({"velocity_noise": -0.1}, "velocity_noise"),
        ({"payload_mass": -2.0}, "payload_mass"),
        ({"position_resolution": (0.1, 0.1, 0.1)}, "position_resolution"),
        (
            {"disturbance_frequency": (1.0, 2.0), "disturbance_amplitude": (1.0, 2.0, 3.0)},
            "disturbance_amplitude",
        ),
    ],
)
def test_bad_uncertainty_is_rejected_by_name(changes, name):
    with pytest.raises(ValueError, match=name):
        Uncertainty(**changes)


def test_disturbance_is_a_sum_of_sines_per_joint():
    u = Uncertainty(
        disturbance_amplitude=((1.0, 0.5), (0.2, 0.0)),
        disturbance_frequency=(0.5, 3.0),
        disturbance_phase=((0.0, 1.0), (0.3, 0.0)),
    )
    t = 0.37
    expected = [
        math.sin(math.pi * t) + 0.2 * math.sin(6 * math.pi * t + 0.3),
        0.5 * math.sin(math.pi * t + 1.0),
    ]
    np.testing.assert_allclose(u.disturbance(t), expected, rtol=1e-12)
    np.testing.assert_allclose(u.disturbance_bound(), [1.2, 0.5])


@settings(deadline=None, max_examples=30)
@given(st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6))
def test_truth_parameters_scale_as_documented(errors):
    p = ArmParameters.ericc_like()
    u = Uncertainty(mass_error=errors[:2], inertia_error=errors[2:4], friction_error=errors[4:])
    t = u.truth_parameters(p)
    np.testing.assert_allclose(t.link_masses, np.array(p.link_masses) * (1 + np.array(errors[:2])))
    np.testing.assert_allclose(
        t.link_inertias, np.array(p.link_inertias) * (1 + np.array(errors[2:4]))
    )
    np.testing.assert_allclose(
        t.motor_friction, np.array(p.motor_friction) * (1 + np.array(errors[4:]))
    )
    assert t.lengths == p.lengths and t.gear_ratios == p.gear_ratios


def test_realistic_uncertainty_follows_its_reasoning():
    p = ArmParameters.ericc_like()
    u = Uncertainty.realistic(p)
    assert u.position_resolution[0] == pytest.approx(math.radians(340) / 4096)
    hold = NominalModel(p).gravity(np.zeros(2))
    np.testing.assert_allclose(u.coulomb_friction, 0.03 * hold)
    np.testing.assert_allclose(np.array(u.armature_inductance) / p.armature_resistances, 1e-3)
