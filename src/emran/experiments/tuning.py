"""One tuner, the same budget for every controller: Optuna's TPE sampler on training references.

The procedure was fixed before it was run:

**Controllers and their spaces** (:data:`emran.study.spaces.SPACES`, declared with each
controller in :mod:`emran.study.registry`): the network settings (Table I's thresholds, the
filter: gate, neuron cap and, for the AEKF, its noise estimator; the prior mean of the estimate,
:data:`~emran.study.spaces.PRIOR_SPACE`) and the surface of the NN-SMC, the EKF-EMRAN SMC and
the TDE+NN-SMC; Lambda, alpha and theta of the SMC and the TDE-SMC; the boundary-layer SMC's
slopes and in-layer gain; the PID's per-joint kp, ki, kd; computed torque's per-joint kp, kd.
Every one gets the same number of trials, asked in batches of :data:`BATCH` (run in parallel on
a cluster), the trial of slot i suggested by a :class:`optuna.samplers.TPESampler` seeded by
(``seed + its index in the registry``, i) (:func:`emran.sweep.tuning.slot_sampler`, so that a
resumed tuner suggests what an uninterrupted one does; until the runs on Dask, one sampler per
controller drew every trial in turn), with :func:`startup_trials` random trials first. A trial
whose learner's filter breaks down (ArithmeticError) counts as failed.

**Nesting** (a revision, PAPER-NOTES 26, made after the tuned table had shown the search,
not the estimator, deciding NN-SMC against TDE-SMC: under the time-delay prior and the guard
the tuned NN-SMC's estimate was the time-delay one at every sample, and the two differed only by
the surface each search found, about 20 dimensions against 5 for the same 40 trials). Where a
controller's space holds another as a special case (:data:`emran.study.spaces.NESTS`), the
nested one is tuned first (:func:`tuning_order`) and its best trial, mapped into the larger space
(:func:`~emran.study.spaces.nested_params`: the same surface, the network held near its prior,
:data:`~emran.study.spaces.HELD_AT_PRIOR`), is the first trial of the larger one's study (Optuna's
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
from emran.study import registry
from emran.study import settings as st
from emran.study.closed_loop import DT
from emran.study.names import TDE_SMC
from emran.study.paper_setup import PaperSetup
from emran.study.scenarios import SCENARIOS
from emran.study.spaces import nested_params, suggest_space
from emran.trajectory import WORKSPACE, training_references

__all__ = ["BATCH", "Run", "evaluate_runs", "evaluate_trial", "objective", "search_cap",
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

def tuning_order(controllers) -> list:
    """``controllers`` and those they nest (``ControllerKind.nests``), each nested one before
    the controllers that nest it, otherwise in the registry's order
    (:func:`emran.study.registry.names`).

    >>> tuning_order(["PID", "NN-SMC"])
    ['TDE-SMC', 'NN-SMC', 'PID']
    """
    nests = {n: registry.get(n).nests for n in controllers if registry.get(n).nests}
    wanted = set(controllers) | set(nests.values())
    ordered = registry.names(tuned=True)
    inner = [n for n in ordered if n in wanted and n in nests.values()]
    return inner + [n for n in ordered if n in wanted and n not in inner]


def suggest(trial, name: str) -> dict:
    """The flat parameters of one trial of controller ``name`` (its registered space)."""
    return suggest_space(trial, registry.get(name).space)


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
        kind, estimator = registry.get(run.name), None
        if kind.network is not None:
            estimator = ctl.estimate_of(run.name, run.settings, EMRAN.load(run.network))
        controller = kind.build(exp.model, exp.bounds[run.scenario], DT, run.settings,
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
    networked = registry.get(name).network is not None
    if networked:
        network, neurons = train_network(exp, name, settings, references, folder)
    runs = [Run(name, settings, sc, validation, VALIDATION_SEED, network) for sc in SCENARIOS]
    rows = evaluate_runs(exp, runs)
    neurons = max([neurons] + [r["max_neurons"] for r in rows]) if networked else 0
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
    (its search space by a hash of its registered space), so a storage never mixes two
    searches and a larger budget continues the same one.

    >>> study_name("PID", 0, 30.0, 3, 4)[:44]
    'PID seed=0 duration=30 n_training=3 batch=4 '
    """
    kind = registry.get(name)
    space = hashlib.sha256(json.dumps(dict(kind.space), sort_keys=True,
                                      default=lambda c: {"choice": list(c.options)})
                           .encode()).hexdigest()
    nests = f" nests={kind.nests}" if kind.nests else ""
    return (f"{name} seed={seed} duration={duration:g} n_training={n_training} "
            f"batch={batch} space={space[:12]}{nests}")


