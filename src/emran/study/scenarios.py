"""The paper's three test scenarios on the ERICC-like arm, and the uncertainty set behind them.

The uncertainty set was fixed from physical reasoning before any closed-loop result was looked at,
never fitted to the paper's numbers:

- the base truth is :meth:`emran.robots.Uncertainty.realistic`: 12-bit potentiometer ADC over a
  340 deg span with 0.5 LSB of wiper noise, 12-bit tachometer ADC over +-70 deg/s with 0.2 deg/s of
  ripple, link masses +-5 %, inertias +10 %, viscous friction +20 %, Coulomb friction at 3 % of the
  stretched arm's holding torque, armature time constant 1 ms;
- ``payload``: a 2 kg point mass at the tip, carried for the whole run (section IV-C: "the robot
  moves a payload of 2 Kg"); the nominal model does not know it;
- ``disturbance``: a time-varying voltage added to both inputs (Figs. 12-14), two sines per joint:
  a slow one (0.1 Hz, 10 % of U_M: amplifier offset and supply drift) and a faster one (0.5 Hz,
  5 % of U_M: load-dependent supply ripple), with different phases on the two joints; sized at
  the motor as before the amplifier was identified, and applied at the amplifier's input (where
  the model's bounds put it) divided by ``amplifier_gain`` (PAPER-NOTES 15).

Seeds vary only the sensor noise. The sector of each scenario is computed from the nominal model
and that scenario's uncertainty set over the references' workspace (PAPER-NOTES 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emran.robots import ArmParameters, ModelBounds, NominalModel, Uncertainty
from emran.trajectory import PAPER_MAX_ACCELERATION, PAPER_MAX_VELOCITY, WORKSPACE

__all__ = ["SCENARIOS", "Scenario", "paper_scenarios", "scaled_uncertainty", "sector_bounds"]

SCENARIOS = ("no_payload", "payload", "disturbance")
PAYLOAD_MASS = 2.0
"""kg, at the tip (section IV-C)."""

SPEED_MARGIN = 1.5
"""The workspace of the bounds admits joint speeds up to 1.5 x the reference's 35 deg/s: the arm
lags or leads the reference while it corrects an error."""

ACCELERATION_MARGIN = 5.0
"""... and accelerations up to 5 x the reference's 10 deg/s^2 for the discretisation term of rho_f
(PAPER-NOTES 9); bounding it by every acceleration the voltages allow instead gives a sector wider
than U_M, inside which the reaching term of (31) could never act."""


@dataclass(frozen=True)
class Scenario:
    """A named test condition: what the true arm differs in from the nominal model."""

    name: str
    title: str
    uncertainty: Uncertainty


def scaled_uncertainty(base: Uncertainty, scale: float = 1.0, noise: float = 1.0) -> Uncertainty:
    """``base`` with its model errors times ``scale`` and its sensor noise times ``noise``.

    Model errors are the relative parameter errors and the Coulomb friction (not the payload,
    which is a scenario of its own); sensor noise is the noise and quantisation of both sensors.
    Used by the sweeps.
    """
    def times(values, factor):
        return tuple(factor * np.asarray(values, dtype=float))

    return base.replace(
        mass_error=times(base.mass_error, scale), inertia_error=times(base.inertia_error, scale),
        friction_error=times(base.friction_error, scale),
        coulomb_friction=times(base.coulomb_friction, scale),
        position_noise=times(base.position_noise, noise),
        velocity_noise=times(base.velocity_noise, noise),
        position_resolution=times(base.position_resolution, noise),
        velocity_resolution=times(base.velocity_resolution, noise))


def paper_scenarios(params: ArmParameters, scale: float = 1.0,
                    noise: float = 1.0) -> dict[str, Scenario]:
    """The three scenarios of section IV-C on the arm ``params`` (see the module docstring)."""
    base = scaled_uncertainty(Uncertainty.realistic(params), scale, noise)
    u_max = params.voltage_limit / params.amplifier_gain  # referred to the amplifier's input
    return {
        "no_payload": Scenario("no_payload", "no payload", base),
        "payload": Scenario("payload", "2 kg payload",
                            base.replace(payload_mass=PAYLOAD_MASS)),
        "disturbance": Scenario(
            "disturbance", "time-varying voltage disturbance",
            base.replace(disturbance_amplitude=((0.10 * u_max, 0.10 * u_max),
                                                (0.05 * u_max, 0.05 * u_max)),
                         disturbance_frequency=(0.1, 0.5),
                         disturbance_phase=((0.0, np.pi / 3), (np.pi / 2, 0.0)))),
    }


def sector_bounds(model: NominalModel, uncertainty: Uncertainty, dt: float) -> ModelBounds:
    """g_min, g_M, rho_f, rho_g and rho_s of (32) for ``uncertainty`` over the references'
    workspace (PAPER-NOTES 9), with the margins above."""
    qd_max = np.full(2, SPEED_MARGIN * PAPER_MAX_VELOCITY)
    return model.bounds(WORKSPACE[:, 0], WORKSPACE[:, 1], qd_max, uncertainty, dt=dt,
                        qdd_max=np.full(2, ACCELERATION_MARGIN * PAPER_MAX_ACCELERATION))
