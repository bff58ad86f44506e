"""The conditions of ``emran conditions`` (issue 24): each a declared change of the truth (the
arm's :class:`~emran.robots.Uncertainty`, the plant) and/or of the task, chosen to stress what the
time-delay estimate n_hat(k) = n(k-1) assumes: that n changes little over one sample.

The registry (:data:`CONDITIONS`) was fixed before any result of the study was looked at
(PAPER-NOTES 28). Every condition starts from one of the shipped scenarios (the paper's base
truth, its 2 kg payload or its voltage disturbance, :mod:`emran.study.scenarios` and
:func:`emran.study.robot_setup.robot_scenarios`) and changes:

- the sensors: the noise's standard deviation (``noise``), the position ADC's step
  (``position_step``: a coarser encoder);
- the friction: the Coulomb level (``coulomb``) and a Stribeck term (``stribeck``: F_s - F_c as a
  multiple of the condition's F_c, and its velocity ``stribeck_velocity``; the analytic plant
  only);
- a voltage disturbance of its own (``disturbance``: (Hz, fraction of U_M) per sine, replacing
  the scenario's), sized at the amplifier's input as the shipped one;
- a one-sample actuator delay (``actuator_delay``, the plant's
  :class:`~emran.robots.plant.ActuatorDelay`);
- the sampling time ``dt`` (the controller's and the plant's: the law, the sector and the
  references are computed at it);
- the task: ``period`` makes every reference (training, validation and test) its first cycle
  repeated (:func:`periodic`), the case a learned map should anticipate.

The controller is designed from the nominal model as for the shipped scenarios: its sector is
computed from the nominal model and the condition's truth (PAPER-NOTES 9; the delay and the
sampling time enter only through the truth the bounds see and ``dt``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from emran.robots import Uncertainty
from emran.study.closed_loop import DT
from emran.trajectory import PAPER_MAX_ACCELERATION, PAPER_MAX_VELOCITY
from emran.trajectory.reference import Reference, generate

__all__ = ["CONDITIONS", "Condition", "condition", "periodic", "truth_of"]

FAST_SINES = ((1.0, 0.05), (3.0, 0.05), (10.0, 0.025))
"""(Hz, fraction of U_M) of the fast disturbance: 1, 3 and 10 Hz at 5, 5 and 2.5 % of U_M (the
shipped one is 0.1 and 0.5 Hz at 10 and 5 %); at 10 Hz and T = 0.01 s its phase moves 0.63 rad
per sample, so n(k-1) misses it by more than half its amplitude."""
STRIBECK_VELOCITY = 0.02
"""rad/s (1.1 deg/s): the Stribeck velocity of the ``stribeck`` condition, inside the range of
0.001-0.1 rad/s of Armstrong-Helouvry et al. (1994) and below the references' speeds, so that
the friction peaks and falls at every start and reversal."""
PERIOD = 24.0
"""s: a periodic task's cycle, of which the first half follows the base reference and the
second returns to its start posture and rests (:func:`periodic`)."""
PERIODIC_CYCLES = 3
"""Cycles a periodic task's test reference holds, whatever the study's test duration."""


@dataclass(frozen=True)
class Condition:
    """A named change of the truth and/or the task (module docstring); the defaults change
    nothing."""

    name: str
    title: str
    stresses: str
    """What of the time-delay estimate's assumption it stresses, in a few words."""
    scenario: str = "no_payload"
    noise: float = 1.0
    position_step: float = 1.0
    coulomb: float = 1.0
    stribeck: float = 0.0
    stribeck_velocity: float = STRIBECK_VELOCITY
    disturbance: tuple = ()
    actuator_delay: int = 0
    dt: float = DT
    period: float | None = None
    analytic_only: bool = False
    """Whether it needs the analytic plant (the Stribeck term): not run on an n-joint robot."""

    def describe(self) -> dict:
        """The condition as JSON-ready data (every field)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _conditions(*items: Condition) -> dict:
    return {c.name: c for c in items}


CONDITIONS = _conditions(
    Condition("nominal", "no payload (shipped)", "none: the base truth", "no_payload"),
    Condition("payload", "2 kg payload (shipped)", "a large constant n", "payload"),
    Condition("disturbance", "0.1 + 0.5 Hz voltage disturbance (shipped)",
              "a slow time-varying n", "disturbance"),
    Condition("fast_disturbance", "1-10 Hz voltage disturbance",
              "n changing within a sample", disturbance=FAST_SINES),
    Condition("noise_x4", "sensor noise x4", "noise in n(k-1)", noise=4.0),
    Condition("noise_x10", "sensor noise x10", "noise in n(k-1)", noise=10.0),
    Condition("coarse_encoder", "position ADC step x4 (10-bit)", "quantisation in n(k-1)",
              position_step=4.0),
    Condition("dt_0.02", "sampling T = 0.02 s", "n changing more per sample", dt=0.02),
    Condition("dt_0.05", "sampling T = 0.05 s", "n changing more per sample", dt=0.05),
    Condition("actuator_delay", "one-sample actuator delay",
              "n(k) driven by the last change of u", actuator_delay=1),
    Condition("coulomb_x5", "Coulomb friction x5", "a jump of n at each reversal",
              coulomb=5.0),
    Condition("coulomb_x15", "Coulomb friction x15", "a jump of n at each reversal",
              coulomb=15.0),
    Condition("stribeck", "Coulomb x5 and a Stribeck term (F_s = 2 F_c)",
              "a fast, speed-dependent n near rest", coulomb=5.0, stribeck=1.0,
              analytic_only=True),
    Condition("periodic", "periodic task (the same cycle repeated)",
              "nothing: a learned map can anticipate n", period=PERIOD),
)
"""Every condition of the study, by name, in the order of the report's settings."""


