"""Tuning the closed-loop EMRAN settings on training references only.

Table I was tuned "by trial and error" (section IV-B) for the ERICC arm, its sensors and its
uncertainty; on our arm its thresholds sit below the sensor noise of n(k) (PAPER-NOTES 14 and
section 3), so the network grows on noise and the AEKF's process noise collapses. This module
chooses the settings again, by a procedure fixed before it was run:

**Data.** Only the training family of references (:func:`emran.trajectory.training_references`):
the network is trained on ``n_training`` references of seed :data:`TRAINING_SEED` with the
payload protocol of the candidate (as :meth:`~emran.study.paper_setup.PaperSetup.train` does
in ``reproduce``), then a copy of it controls the arm along one held-out reference of seed
:data:`VALIDATION_SEED` in each of the three scenarios (no payload, 2 kg, disturbance), keeping
on learning, as the tests do. The plant's sensor-noise seeds are those seeds too, distinct from
the test seeds 0, 1, .... The test reference (:func:`emran.trajectory.paper_reference`) is never
used.

**Objective.** J = (sum over the six cells, scenario x joint, of IAE(NN-SMC) / IAE(TDE-SMC)
on the same validation run) x (1 + :data:`NEURON_PENALTY` x max(0, N - :data:`NEURON_TARGET`)),
N the largest neuron count seen in training or validation; a run that leaves the finite numbers
gets J = inf. The ratio to TDE-SMC (run once per scenario on the validation reference) weights
the cells equally, as the reproduction's targets do: a first 5-s structural check showed summed
raw IAEs dominated by the disturbance scenario (about 10x the others). The control
total variation (chattering) and the final AEKF noise statistics are recorded, not optimised.
During the search the network is capped at :data:`SAFETY_CAP` neurons, only to bound the run
time of hopeless candidates (the penalty already rejects them).

**Search.** One pass of coordinate search over :data:`COORDINATES`, starting from Table I with
the protocol of ``reproduce`` before tuning: along each coordinate every value is tried with
the others at their current best, and the best value is kept (ties keep the earlier value).
The AEKF (EMRANAEKF) and the plain EKF (Table V) get the same coordinates and the same number
of candidates; only the meaning of the noise coordinates differs: for the AEKF they are the
floor of the one-stage process-noise estimate and the initial R, for the EKF the constant q and R.

Budget: 20 candidates per variant, each 3 training + 3 validation runs of 30 s, plus 3 TDE-SMC
runs: 123 runs of 30 s per variant (about 5 minutes for both on two busy cores). Run it with
``python -m emran.experiments.tuning`` (both variants in parallel); the outcome is recorded in
:func:`emran.study.controllers.network_config`.
"""

from __future__ import annotations

import math
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from emran.metrics import control_total_variation, iae
from emran.network import EMRAN, EMRANConfig
from emran.study import controllers as ctl
from emran.study.closed_loop import DT
from emran.study.paper_setup import PaperSetup
from emran.study.scenarios import SCENARIOS
from emran.trajectory import training_references

__all__ = ["COORDINATES", "Candidate", "Evaluation", "evaluate", "tune", "tune_both"]

TRAINING_SEED = 100
VALIDATION_SEED = 200
NEURON_TARGET = 20
NEURON_PENALTY = 0.1
"""Relative penalty per neuron above the target (the reproduction's target: at most 20 neurons)."""
SAFETY_CAP = 60

# Commensurate scales of chi(k) = [q2, q3, u_n2, u_n3, n2, n3] (PAPER-NOTES 14), from physical
# reasoning, not from data: q by 0.5 rad (a third of the workspace span); n by 5e-3 rad/s, the
# std of n(k) when it is tachometer noise differenced (sqrt(2) x 0.2 deg/s); u_n by the voltage
# that cancels such an n, 5e-3 / (T g_min) with g_min ~ 10 (rad/s^2)/V.
COMMENSURATE = (0.5, 0.5, 0.05, 0.05, 5e-3, 5e-3)
# The same with u_n and n weighted ten times less than q: the network sees mostly the posture.
POSTURE_WEIGHTED = (0.5, 0.5, 0.5, 0.5, 5e-2, 5e-2)


def _thresholds(factor):
    """E1, E2 of Table I times ``factor``, as (field, value) pairs (hashable)."""
    return (("error_threshold", 4e-4 * factor), ("rms_threshold", 3e-4 * factor))


