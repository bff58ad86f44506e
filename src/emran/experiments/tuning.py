"""One tuner, the same budget for every controller: Optuna's TPE sampler on training references.

The procedure was fixed before it was run:

**Controllers and their spaces** (:data:`SPACES`): the network settings (Table I's thresholds,
the filter: gate, neuron cap and, for the AEKF, its noise estimator; the prior mean of the
estimate, :data:`PRIOR_SPACE`) and the surface of the
NN-SMC, the EKF-EMRAN SMC and the TDE+NN-SMC; Lambda, alpha and theta of the SMC and the
TDE-SMC; the boundary-layer SMC's slopes and in-layer gain; the PID's per-joint kp, ki, kd;
computed torque's per-joint kp, kd. Every one gets the same number of trials, asked in batches
of :data:`BATCH` (run in parallel on a cluster), the trial of slot i suggested by a
:class:`optuna.samplers.TPESampler` seeded by (``seed + its index in TUNED``, i)
(:func:`emran.sweep.tuning.slot_sampler`, so that a resumed tuner suggests what an uninterrupted
one does; until the runs on Dask, one sampler per controller drew every trial in turn), with
:func:`startup_trials` random trials first. A trial whose learner's filter breaks down
(ArithmeticError) counts as failed.

**Nesting** (a revision, PAPER-NOTES 26, made after the tuned table had shown the search,
not the estimator, deciding NN-SMC against TDE-SMC: under the time-delay prior and the guard
the tuned NN-SMC's estimate was the time-delay one at every sample, and the two differed only by
the surface each search found, about 20 dimensions against 5 for the same 40 trials). Where a
controller's space holds another as a special case (:data:`NESTS`), the nested one is tuned
first (:func:`tuning_order`) and its best trial, mapped into the larger space
(:func:`nested_params`: the same surface, the network held near its prior,
:data:`HELD_AT_PRIOR`), is the first trial of the larger one's study (Optuna's
``enqueue_trial``), inside its budget: every controller still gets the same number of trials.

**Data.** Training references only (:func:`emran.trajectory.training_references`): a network is
trained online on ``n_training`` references of seed :data:`TRAINING_SEED` (the reproduction's
protocol, :meth:`emran.study.paper_setup.PaperSetup.train_with`), then every controller follows
one validation reference of seed :data:`VALIDATION_SEED` in each of the three scenarios (no
payload, 2 kg, disturbance), a network keeping on learning from a copy of the trained one. The
network learns under the candidate's own surface. The
plants' sensor-noise seeds are :data:`TRAINING_SEED` and :data:`VALIDATION_SEED`, disjoint from the
test seeds 0, 1, ...; the test reference is never used.

**Objective.** J = (sum over the six scenario x joint cells of IAE / IAE(TDE-SMC with Table II)
on the same validation run), true positions, times 1 + :data:`NEURON_PENALTY` per neuron above
:data:`NEURON_TARGET` (largest count in training and validation, network controllers only). The
ratio to a fixed reference controller weights the cells equally (summed raw IAEs are dominated by
the disturbance scenario). A run that is not finite or leaves the workspace by more than
:data:`WORKSPACE_SLACK` gives J = :data:`FAILED`. During the search a network is capped at
:data:`SAFETY_CAP` neurons (or its own lower cap), only to bound the run time of hopeless
candidates.

The runs of a trial are data (:class:`Run`) and :func:`evaluate_runs` takes a list of them; a
trial (training and validation) is one job (:func:`evaluate_trial`), which :func:`tune` runs in
this process or as one task on a Dask cluster, with the study in an Optuna journal file that
survives a restart (``emran tune --scheduler/--workers/--storage``).
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import emran
from emran.metrics import iae
from emran.network import EMRAN
from emran.study import controllers as ctl
from emran.study import settings as st
from emran.study.closed_loop import DT
from emran.study.paper_setup import PaperSetup
from emran.study.scenarios import SCENARIOS
from emran.trajectory import WORKSPACE, training_references

__all__ = ["ADAPTIVE_SPACE", "BATCH", "FILTER_SPACE", "HELD_AT_PRIOR", "NESTS", "NETWORKED",
           "PRIOR_SPACE", "GUARDED", "SPACES", "TUNED", "Choice",
           "Run", "evaluate_runs", "evaluate_trial", "nested_params", "objective", "search_cap",
           "study_name", "suggest", "tune", "tuning_order"]

TRAINING_SEED = 100
VALIDATION_SEED = 200
NEURON_TARGET = 20
NEURON_PENALTY = 0.1
SAFETY_CAP = 60
FAILED = 1e6
"""J of a trial whose loop diverged or left the workspace."""
WORKSPACE_SLACK = 0.2
"""rad beyond the references' workspace that a run may reach before it counts as failed."""

