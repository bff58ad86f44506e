"""The joint amplifier: the motor sees A u on both plants, and A of ericc_like() is Table IV's."""

import numpy as np
import pytest

from emran.experiments.amplifier import BRACKET, paper_pid_iae, pid_iae_at_gain
from emran.robots import AnalyticPlant, ArmParameters, MujocoPlant, NominalModel, Uncertainty
from emran.robots.parameters import ERICC_AMPLIFIER_GAIN


def test_presets_and_validation():
    assert ArmParameters.siciliano().amplifier_gain == 1.0
    assert ArmParameters.ericc_like().amplifier_gain == ERICC_AMPLIFIER_GAIN
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="amplifier_gain"):
            ArmParameters.siciliano().replace(amplifier_gain=bad)


# the MuJoCo twin has no armature inductance: it is tried without one only
@pytest.mark.parametrize(("plant_cls", "inductance"), [
    (AnalyticPlant, 0.0), (AnalyticPlant, 1e-3), (MujocoPlant, 0.0)])
def test_plant_with_gain_a_is_the_plant_without_driven_by_a_u(plant_cls, inductance):
    """Commanding u through an amplifier of gain A moves the arm as A u without one (the
    disturbance, a voltage at the amplifier's input, included)."""
    bare = ArmParameters.ericc_like().replace(amplifier_gain=1.0)
    unc = Uncertainty(armature_inductance=inductance,
                      disturbance_amplitude=((0.2, 0.1),), disturbance_frequency=(0.5,),
                      disturbance_phase=((0.0, 1.0),))
    a = 1.7
    with_amp = plant_cls(bare.replace(amplifier_gain=a), unc, seed=0)
    without = plant_cls(bare, unc.replace(disturbance_amplitude=((a * 0.2, a * 0.1),)), seed=0)
    for plant in (with_amp, without):
        plant.reset([0.2, -0.3])
    u = np.array([1.0, -0.5])
    for _ in range(30):
        with_amp.step(u)
        without.step(a * u)
    np.testing.assert_allclose(with_amp.state[0], without.state[0], rtol=1e-9, atol=1e-12)


def test_nominal_input_gain_scales_with_the_amplifier():
    bare = ArmParameters.ericc_like().replace(amplifier_gain=1.0)
    q = np.array([0.3, -0.4])
    np.testing.assert_allclose(NominalModel(bare.replace(amplifier_gain=2.5)).g(q),
                               2.5 * NominalModel(bare).g(q), rtol=1e-12)


def test_ericc_gain_is_the_root_of_the_identification_rule():
    """The rule of emran.experiments.amplifier: Table IV's PID without payload gives the paper's
    summed IAE at A. The IAE falls as A grows, so the residual changes sign across the stored
    value's rounding (two decimals)."""
    target = paper_pid_iae()
    below = float(np.sum(pid_iae_at_gain(ERICC_AMPLIFIER_GAIN - 0.01))) - target
    above = float(np.sum(pid_iae_at_gain(ERICC_AMPLIFIER_GAIN + 0.01))) - target
    assert below > 0 > above
    assert BRACKET[0] < ERICC_AMPLIFIER_GAIN < BRACKET[1]