COORDINATES = (
    ("payloads", [(0.0, 1.0, 2.0), (0.0,), (1.0, 2.0, 0.0)]),
    ("input_scale", [None, COMMENSURATE, POSTURE_WEIGHTED]),
    ("distance_threshold", [0.3, 0.6, 1.2]),
    ("thresholds", [_thresholds(1.0), _thresholds(10.0), _thresholds(30.0)]),
    ("process_noise", [None, 1e-5, 1e-4, 1e-3]),
    ("measurement_noise0", [1e-3, 1e-4, 2.5e-5]),
    ("p0", [0.2, 0.02, 1.0]),
    ("overlap", [0.4, 0.8, 1.2]),
    ("pruning", [(("prune_threshold", 3e-3), ("prune_window", 100)),
                 (("prune_threshold", 1e-2), ("prune_window", 100)),
                 (("prune_threshold", 3e-3), ("prune_window", 400))]),
)
"""The grid: (coordinate, values), the first value being Table I (or the untuned protocol).

``payloads`` is the training protocol (kg per training reference, the last one is the payload
the tests start from); ``thresholds`` scales E1 and E2 together (both compare errors of n with
the same noise); ``process_noise`` is the AEKF's ``process_noise_floor`` (None = 0, Table I's
q(0) = 8e-3 kept as the start) or the EKF's constant ``process_noise0`` (None = 8e-3)."""


@dataclass(frozen=True)
class Candidate:
    """One point of the grid: a value per coordinate (missing coordinates are at Table I)."""

    values: tuple = ()

    def get(self, name):
        return dict(self.values).get(name, dict(COORDINATES)[name][0])

    def with_value(self, name, value) -> Candidate:
        """This candidate with coordinate ``name`` at ``value`` (Table I values are not stored,
        so equal settings are equal candidates)."""
        values = {**dict(self.values), name: value}
        if value == dict(COORDINATES)[name][0]:
            del values[name]
        return Candidate(tuple(sorted(values.items(), key=lambda kv: _ORDER[kv[0]])))

    def config(self, adaptive: bool) -> EMRANConfig:
        """The EMRANConfig of this candidate (Table I for the untouched fields)."""
        changes = {"input_scale": self.get("input_scale"),
                   "distance_threshold": self.get("distance_threshold"),
                   "measurement_noise0": self.get("measurement_noise0"),
                   "p0": self.get("p0"), "overlap": self.get("overlap"),
                   **dict(self.get("thresholds")), **dict(self.get("pruning"))}
        q = self.get("process_noise")
        if adaptive:
            changes["process_noise_floor"] = 0.0 if q is None else q
        elif q is not None:
            changes["process_noise0"] = q
        return EMRANConfig.paper(adaptive=adaptive, **changes)


_ORDER = {name: i for i, (name, _) in enumerate(COORDINATES)}


@dataclass
class Evaluation:
    """What one candidate did on the training family of references."""

    candidate: Candidate
    objective: float
    iae: dict = field(default_factory=dict)
    """scenario -> [q2, q3] IAE of the validation run, deg*s."""
    total_variation: dict = field(default_factory=dict)
    """scenario -> [q2, q3] control total variation of the validation run, V."""
    max_neurons: int = 0
    mean_neurons: float = 0.0
    final_noise: dict = field(default_factory=dict)
    """R (per output) and q of the network after training."""


def objective(iaes, reference_iaes, max_neurons: int) -> float:
    """J of the module docstring from the validation IAEs, those of TDE-SMC on the same runs
    (same shape) and the neuron count.

    >>> objective([[1.0, 2.0]], [[2.0, 2.0]], 22)
    1.8
    """
    total = float(np.sum(np.asarray(iaes) / np.asarray(reference_iaes)))
    if not math.isfinite(total):
        return math.inf
    return total * (1.0 + NEURON_PENALTY * max(0, max_neurons - NEURON_TARGET))