NETWORKED = {"NN-SMC": True, "EKF-EMRAN SMC": False, "TDE+NN-SMC": True}
"""The controllers with a network, and whether its filter is the AEKF (adaptive)."""
TUNED = ("NN-SMC", "EKF-EMRAN SMC", "TDE+NN-SMC", "SMC", "TDE-SMC", "Boundary-layer SMC",
         "PID", "Computed torque")

SLIDING_SPACE = {"lambda_2": (0.5, 0.99, False), "lambda_3": (0.5, 0.99, False),
                 "alpha": (0.5, 0.99, False), "theta_2": (0.01, 0.99, True),
                 "theta_3": (0.01, 0.99, True)}
"""(low, high, log) per parameter; Table II (0.92, 0.91, 0.95, 0.1624, 0.5019) is inside."""
NETWORK_SPACE = {"distance_threshold": (0.1, 3.0, True), "threshold_factor": (1.0, 100.0, True),
                 "process_noise": (1e-6, 1e-2, True), "measurement_noise0": (1e-6, 1e-2, True),
                 "p0": (0.01, 1.0, True), "overlap": (0.2, 1.5, False),
                 "prune_threshold": (1e-3, 3e-2, True)}
"""E3; E1 = 4e-4 and E2 = 3e-4 times one factor (both compare errors of n with the same noise);
the AEKF's process-noise floor or the EKF's constant q; sigma_v^2(0); p0; gamma; delta. Table I
(0.3, 1, -, 1e-3, 0.2, 0.4, 3e-3) is inside, but for its process-noise floor 0 (PAPER-NOTES 5)."""


@dataclass(frozen=True)
class Choice:
    """A categorical parameter of a space: one of ``options`` (None allowed: "off")."""

    options: tuple


FILTER_SPACE = {"gate_probability": Choice((None, 0.99, 0.999, 0.9999)),
                "max_neurons": Choice((5, 10, 20)),
                "linear_tail": Choice((False, True))}
"""How every network learns, beside Table I's thresholds: the innovation gate (PAPER-NOTES 16;
None is off), a cap on the neurons (always one in the loop: a controller's step must take a
bounded time, and a growing network's does not; the paper's holds about 12 and the target is
at most 20, PAPER-NOTES 25) and the linear tail
(PAPER-NOTES 19: with it the network can hold the time-delay estimate, linear in the pattern
(33)). An entry named after a field of :class:`~emran.network.EMRANConfig` goes to the settings
as it is, so a new option of the learner is one more :class:`Choice` here."""
ADAPTIVE_SPACE = {"noise_estimator": Choice(("windowed", "vb")),
                  "noise_forgetting": (0.9, 0.999, False), "drift_gain": (0.005, 0.2, True)}
