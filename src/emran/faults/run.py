"""``run_faults``: every controller through every fault of :data:`~emran.faults.injection.KINDS`.

The protocol, fixed before it was run:

- the arm, its nominal model, the no-payload scenario's truth (model errors, sensor noise and
  quantisation of :meth:`emran.robots.Uncertainty.realistic`) and the test reference of
  ``emran reproduce``; the same plant seed for every run, so that a faulted run and the same
  controller's fault-free run see the same sensor noise;
- the controllers and their tuning are the benchmark's (:mod:`emran.bench.controllers`: the
  networks trained online on training references, the computed torque and the boundary-layer
  SMC tuned on a training reference by the same grid searches);
- one fault per run, starting at ``t0`` (20 s; 2 s with ``quick``), each with its own window
  (:func:`fault_windows`);
- per run: IAE during the window and over a fixed horizon after it (5 s; 2 s with ``quick``),
  both beside the fault-free run's over the same samples; the time to return to the pre-fault
  error band (:func:`recovery_time`); the non-finite voltages (must be 0); max |u| (must be
  <= U_M); the learner's size.

A controller **survives** a fault when its voltages stay finite and within U_M, the arm stays in
its workspace and the error returns to the band before the run ends.
"""

from __future__ import annotations

import platform
import time

import numpy as np

import emran
from emran.bench.controllers import TABLE, Arm, build, pretrained_estimator, tune
from emran.faults.injection import KINDS, Fault, FaultyPlant, LearnerReset, innermost_network
from emran.metrics import iae
from emran.network import EMRAN
from emran.provenance import provenance
from emran.robots import TWO_LINK_ARMS, NominalModel
from emran.sim import simulate
from emran.study.names import PID_RETUNED
from emran.study.scenarios import paper_scenarios
from emran.trajectory import WORKSPACE, paper_reference

__all__ = ["fault_windows", "recovery_time", "run_faults"]

DT = 0.01
PLANT_SEED = 1
"""Sensor-noise seed of every run (the networks are trained with seed 0)."""
BAND_LOOKBACK = 2.0
"""s before the fault over which the pre-fault error band is taken."""
STAY_IN_BAND = 1.0
"""s the error must stay in the band to count as returned."""
BAND_TOLERANCE = 1.1
"""The band is widened by 10 %: a faulted run whose error stays within 10 % of the fault-free
run's (the same noise, slightly different samples) has returned."""
WORKSPACE_MARGIN = 0.2
"""rad beyond the references' workspace the arm may reach before a run counts as lost."""


def fault_windows(t0: float, window: float, duration: float, dt: float = DT) -> dict[str, Fault]:
    """The fault of each kind, from sample round(t0 / dt): one sample (the spikes), 50 ms
    (dropout), 1 s (stuck tachometer), ``window`` s (quantisation, saturation, payload), two
    samples (the late control), to the end (gain loss), one sample (the learner reset).

    >>> faults = fault_windows(2.0, 1.0, 6.0)
    >>> faults["sensor dropout"].start, faults["sensor dropout"].stop
    (200, 205)
    >>> faults["actuator gain loss"].stop
    600
    """
    k0, end = round(t0 / dt), round(duration / dt)
    length = {"position spike": 1, "tachometer spike": 1, "sensor dropout": round(0.05 / dt),
              "tachometer stuck": round(1.0 / dt), "coarser quantisation": round(window / dt),
              "actuator saturation": round(window / dt), "actuator gain loss": end - k0,
              "payload": round(window / dt), "missed sample": 2, "learner reset": 1}
    return {kind: Fault(kind, k0, min(end, k0 + length[kind])) for kind in KINDS}


def recovery_time(error, clean_error, fault: Fault, dt: float = DT) -> float | None:
    """s from the fault's end (its start if it lasts to the end of the run) until ||e||_inf stays
    within the band for :data:`STAY_IN_BAND` s; None if it never does.

    The band at sample k is :data:`BAND_TOLERANCE` max(B, ||e_clean(k)||_inf): B the largest
    error of the :data:`BAND_LOOKBACK` s before the fault, e_clean the same controller's
    fault-free run (so a move of the reference that raises every controller's error is not
    counted against it).

    >>> e = np.zeros((100, 1)); e[50:60] = 1.0; e[:40] = 0.1
    >>> recovery_time(e, np.zeros((100, 1)), Fault("payload", 50, 55), dt=0.1)
    0.5
    """
    size = np.abs(error).max(axis=1)
    clean = np.abs(clean_error).max(axis=1)
    lookback = max(0, fault.start - round(BAND_LOOKBACK / dt))
    band = size[lookback : fault.start].max(initial=0.0)
    inside = size <= BAND_TOLERANCE * np.maximum(band, clean)
    origin = fault.start if fault.stop >= size.size else fault.stop
    stay = round(STAY_IN_BAND / dt)
    for k in range(origin, size.size):
        if inside[k : k + stay].all():
            return round((k - origin) * dt, 10)
    return None


def _interval_iae(error, start, stop, dt=DT) -> float | None:
    """IAE over samples [start, stop) in deg s summed over the joints; None for no samples."""
    return float(iae(error[start:stop], dt).sum()) if stop > start else None