def condition(name: str) -> Condition:
    """The condition ``name`` of :data:`CONDITIONS` (ValueError naming the others)."""
    if name not in CONDITIONS:
        raise ValueError(f"condition: expected one of {list(CONDITIONS)}, got {name!r}")
    return CONDITIONS[name]


def truth_of(cond: Condition, base: Uncertainty, u_max) -> Uncertainty:
    """The truth of ``cond``: the scenario's ``base`` truth with the condition's changes; the
    disturbance's amplitudes are fractions of ``u_max`` (n,), the input limit in the units of
    ``Uncertainty.disturbance_amplitude`` (the 2-link arm's at its amplifier's input).

    >>> u = truth_of(CONDITIONS["noise_x4"], Uncertainty(velocity_noise=0.01), [10.0, 10.0])
    >>> u.velocity_noise
    (0.04, 0.04)
    """
    def times(values, factor):
        return tuple(float(factor) * np.asarray(values, dtype=float))

    coulomb = times(base.coulomb_friction, cond.coulomb)
    changes = dict(
        position_noise=times(base.position_noise, cond.noise),
        velocity_noise=times(base.velocity_noise, cond.noise),
        position_resolution=times(base.position_resolution, cond.position_step),
        coulomb_friction=coulomb,
        stribeck_friction=times(coulomb, cond.stribeck),
        stribeck_velocity=cond.stribeck_velocity,
        actuator_delay=cond.actuator_delay)
    if cond.disturbance:
        u_max = np.asarray(u_max, dtype=float)
        joints = np.arange(base.n_joints)
        sines = np.array(cond.disturbance, dtype=float)
        changes.update(
            disturbance_amplitude=sines[:, 1:2] * u_max[None, :],
            disturbance_frequency=tuple(sines[:, 0]),
            # fixed phases, different per sine and joint (as the shipped disturbance's)
            disturbance_phase=np.array([[(i + 1) * j * math.pi / 3 + i * math.pi / 4
                                         for j in joints] for i in range(len(sines))]))
    return base.replace(**changes)


def periodic(base: Reference, period: float, duration: float) -> Reference:
    """The task of a periodic condition: a cycle of ``base`` repeated over ``duration`` s.

    The cycle follows ``base``'s targets (and bounds) for its first half period, then goes
    back to ``base``'s start posture within the paper's bounds (35 deg/s, 10 deg/s^2) and rests
    there; it lasts ``period`` s, or longer if the return needs it (to the first sample at rest
    at the start after the half period, plus 1 s). Every cycle is the same samples, so the
    reference is periodic.

    >>> from emran.trajectory import paper_reference
    >>> ref = periodic(paper_reference(0.01, 30.0), 24.0, 72.0)
    >>> ref.n_samples, bool(np.allclose(ref.q[0], ref.q[2400])), bool(ref.qd[2399].any())
    (7200, True, False)
    """
    dt, n = base.dt, base.n_joints
    half = int(round(0.5 * period / dt))
    if half >= base.n_samples:
        raise ValueError(f"base: a {period} s cycle needs a reference of more than "
                         f"{0.5 * period} s, got {base.n_samples * dt} s")
    start = base.q[0]
    length = 3 * int(round(period / dt))  # room for the return; cut below
    targets = np.empty((length, n))
    targets[:half] = base.targets[:half]
    targets[half:] = start
    velocity = np.empty((length, n))
    acceleration = np.empty((length, n))
    velocity[:half], acceleration[:half] = base.max_velocity[:half], base.max_acceleration[:half]
    velocity[half:], acceleration[half:] = PAPER_MAX_VELOCITY, PAPER_MAX_ACCELERATION
    cycle = generate(targets, dt, velocity, acceleration, initial_position=start)
    rest = np.all(np.isclose(cycle.q, start, atol=1e-12, rtol=0.0), axis=1) & np.all(
        cycle.qd == 0.0, axis=1)
    moving = np.flatnonzero(~rest[half:])
    settled = half + (int(moving[-1]) + 1 if moving.size else 0)
    m = max(int(round(period / dt)), settled + int(round(1.0 / dt)))
    if m > length:
        raise ValueError("base: the cycle does not come back to rest within the room allowed")
    repeats = int(math.ceil(duration / dt / m))
    total = int(round(duration / dt))

    def tiled(values):
        return np.tile(values[:m], (repeats, 1))[:total]

    # the two samples after the end: sample i of the task is sample i mod m of the cycle
    ahead = [total % m, (total + 1) % m]
    return Reference(dt=dt, time=dt * np.arange(total), q=tiled(cycle.q), qd=tiled(cycle.qd),
                     qdd=tiled(cycle.qdd), targets=tiled(cycle.targets),
                     max_velocity=tiled(cycle.max_velocity),
                     max_acceleration=tiled(cycle.max_acceleration),
                     q_ahead=cycle.q[ahead], qd_ahead=cycle.qd[ahead])