"""The AEKF's noise estimator, (20)-(21) or the variational-Bayes one (PAPER-NOTES 16), and the
two parameters of "vb" that set how fast it moves (rho, about 10-1000 samples of memory, and
eta); they are drawn for every trial (TPE models each parameter on its own) and used only with
"vb". Only the adaptive networks have them: the EKF's noise statistics are constant."""
GUARDED = True
"""Every tuned network's output is kept to what it knows (:class:`~emran.control.
GuardedEstimator`: within the range of the targets it learned, the prior while its gate
rejects the data): fixed, not searched, from the mechanism of PAPER-NOTES 21 (outside its data
an RBF network's output is its units' artefact; PAPER-NOTES 25)."""
PRIOR_SPACE = {"prior": Choice(ctl.PRIORS)}
"""The prior mean of the network's estimate (:data:`~emran.study.controllers.PRIORS`): zero,
as the paper, or the time-delay map n(k-1), so that the network starts as TDE-SMC and learns
what it adds (PAPER-NOTES 24). Only the NN-SMC and the EKF-EMRAN SMC choose it: the
TDE+NN-SMC's prior is the time-delay map by definition."""
SPACES = {
    **{name: {**NETWORK_SPACE, **FILTER_SPACE, **(ADAPTIVE_SPACE if adaptive else {}),
              **({} if name == "TDE+NN-SMC" else PRIOR_SPACE), **SLIDING_SPACE}
       for name, adaptive in NETWORKED.items()},
    "SMC": SLIDING_SPACE, "TDE-SMC": SLIDING_SPACE,
    "Boundary-layer SMC": {"lambda_c_2": (1.0, 100.0, True), "lambda_c_3": (1.0, 100.0, True),
                           "layer_gain": (1.0, 1000.0, True)},
    "PID": {"kp_2": (5.0, 2000.0, True), "kp_3": (5.0, 2000.0, True),
            "ki_2": (0.1, 1000.0, True), "ki_3": (0.1, 1000.0, True),
            "kd_2": (0.01, 50.0, True), "kd_3": (0.01, 50.0, True)},
    "Computed torque": {"kp_2": (1.0, 1e4, True), "kp_3": (1.0, 1e4, True),
                        "kd_2": (0.1, 200.0, True), "kd_3": (0.1, 200.0, True)},
}


NESTS = {"NN-SMC": "TDE-SMC", "EKF-EMRAN SMC": "TDE-SMC", "TDE+NN-SMC": "TDE-SMC"}
"""Which controller's space holds which as a special case (PAPER-NOTES 26): a networked
controller under the time-delay prior whose guarded network never beats that prior is TDE-SMC
(PAPER-NOTES 24, 25 (c)); the surface (Lambda, alpha, theta) has the same names in both spaces.
The nested controller is tuned first and its best trial, mapped by :func:`nested_params`, is the
first trial of the controller that nests it."""
HELD_AT_PRIOR = {"distance_threshold": 3.0, "threshold_factor": 100.0, "process_noise": 1e-6,
                 "measurement_noise0": 1e-2, "p0": 0.01, "overlap": 0.4,
                 "prune_threshold": 3e-3, "gate_probability": 0.99, "max_neurons": 5,
                 "linear_tail": False, "noise_estimator": "windowed",
                 "noise_forgetting": 0.99, "drift_gain": 0.05, "prior": "time_delay"}
"""The network part of a nested trial: the time-delay prior and the corner of the space where
the network departs least from it (the largest growth thresholds E3 and E1 = 4e-4 x 100, the
smallest process noise q and initial covariance p0, the largest sigma_v^2(0), the strictest
gate, the smallest cap, no linear tail); Table I's gamma and delta; the "vb" parameters, unused
with "windowed", at mid-range. The trial is TDE-SMC's exactly where the guard
(:data:`GUARDED`) holds the prior at every sample. It does not everywhere: with no neuron the
filter still learns the bias a0 of (1), and the guard's record rule passes that learned
constant where it beats the time-delay estimate in mean square (PAPER-NOTES 26)."""


def nested_params(name: str, inner: dict) -> dict:
    """The flat parameters of ``name``'s trial that holds the trial ``inner`` of the controller
    it nests (:data:`NESTS`): ``inner``'s shared entries (the surface) as they are, the rest
    from :data:`HELD_AT_PRIOR`; only the keys of ``name``'s space.

    >>> p = nested_params("TDE+NN-SMC", {"lambda_2": 0.9, "lambda_3": 0.8, "alpha": 0.7,
    ...                                  "theta_2": 0.2, "theta_3": 0.3})
    >>> p["lambda_2"], p["max_neurons"], "prior" in p
    (0.9, 5, False)
    """
    if name not in NESTS:
        raise ValueError(f"name: {name!r} nests no controller, expected one of {sorted(NESTS)}")
    space = SPACES[name]
    missing = set(SPACES[NESTS[name]]) - set(inner)
    if missing:
        raise ValueError(f"inner: missing {sorted(missing)} of {NESTS[name]}'s space")
    return {key: inner[key] if key in inner else HELD_AT_PRIOR[key] for key in space}


def tuning_order(controllers) -> list:
    """``controllers`` and those they nest (:data:`NESTS`), each nested one before the
    controllers that nest it, otherwise in the order of :data:`TUNED`.

    >>> tuning_order(["PID", "NN-SMC"])
    ['TDE-SMC', 'NN-SMC', 'PID']
    """
    wanted = set(controllers) | {NESTS[n] for n in controllers if n in NESTS}
    inner = [n for n in TUNED if n in wanted and n in NESTS.values()]
    return inner + [n for n in TUNED if n in wanted and n not in inner]