def tune(trials: int, seed: int = 0, controllers=None, duration: float = 30.0,
         n_training: int = 3, exp: PaperSetup | None = None, progress=None,
         command: str | None = None, storage=None, client=None, batch: int = BATCH) -> dict:
    """Run the tuner (module docstring): ``trials`` trials for each of ``controllers`` and of
    the controllers they nest, in :func:`tuning_order` (default: every registered controller
    with a space, :func:`emran.study.registry.names`); returns the settings document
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
    tunable = registry.names(tuned=True)
    controllers = tunable if controllers is None else tuple(controllers)
    unknown = set(controllers) - set(tunable)
    if unknown or not controllers:
        raise ValueError(f"controllers: expected some of {list(tunable)}, got "
                         f"{sorted(unknown) or list(controllers)}")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch: expected an integer >= 1, got {batch!r}")
    started = time.perf_counter()
    exp = PaperSetup("analytic", quick=True) if exp is None else exp
    references = training_references(TRAINING_SEED, n=n_training, dt=DT, duration=duration)
    validation = validation_reference(duration)
    reference_rows = evaluate_runs(exp, [Run(TDE_SMC, {"sliding": st.TABLE2}, sc, validation,
                                             VALIDATION_SEED) for sc in SCENARIOS])
    # sent to the cluster once and held for every batch: scattered anew for each batch, a
    # tuner on 2 workers once died on Dask's "lost dependencies"
    shared = share(client, exp, references, validation, reference_rows)
    order = tuning_order(controllers)
    out = {}
    total, done = trials * len(order), 0
    for name in order:
        kind = registry.get(name)
        sampler_seed = seed + tunable.index(name)  # the built-ins' order: the shipped seeds
        study = open_study(storage, study_name(name, seed, duration, n_training, batch))
        if kind.nests and not finished_trials(study) and not study.get_trials(
                deepcopy=False, states=(optuna.trial.TrialState.WAITING,)):
            # slot 0: the nested controller's best, inside this budget (PAPER-NOTES 26)
            inner = out[kind.nests]["trials"][out[kind.nests]["best_trial"]]["params"]
            study.enqueue_trial(nested_params(name, inner))

        def told(slot, trial, value, name=name):
            nonlocal done
            done += 1
            if progress is not None:
                progress(done, total, f"{name}: trial {slot} J = {value:.4g}")

        done += min(trials, len(finished_trials(study)))  # reused from the storage
        optimize(study, trials, lambda trial, kind=kind: (kind.name, kind.settings(
                     suggest(trial, kind.name))),
                 lambda jobs: map_jobs(client, evaluate_trial, jobs, *shared),
                 seed=sampler_seed, batch=batch, n_startup_trials=startup_trials(trials),
                 on_told=told)
        # the budget: the first ``trials`` finished trials, whatever the storage holds more
        kept = finished_trials(study)[:trials]
        history = [{"number": slot, "params": t.params, "objective": t.value,
                    "max_neurons": t.user_attrs["max_neurons"]} for slot, t in enumerate(kept)]
        best = min(range(len(kept)), key=lambda slot: kept[slot].value)
        out[name] = {"settings": kind.settings(kept[best].params),
                     "best_objective": float(kept[best].value), "best_trial": best,
                     "sampler_seed": sampler_seed, "trials": history}
        if kind.nests:
            out[name]["nests"] = kind.nests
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