def _learner_size(result) -> int | None:
    neurons = result.n_neurons
    return None if neurons[-1] < 0 else int(neurons[-1])


def _score(result, clean, fault: Fault, horizon: int, voltage_limit: float) -> dict:
    error, clean_error = result.tracking_error, clean.tracking_error
    after = (fault.stop, min(result.u.shape[0], fault.stop + horizon))
    finite_q = np.isfinite(result.q).all()
    in_workspace = bool(finite_q and np.all((result.q >= WORKSPACE[:, 0] - WORKSPACE_MARGIN)
                                            & (result.q <= WORKSPACE[:, 1] + WORKSPACE_MARGIN)))
    recovered = recovery_time(error, clean_error, fault) if in_workspace else None
    non_finite = int(np.size(result.u) - np.isfinite(result.u).sum())
    max_u = float(np.nanmax(np.abs(result.u))) if non_finite < np.size(result.u) else None
    return {
        "iae_during": _interval_iae(error, fault.start, fault.stop),
        "iae_during_clean": _interval_iae(clean_error, fault.start, fault.stop),
        "iae_after": _interval_iae(error, *after),
        "iae_after_clean": _interval_iae(clean_error, *after),
        "recovery_s": recovered,
        "non_finite_u": non_finite,
        "max_abs_u": max_u,
        "voltage_limit": voltage_limit,
        "in_workspace": in_workspace,
        "neurons": _learner_size(result),
        "survived": bool(non_finite == 0 and max_u is not None and max_u <= voltage_limit
                         and in_workspace and recovered is not None),
    }


def _fresh_network(network):
    return EMRAN(network.n_inputs, network.n_outputs, config=network.config, seed=network.seed,
                 backend=network.backend)


def run_faults(robot: str = "ericc_like", quick: bool = False, progress=None) -> dict:
    """Run the protocol above; returns the results (JSON-ready, ``faults.json``'s content).

    ``progress(done, total, label)`` is called after each run when given.
    """
    if robot not in TWO_LINK_ARMS:
        raise ValueError(f"robot must be one of {sorted(TWO_LINK_ARMS)}, got {robot!r}")
    started = time.perf_counter()
    duration, t0, window, horizon_s = (6.0, 2.0, 1.0, 2.0) if quick else (60.0, 20.0, 10.0, 5.0)
    params = TWO_LINK_ARMS[robot]()
    arm = Arm(params, NominalModel(params), paper_scenarios(params),
              paper_reference(DT, duration=duration), "analytic", coarse_bounds=quick)
    base = arm.scenarios["no_payload"].uncertainty
    bounds = arm.bounds(base.replace(payload_mass=2.0))
    tuned, _ = tune(arm, quick, lambda: None)
    n_train, train_s = (1, 2.0) if quick else (4, 60.0)
    trained = {"NN": pretrained_estimator(arm, False, 0, n_train, train_s),
               "residual": pretrained_estimator(arm, True, 0, n_train, train_s)}
    names = [name for name in TABLE if name != PID_RETUNED or name in tuned]
    faults = fault_windows(t0, window, duration)
    horizon = round(horizon_s / DT)
    voltage_limit = float(params.voltage_limit)
    total, done = len(names) * (len(faults) + 1), 0

    def tick(label):
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, label)

    table = {}
    for name in names:
        clean = simulate(arm.plant(base, PLANT_SEED), build(name, arm, bounds, trained, tuned),
                         arm.reference)
        tick(name)
        for kind, fault in faults.items():
            controller = build(name, arm, bounds, trained, tuned)
            truth = base
            if kind == "payload":
                truth = base.replace(payload_mass=2.0, payload_time=fault.start * DT,
                                     payload_drop_time=fault.stop * DT)
            if kind == "learner reset":
                controller = LearnerReset(controller, fault.start, _fresh_network)
            plant = FaultyPlant(arm.plant(truth, PLANT_SEED), fault, base.position_resolution,
                                base.velocity_resolution)
            result = simulate(plant, controller, arm.reference)
            table.setdefault(kind, {})[name] = _score(result, clean, fault, horizon,
                                                      voltage_limit)
            tick(f"{name}: {kind}")
    return {
        "robot": robot, "quick": quick, "controllers": names,
        "faults": {kind: {"what": KINDS[kind], "start_s": f.start * DT, "stop_s": f.stop * DT}
                   for kind, f in faults.items()},
        "table": table,
        "settings": {"duration_s": duration, "fault_start_s": t0, "window_s": window,
                     "horizon_after_s": horizon_s, "band_lookback_s": BAND_LOOKBACK,
                     "stay_in_band_s": STAY_IN_BAND, "plant_seed": PLANT_SEED,
                     "training_seed": 0, "voltage_limit": voltage_limit,
                     "tuned": {k: list(v) if isinstance(v, tuple) else v
                               for k, v in tuned.items()},
                     "trained_neurons": {
                         kind: innermost_network(trained[kind])[1].n_neurons
                         for kind in ("NN", "residual")}},
        "versions": {"emran": emran.__version__, "numpy": np.__version__,
                     "python": platform.python_version()},
        "provenance": provenance(),
        "elapsed_s": time.perf_counter() - started,
    }