def settings_from(name: str, params: dict) -> dict:
    """A controller's settings (schema of :mod:`emran.study.settings`) from the flat
    parameters of a trial."""
    p = params
    out: dict = {}
    if name in NETWORKED or name in ("SMC", "TDE-SMC"):
        out["sliding"] = {"lambda_": [p["lambda_2"], p["lambda_3"]], "alpha": p["alpha"],
                          "theta": [p["theta_2"], p["theta_3"]]}
    if name in NETWORKED:
        adaptive = NETWORKED[name]
        if "prior" in p:
            out["prior"] = p["prior"]
        out["guarded"] = GUARDED
        out["network"] = {
            "distance_threshold": p["distance_threshold"],
            "error_threshold": 4e-4 * p["threshold_factor"],
            "rms_threshold": 3e-4 * p["threshold_factor"],
            ("process_noise_floor" if adaptive else "process_noise0"): p["process_noise"],
            "measurement_noise0": p["measurement_noise0"], "p0": p["p0"],
            "overlap": p["overlap"], "prune_threshold": p["prune_threshold"],
            **{key: p[key] for key in FILTER_SPACE}}
        if adaptive:
            out["network"]["noise_estimator"] = p["noise_estimator"]
            if p["noise_estimator"] == "vb":
                out["network"].update(noise_forgetting=p["noise_forgetting"],
                                      drift_gain=p["drift_gain"])
    if name == "Boundary-layer SMC":
        out = {"lambda_c": [p["lambda_c_2"], p["lambda_c_3"]], "layer_gain": p["layer_gain"]}
    if name == "PID":
        out = {g: [p[f"{g}_2"], p[f"{g}_3"]] for g in ("kp", "ki", "kd")}
    if name == "Computed torque":
        out = {g: [p[f"{g}_2"], p[f"{g}_3"]] for g in ("kp", "kd")}
    return out


def suggest(trial, name: str) -> dict:
    """The flat parameters of one trial of controller ``name`` (its :data:`SPACES`)."""
    return suggest_space(trial, SPACES[name])


def suggest_space(trial, space: dict) -> dict:
    """The flat parameters of one trial in ``space`` ({key: (low, high, log) or
    :class:`Choice`}, as :data:`SPACES`' entries); ``emran conditions`` asks its own spaces."""
    return {key: trial.suggest_categorical(key, entry.options) if isinstance(entry, Choice)
            else trial.suggest_float(key, *entry[:2], log=entry[2])
            for key, entry in space.items()}


@dataclass(frozen=True)
class Run:
    """One closed-loop run of the tuner: a controller (name and settings), a scenario, a
    reference, the plant's sensor seed, and the saved trained network it starts from."""

    name: str
    settings: dict
    scenario: str
    reference: object
    seed: int
    network: str | None = None


def usable(result, workspace=WORKSPACE) -> bool:
    """Whether a run stayed finite and within :data:`WORKSPACE_SLACK` of ``workspace``."""
    q = result.q
    return bool(np.all(np.isfinite(q))
                and np.all(q >= workspace[:, 0] - WORKSPACE_SLACK)
                and np.all(q <= workspace[:, 1] + WORKSPACE_SLACK))


def evaluate_runs(exp: PaperSetup, runs: list[Run]) -> list[dict]:
    """Each run's flat result row: ``{"iae": [q2, q3] or None, "max_neurons"}`` (IAE (40) on
    the true positions, None where the run failed)."""
    rows = []
    for run in runs:
        estimator = None
        if run.name in NETWORKED:
            estimator = ctl.estimate_of(run.name, run.settings, EMRAN.load(run.network))
        controller = ctl.build(run.name, run.settings, exp.model, exp.bounds[run.scenario], DT,
                               estimator)
        res = exp.run(controller, run.scenario, run.seed, reference=run.reference)
        rows.append({"iae": [float(v) for v in iae(res.tracking_error, DT)]
                     if usable(res) else None,
                     "max_neurons": int(np.max(res.n_neurons))})
    return rows


