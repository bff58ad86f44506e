"""Identifying the ERICC arm's joint amplifier gain from Table IV (PAPER-NOTES 4 and 15).

The paper's joint interface module drives the motors (section IV-A): an amplifier of unknown gain
A sits between the board's output and each armature. The sliding mode controllers do not depend
on it (their model includes it); Table IV's PID, whose gains are fixed in V/rad, does. The rule,
one unknown fitted to one datum:

    A is the root of  IAE_q2(A) + IAE_q3(A) = 14.92 + 15.99 deg*s  (Table IV, PID, no payload),

IAE (40) on the measured positions (as the paper measured it) of Table IV's PID with the paper's
gains, on the ERICC-like arm with amplifier gain A, in the no-payload scenario, averaged over
:data:`N_REFERENCES` 60-s training references (seed :data:`IDENTIFICATION_SEED`, never a test
reference or seed) drawn with the test's bounds (35 deg/s, 10 deg/s^2): a PID's IAE grows with
how fast the reference moves, and the training family's default bounds (15-45 deg/s, 5-20
deg/s^2) with one reference gave A = 1.42 on a slow draw. Found by Brent's method on
:data:`BRACKET`; the result, rounded to two decimals, is
:data:`emran.robots.parameters.ERICC_AMPLIFIER_GAIN`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from emran.experiments.runner import PAPER
from emran.metrics import iae
from emran.robots import ArmParameters
from emran.study import controllers as ctl
from emran.study.closed_loop import DT, run_closed_loop
from emran.study.names import PID
from emran.study.scenarios import paper_scenarios
from emran.trajectory import PAPER_MAX_ACCELERATION, PAPER_MAX_VELOCITY, training_references

__all__ = ["BRACKET", "IDENTIFICATION_SEED", "identify_amplifier_gain", "pid_iae_at_gain"]

IDENTIFICATION_SEED = 300
"""Seed of the training reference and of the sensor noise (distinct from the test seeds)."""
DURATION = 60.0
"""s, the length of the paper's test runs, so that the IAE integrals are comparable."""
BRACKET = (1.0, 8.0)
N_REFERENCES = 4


def identification_references(duration: float = DURATION):
    bounds = {"velocity_range": (PAPER_MAX_VELOCITY,) * 2,
              "acceleration_range": (PAPER_MAX_ACCELERATION,) * 2}
    return training_references(IDENTIFICATION_SEED, n=N_REFERENCES, dt=DT, duration=duration,
                               **bounds)


def pid_iae_at_gain(gain: float, duration: float = DURATION) -> np.ndarray:
    """(2,) IAE (deg*s, measured positions) of Table IV's PID, mean over the identification
    runs."""
    params = ArmParameters.ericc_like().replace(amplifier_gain=float(gain))
    uncertainty = paper_scenarios(params)["no_payload"].uncertainty
    out = []
    for i, reference in enumerate(identification_references(duration)):
        res = run_closed_loop(ctl.pid(DT, params.voltage_limit), "analytic", params,
                              uncertainty, IDENTIFICATION_SEED + i, reference)
        out.append(iae(res.q_measured - res.q_ref, DT))
    return np.mean(out, axis=0)


def paper_pid_iae() -> float:
    """Table IV's PID without payload, summed over both joints (deg*s)."""
    return float(sum(PAPER["table3"][PID]["no_payload"].values()))


def identify_amplifier_gain(duration: float = DURATION, xtol: float = 1e-3) -> float:
    """The rule of the module docstring: the gain A at which the PID's summed IAE equals the
    paper's."""
    target = paper_pid_iae()
    return float(brentq(lambda a: float(np.sum(pid_iae_at_gain(a, duration))) - target,
                        *BRACKET, xtol=xtol))


if __name__ == "__main__":
    gain = identify_amplifier_gain()
    print(f"amplifier gain {gain:.4f}: PID IAE {pid_iae_at_gain(gain)} deg*s "
          f"(paper sum {paper_pid_iae():.2f})")