def _copy(net: EMRAN) -> EMRAN:
    """An independent copy of a trained network through its saved format."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "network.npz"
        net.save(path)
        return EMRAN.load(path)


def validation_reference(duration: float = 30.0):
    """The held-out reference of the training family the candidates are compared on."""
    return training_references(VALIDATION_SEED, n=1, dt=DT, duration=duration)[0]


def time_delay_iae(exp: PaperSetup, duration: float = 30.0) -> dict:
    """scenario -> [q2, q3] IAE of TDE-SMC on the validation runs (the objective's unit)."""
    out = {}
    for scenario in SCENARIOS:
        res = exp.run(ctl.time_delay(exp.model, exp.bounds[scenario], DT), scenario,
                      VALIDATION_SEED, reference=validation_reference(duration))
        out[scenario] = [float(v) for v in iae(res.tracking_error, DT)]
    return out


def evaluate(exp: PaperSetup, candidate: Candidate, adaptive: bool, reference: dict,
             n_training: int = 3, duration: float = 30.0) -> Evaluation:
    """Train a network with ``candidate`` on the training references, then run the three
    validation scenarios from copies of it; ``reference`` is :func:`time_delay_iae`. See the
    module docstring."""
    config = candidate.config(adaptive).replace(max_neurons=SAFETY_CAP)
    refs = training_references(TRAINING_SEED, n=n_training, dt=DT, duration=duration)
    validation = validation_reference(duration)
    net, neurons = exp.train(adaptive, TRAINING_SEED, config=config, references=refs,
                             payloads=candidate.get("payloads"))
    noise = {"R": [float(v) for v in np.atleast_1d(net.measurement_noise)],
             "q": float(np.mean(net.process_noise))}
    counts = [neurons]
    out = Evaluation(candidate, math.inf, final_noise=noise)
    for scenario in SCENARIOS:
        controller = ctl.sliding_mode(exp.model, exp.bounds[scenario], DT, estimator=_copy(net))
        res = exp.run(controller, scenario, VALIDATION_SEED, reference=validation)
        finite = np.all(np.isfinite(res.q))
        out.iae[scenario] = ([float(v) for v in iae(res.tracking_error, DT)] if finite
                             else [math.inf, math.inf])
        out.total_variation[scenario] = [float(v) for v in control_total_variation(res.u)]
        counts.append(res.n_neurons)
    counts = np.concatenate(counts)
    out.max_neurons = int(counts.max())
    out.mean_neurons = float(counts.mean())
    out.objective = objective([out.iae[sc] for sc in SCENARIOS],
                              [reference[sc] for sc in SCENARIOS], out.max_neurons)
    return out


def tune(adaptive: bool, coordinates=COORDINATES, exp: PaperSetup | None = None,
         n_training: int = 3, duration: float = 30.0, log=None):
    """One pass of coordinate search (module docstring); returns ``(best, history)``.

    ``best`` is the chosen :class:`Evaluation`, ``history`` every evaluation in the order run
    (each distinct candidate is evaluated once). ``coordinates`` may be a sub-grid of
    :data:`COORDINATES` (same names, fewer values), e.g. for a quick check.
    """
    exp = PaperSetup("analytic", quick=True) if exp is None else exp
    reference = time_delay_iae(exp, duration)
    cache: dict = {}
    history = []

    def score(candidate):
        if candidate not in cache:
            cache[candidate] = evaluate(exp, candidate, adaptive, reference, n_training,
                                        duration)
            history.append(cache[candidate])
            if log is not None:
                log(cache[candidate])
        return cache[candidate]

    best = score(Candidate())
    for name, values in coordinates:
        for value in values:
            trial = score(best.candidate.with_value(name, value))
            if trial.objective < best.objective:
                best = trial
    return best, history


def _tune_task(adaptive: bool):
    return tune(adaptive, log=_print_evaluation(adaptive))


def _print_evaluation(adaptive):
    label = "AEKF" if adaptive else "EKF"

    def log(ev):
        print(f"{label}: J={ev.objective:8.3f} neurons max {ev.max_neurons:2d} "
              f"mean {ev.mean_neurons:5.1f} iae {ev.iae} R {ev.final_noise['R']} "
              f"q {ev.final_noise['q']:.2e} {dict(ev.candidate.values)}", flush=True)
    return log


def tune_both(workers: int = 2) -> dict:
    """The AEKF and EKF searches side by side; returns {"AEKF": (best, history), "EKF": ...}."""
    with ProcessPoolExecutor(workers) as pool:
        futures = {label: pool.submit(_tune_task, adaptive)
                   for label, adaptive in (("AEKF", True), ("EKF", False))}
        return {label: f.result() for label, f in futures.items()}


if __name__ == "__main__":
    for label, (best, history) in tune_both().items():
        print(f"{label}: chose {dict(best.candidate.values)} J={best.objective:.3f} "
              f"({len(history)} candidates)")