def train_network(exp: PaperSetup, name: str, settings: dict, references, folder) -> tuple:
    """Train ``name``'s network online on ``references`` (the reproduction's protocol,
    :meth:`~emran.study.paper_setup.PaperSetup.train_with`, capped at :func:`search_cap`);
    returns the saved file and the largest neuron count."""
    net, neurons = exp.train_with(name, TRAINING_SEED, settings, references,
                                  max_neurons=search_cap(settings))
    path = Path(folder) / f"{name.replace(' ', '_').replace('+', '-')}.npz"
    net.save(path)
    return str(path), int(neurons.max())


def search_cap(settings: dict) -> int:
    """The neuron cap of a candidate during the search: its own (``max_neurons`` of its
    network settings) when it has one, never above :data:`SAFETY_CAP`.

    >>> search_cap({"network": {"max_neurons": 20}}), search_cap({"network": {}})
    (20, 60)
    """
    own = settings.get("network", {}).get("max_neurons")
    return SAFETY_CAP if own is None else min(int(own), SAFETY_CAP)


def objective(rows: list[dict], reference_rows: list[dict], max_neurons: int = 0) -> float:
    """J of the module docstring from the validation rows and the reference controller's rows
    on the same runs.

    >>> objective([{"iae": [1.0, 2.0]}], [{"iae": [2.0, 2.0]}], 22)
    1.8
    >>> objective([{"iae": None}], [{"iae": [2.0, 2.0]}])
    1000000.0
    """
    if any(r["iae"] is None for r in rows):
        return FAILED
    total = float(sum(np.sum(np.asarray(r["iae"]) / np.asarray(ref["iae"]))
                      for r, ref in zip(rows, reference_rows, strict=True)))
    if not math.isfinite(total):
        return FAILED
    return total * (1.0 + NEURON_PENALTY * max(0, max_neurons - NEURON_TARGET))


def startup_trials(trials: int) -> int:
    """Random trials before TPE models the objective: half the budget, at most Optuna's 10.

    >>> startup_trials(12), startup_trials(40)
    (6, 10)
    """
    return max(1, min(10, trials // 2))


def validation_reference(duration: float):
    return training_references(VALIDATION_SEED, n=1, dt=DT, duration=duration)[0]


def _trial_objective(exp, name, settings, references, validation, reference_rows, folder):
    network, neurons = None, 0
    if name in NETWORKED:
        network, neurons = train_network(exp, name, settings, references, folder)
    runs = [Run(name, settings, sc, validation, VALIDATION_SEED, network) for sc in SCENARIOS]
    rows = evaluate_runs(exp, runs)
    neurons = max([neurons] + [r["max_neurons"] for r in rows]) if name in NETWORKED else 0
    return objective(rows, reference_rows, neurons), neurons


def evaluate_trial(job, exp, references, validation, reference_rows) -> tuple:
    """One trial's (J, {"max_neurons": ...}); ``job`` is (controller name, settings). The
    unit a cluster worker runs: the network is trained and saved in a folder of its own."""
    name, settings = job
    with tempfile.TemporaryDirectory() as folder:
        try:
            value, neurons = _trial_objective(exp, name, settings, references, validation,
                                              reference_rows, folder)
        except ArithmeticError:  # the learner's filter broke down: a failed candidate
            value, neurons = FAILED, 0
    return value, {"max_neurons": neurons}


BATCH = 4
"""Trials asked together (run in parallel on a cluster); part of the search, not of the
machine: the same ``batch`` gives the same trials on any number of workers."""


def study_name(name: str, seed: int, duration: float, n_training: int, batch: int) -> str:
    """The study of ``name`` in a storage: everything but the budget that decides its trials
    (its search space by a hash of :data:`SPACES`' entry), so a storage never mixes two
    searches and a larger budget continues the same one.

    >>> study_name("PID", 0, 30.0, 3, 4)[:44]
    'PID seed=0 duration=30 n_training=3 batch=4 '
    """
    space = hashlib.sha256(json.dumps(SPACES[name], sort_keys=True,
                                      default=lambda c: {"choice": list(c.options)})
                           .encode()).hexdigest()
    nests = f" nests={NESTS[name]}" if name in NESTS else ""
    return (f"{name} seed={seed} duration={duration:g} n_training={n_training} "
            f"batch={batch} space={space[:12]}{nests}")


def tune(trials: int, seed: int = 0, controllers=TUNED, duration: float = 30.0,
         n_training: int = 3, exp: PaperSetup | None = None, progress=None,
         command: str | None = None, storage=None, client=None, batch: int = BATCH) -> dict:
    """Run the tuner (module docstring): ``trials`` trials for each of ``controllers`` and of
    the controllers they nest, in :func:`tuning_order`; returns the settings document
    (:mod:`emran.study.settings`).

    The trials of each controller run in batches of ``batch`` (:func:`emran.sweep.tuning.
    optimize`), on ``client``'s Dask cluster or, without one, in this process; with
    ``storage`` (an Optuna journal file) a killed tuner, rerun with the same arguments, reuses
    the trials it finished and gives the document an uninterrupted run gives (but for
    ``elapsed_s``; what is guaranteed: :mod:`emran.sweep.tuning`).
    """
    import optuna

    from emran.sweep.tuning import finished_trials, map_jobs, open_study, optimize, share

    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials: expected an integer >= 1, got {trials!r}")
    unknown = set(controllers) - set(TUNED)
    if unknown:
        raise ValueError(f"controllers: unknown {sorted(unknown)}, expected some of {TUNED}")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch: expected an integer >= 1, got {batch!r}")
    started = time.perf_counter()
    exp = PaperSetup("analytic", quick=True) if exp is None else exp
    references = training_references(TRAINING_SEED, n=n_training, dt=DT, duration=duration)
    validation = validation_reference(duration)
    reference_rows = evaluate_runs(exp, [Run("TDE-SMC", {"sliding": st.TABLE2}, sc, validation,
                                             VALIDATION_SEED) for sc in SCENARIOS])
    # sent to the cluster once and held for every batch: scattered anew for each batch, a
    # tuner on 2 workers once died on Dask's "lost dependencies"
    shared = share(client, exp, references, validation, reference_rows)
    order = tuning_order(controllers)
    out = {}
    total, done = trials * len(order), 0
    for name in order:
        sampler_seed = seed + TUNED.index(name)
        study = open_study(storage, study_name(name, seed, duration, n_training, batch))
        if name in NESTS and not finished_trials(study) and not study.get_trials(
                deepcopy=False, states=(optuna.trial.TrialState.WAITING,)):
            # slot 0: the nested controller's best, inside this budget (PAPER-NOTES 26)
            inner = out[NESTS[name]]["trials"][out[NESTS[name]]["best_trial"]]["params"]
            study.enqueue_trial(nested_params(name, inner))

        def told(slot, trial, value, name=name):
            nonlocal done
            done += 1
            if progress is not None:
                progress(done, total, f"{name}: trial {slot} J = {value:.4g}")

        done += min(trials, len(finished_trials(study)))  # reused from the storage
        optimize(study, trials, lambda trial, name=name: (name, settings_from(
                     name, suggest(trial, name))),
                 lambda jobs: map_jobs(client, evaluate_trial, jobs, *shared),
                 seed=sampler_seed, batch=batch, n_startup_trials=startup_trials(trials),
                 on_told=told)
        # the budget: the first ``trials`` finished trials, whatever the storage holds more
        kept = finished_trials(study)[:trials]
        history = [{"number": slot, "params": t.params, "objective": t.value,
                    "max_neurons": t.user_attrs["max_neurons"]} for slot, t in enumerate(kept)]
        best = min(range(len(kept)), key=lambda slot: kept[slot].value)
        out[name] = {"settings": settings_from(name, kept[best].params),
                     "best_objective": float(kept[best].value), "best_trial": best,
                     "sampler_seed": sampler_seed, "trials": history}
        if name in NESTS:
            out[name]["nests"] = NESTS[name]
    return {
        "format": st.FORMAT, "version": st.SETTINGS_VERSION,
        "command": command, "seed": seed, "trials": trials, "batch": batch,
        "duration_s": duration, "n_training": n_training,
        "training_seed": TRAINING_SEED, "validation_seed": VALIDATION_SEED,
        "objective": "sum over scenario x joint of IAE / IAE(TDE-SMC, Table II) on the "
                     "validation runs, x (1 + 0.1 per neuron above 20); 1e6 for a failed run",
        "elapsed_s": time.perf_counter() - started,
        "versions": {"emran": emran.__version__, "optuna": optuna.__version__,
                     "numpy": np.__version__, "python": platform.python_version()},
        "controllers": out,
    }
