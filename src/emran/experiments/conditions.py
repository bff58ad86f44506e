"""``emran conditions`` (issue 24, parts 1-3): for an arm and its conditions, does an online
network beat a one-line estimate of the uncertainty, by how much, and why?

The procedure, fixed before any of its results was looked at (PAPER-NOTES 28):

**Conditions** (:data:`emran.study.conditions.CONDITIONS`): changes of the truth and/or the
task that stress what the time-delay estimate n_hat(k) = n(k-1) assumes.

**Estimators** (:data:`ESTIMATORS`), each the sliding mode law (27)-(32) with an estimate of
n(k) through the controller's protocol: none (DT-SMC), n(k-1) (TDE-SMC), 2 n(k-1) - n(k-2)
(TDE2-SMC), a first-order disturbance observer (DOB-SMC), EMRAN with the paper's Table I
(``EMRANConfig.paper()``) and with the recommended preset (``EMRANConfig.online()``), TDE +
EMRAN (the preset learning the time-delay residual, guarded), the preset behind
:class:`~emran.network.Standardized` (n(k) is of order 1e-3 rad/s, PAPER-NOTES 29), the
trajectory preset (``EMRANConfig.trajectory()`` with its linear tail, PAPER-NOTES 32, 38:
chi(k) follows the reference) behind it with the declared box of chi(k) and n (added for
issue 25 after the study's first results), and the
RBF-ELM and OS-ELM peers of :mod:`emran.bench.accuracy` (where their libraries import), one per
output of n.

**Equal budget per condition.** Every estimator's free parameters - the surface (Lambda, alpha,
theta: :data:`emran.study.spaces.SLIDING_SPACE` on the 2-link arm, one Lambda, alpha and
theta for every joint on an n-joint robot) and its own (:attr:`EstimatorKind.space`: the DOB's
filter pole a in [0, 0.98], a = 0 being its Q = 1, the time-delay estimate; an ELM's hidden
units; the EMRAN presets are the presets) - get the same number of trials of the tuner's
machinery (:func:`emran.sweep.tuning.optimize`: TPE seeded per slot, batches of
:data:`emran.experiments.tuning.BATCH`, :func:`emran.experiments.tuning.startup_trials` random
ones first). TDE-SMC is tuned first; an estimator whose space holds it as a special case
(:attr:`EstimatorKind.nests`: the DOB at a = 0, exactly TDE-SMC; TDE + EMRAN, whose guard holds
the time-delay prior until the network beats it) evaluates TDE-SMC's best surface as its first
trial, inside its budget (PAPER-NOTES 26). A trial: a learner learns online along
``n_training`` training references (reference and sensor seed
:data:`~emran.experiments.tuning.TRAINING_SEED`) under the candidate's own law, then the loop
follows one validation reference (seed :data:`~emran.experiments.tuning.VALIDATION_SEED`), the
learner going on from where it was; the objective is :func:`emran.experiments.tuning.objective`
(IAE per joint over TDE-SMC's with Table II's surface on the same run; a run that diverges or
leaves the workspace fails). All in the condition's truth and task.

**Test.** The best trial's estimator learns along the same training references, then follows
the test reference (the paper's, or the robot's joint-space one; a periodic condition: its cycle
repeated) once per sensor seed 0 .. S-1 (disjoint from the tuning's), each run from a copy of
the trained learner. The measure is IAE (40) on the true positions, both joints summed; the
verdict is each estimator's IAE relative to TDE-SMC's, the geometric mean over the seeds with
its 95 % interval (:func:`emran.metrics.ratio_interval`).

**Why, measured** on the test runs (means over the seeds): the estimate's error of n(k)
(mean square and bias, :func:`emran.metrics.estimation_residuals`), the share of samples in the
sector (where the estimate is used), the share where a learner's estimate was its prior (zero,
or n(k-1) under the time-delay prior: a guard, or a learner that had nothing), the neurons, and
what the estimate adds to n(k-1): the correlation of n_hat(k) - n(k-1) with n(k-1) - n(k-2), and
the share of its variance explained linearly by the measured state (R^2).
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from emran.control import (
    DelayResidualEstimator,
    DisturbanceObserver,
    GuardedEstimator,
    SecondOrderDelayEstimator,
    TimeDelayEstimator,
)
from emran.experiments.tuning import (
    BATCH,
    FAILED,
    TRAINING_SEED,
    VALIDATION_SEED,
    objective,
    startup_trials,
    usable,
)
from emran.extras import installed
from emran.metrics import iae, ratio_interval
from emran.study import controllers as ctl
from emran.study.closed_loop import run_closed_loop
from emran.study.conditions import CONDITIONS, PERIODIC_CYCLES, Condition, periodic, truth_of
from emran.study.names import TDE_SMC
from emran.study.settings import TABLE2
from emran.study.spaces import SLIDING_SPACE, Choice, suggest_space

__all__ = ["BASELINE", "BUDGETS", "ESTIMATORS", "FORMAT", "N_JOINT_GRID", "SLOW_ESTIMATORS",
           "VERSION", "Budget", "EstimatorKind", "NoReference", "README_END", "README_ROBOT",
           "README_ROBOTS", "README_START",
           "conditions_study", "preset_sentence", "readme_markers", "readme_section",
           "relative_table", "verdict_sentences", "write_outputs"]

FORMAT = "emran-conditions"
VERSION = 1
BASELINE = TDE_SMC
MEASURE = "IAE (40) on the true positions, joints summed"
SKIP = 10
"""Samples left out of the why-measures at the start of a run (the start-up of (25))."""


@dataclass(frozen=True)
class EstimatorKind:
    """An estimator of the study: its name, whether it learns online (a "network"), its own
    tuned parameters, and the values at which it is TDE-SMC (or tends to it), if any."""

    name: str
    title: str
    learned: bool
    space: dict = field(default_factory=dict)
    nests: dict | None = None
    library: str | None = None
    """A module it needs (an optional peer library), or None."""
    network: Callable[[], object] | None = None
    """The settings (an ``EMRANConfig``) of its network, for the kinds that hold an EMRAN:
    what :func:`make_estimator` builds and what the study's hashed settings record."""


def _preset(name, **changes):
    """``EMRANConfig.<name>(**changes)``, built when asked (the network of an EMRAN kind)."""
    def build():
        from emran.network import EMRANConfig

        return getattr(EMRANConfig, name)(**changes)
    return build


ESTIMATORS = {e.name: e for e in (
    EstimatorKind("DT-SMC", "none, n_hat = 0 (the paper's DT-SMC)", False),
    EstimatorKind(TDE_SMC, "time delay, n_hat = n(k-1)", False),
    EstimatorKind("TDE2-SMC", "second-order time delay, 2 n(k-1) - n(k-2)", False),
    EstimatorKind("DOB-SMC", "disturbance observer, first-order low-pass on n (pole a)",
                  False, {"pole": (0.0, 0.98, False)}, {"pole": 0.0}),
    EstimatorKind("EMRAN (paper)", "EMRAN, EMRANConfig.paper() (Table I)", True,
                  network=_preset("paper")),
    EstimatorKind("EMRAN (online)", "EMRAN, EMRANConfig.online() (recommended preset)", True,
                  network=_preset("online")),
    EstimatorKind("TDE+EMRAN", "n(k-1) + guarded EMRAN (online preset) on the residual", True,
                  nests={}, network=_preset("online")),
    EstimatorKind("RBF-ELM", "opensmc RBF-ELM, one per output (online)", True,
                  {"n_hidden": Choice((25, 50, 100))}, library="opensmc.estimators.rbf_elm"),
    EstimatorKind("OS-ELM", "pyoselm OS-ELM, one per output (online)", True,
                  {"n_hidden": Choice((25, 50, 100))}, library="pyoselm"),
    # last, so that the tuning seeds of the others (seed + index) stay as they were
    EstimatorKind("EMRAN (standardised)", "EMRAN, EMRANConfig.online() behind Standardized "
                  "(PAPER-NOTES 29: n(k) and chi(k) in their own units)", True,
                  network=_preset("online")),
    # issue 25 part 5, after the others for the same reason: the preset as shipped, its
    # quadratic tail included (PAPER-NOTES 38)
    EstimatorKind("EMRAN (trajectory)", "EMRAN, EMRANConfig.trajectory() (its quadratic tail) "
                  "behind Standardized with the declared box of chi(k) and of n "
                  "(PAPER-NOTES 32, 38)", True, network=_preset("trajectory")),
)}
"""Every estimator of the study, by name (the module docstring)."""
N_JOINT_SURFACE = {"lambda": (0.5, 0.99, False), "alpha": (0.5, 0.99, False),
                   "theta": (0.01, 0.99, True)}
"""The surface of an n-joint robot: one Lambda, alpha and theta for every joint (the ranges of
:data:`~emran.study.spaces.SLIDING_SPACE`)."""


@dataclass(frozen=True)
class Budget:
    """What the study spends per condition and estimator."""

    trials: int
    seeds: int
    test_duration: float
    n_training: int
    training_duration: float
    validation_duration: float
    periodic_cycles: int = PERIODIC_CYCLES
    batch: int = BATCH


BUDGETS = {
    "full": Budget(trials=16, seeds=5, test_duration=60.0, n_training=2,
                   training_duration=30.0, validation_duration=30.0),
    "quick": Budget(trials=4, seeds=2, test_duration=20.0, n_training=1,
                    training_duration=15.0, validation_duration=15.0, periodic_cycles=2),
}
"""The full study and ``--quick`` (fewer trials and seeds, shorter references)."""
STANDARDISED_WARMUP = 100
"""Samples (1 s at T = 0.01 s) whose statistics fix the standardised EMRAN's maps."""
SLOW_ESTIMATORS = ("OS-ELM",)
"""Estimators left out of the default grids for their cost alone (decided before any of their
results was seen; ``--estimators`` runs them): pyoselm's OS-ELM costs about 1 ms per sample
and output (BENCHMARKS.md, equal-size table), so its 16 trials under 14 conditions would take
about 3 h on 2 cores, against about 10 min for opensmc's RBF-ELM."""
N_JOINT_GRID = (("nominal", "payload", "disturbance", "fast_disturbance", "noise_x4",
                 "dt_0.02", "actuator_delay", "coulomb_x5", "periodic"),
                ("DT-SMC", TDE_SMC, "TDE2-SMC", "DOB-SMC", "EMRAN (online)", "TDE+EMRAN"))
"""The smaller grid of the slower n-joint robots (the Puma 560 and the others: MuJoCo truth,
no Stribeck term there): (conditions, estimators); the 2-link arms run every condition and
estimator."""


def grid(robot: str) -> tuple[tuple, tuple]:
    """(conditions, estimators) of ``robot``'s study.

    >>> len(grid("ericc_like")[0]) > len(grid("puma560")[0])
    True
    """
    from emran.study.setups import setup_class

    if setup_class(robot).DEFAULT_PLANT == "analytic":  # fast, and with the Stribeck term
        return tuple(CONDITIONS), tuple(e for e in ESTIMATORS if e not in SLOW_ESTIMATORS)
    return N_JOINT_GRID


def available(kind: EstimatorKind) -> str | None:
    """None if ``kind`` can run here, else why not (its library is missing)."""
    if kind.library is None or installed(kind.library):
        return None
    return f"{kind.library} is not installed"


# ------------------------------------------------------------------------ the arm


@dataclass(frozen=True)
class Setting:
    """What the study builds once per robot: its setup (:mod:`emran.study.setups`, the 2-link
    arms as ``emran reproduce`` runs them, the n-joint robots as ``reproduce --robot``) and
    the plant it simulates by default."""

    robot: str
    setup: object

    @property
    def plant_kind(self) -> str:
        return self.setup.DEFAULT_PLANT

    @property
    def plant_params(self):
        return self.setup.plant_params

    @property
    def model(self):
        return self.setup.model

    @property
    def scenarios(self) -> dict:
        return self.setup.scenarios

    @property
    def u_max(self) -> np.ndarray:
        """The limit of the plant's input per joint (the amplifier's command on the 2-link
        arms)."""
        return self.setup.input_limit

    @property
    def voltage_limit(self) -> np.ndarray:
        return self.setup.voltage_limit

    @property
    def workspace(self) -> np.ndarray:
        return self.setup.workspace

    @property
    def n(self) -> int:
        return int(self.voltage_limit.shape[0])

    @property
    def per_joint_surface(self) -> bool:
        """Whether the law's surface is tuned joint by joint (Table II's lambda_2, lambda_3,
        theta_2, theta_3 on the 2-link arms) or as one lambda and theta for every joint."""
        return self.setup.PER_JOINT_SURFACE

    def bounds(self, truth, dt: float):
        return _bounds(self.robot, truth, dt)

    def test_reference(self, dt: float, duration: float):
        return self.setup.test_reference(duration, dt)

    def training_references(self, seed: int, n: int, dt: float, duration: float):
        from emran.trajectory import training_references

        return training_references(seed, n=n, dt=dt, duration=duration,
                                   workspace=self.workspace)


@functools.lru_cache(maxsize=4)
def setting(robot: str) -> Setting:
    """The :class:`Setting` of ``robot`` (built once per process)."""
    from emran.study.run import arm

    return Setting(robot, arm(robot))


@functools.lru_cache(maxsize=64)
def _bounds(robot: str, truth, dt: float):
    return setting(robot).setup.sector_for(truth, dt)


def truth(robot: str, cond: Condition):
    """The truth of ``cond`` on ``robot``."""
    s = setting(robot)
    return truth_of(cond, s.scenarios[cond.scenario], s.u_max)


def _task(reference, cond: Condition, duration: float):
    return reference if cond.period is None else periodic(reference, cond.period, duration)


def references(robot: str, cond: Condition, budget: Budget) -> dict:
    """The condition's training, validation and test references (a periodic condition's each
    its first cycle repeated; its test reference ``budget.periodic_cycles`` cycles long)."""
    s, dt = setting(robot), cond.dt
    room = 0.0 if cond.period is None else cond.period  # a cycle needs a base of a period

    def made(duration, seed, n):
        base = s.training_references(seed, n, dt, max(duration, room))
        return [_task(ref, cond, duration) for ref in base]

    test_duration = budget.test_duration
    if cond.period is not None:
        test_duration = max(test_duration, budget.periodic_cycles * cond.period)
    test = _task(s.test_reference(dt, max(test_duration, room)), cond, test_duration)
    return {"training": made(budget.training_duration, TRAINING_SEED, budget.n_training),
            "validation": made(budget.validation_duration, VALIDATION_SEED, 1)[0],
            "test": test}


# ------------------------------------------------------------------------ estimators


def peer_learner(name: str):
    """The bench's library learner of the estimator ``name`` ("RBF-ELM" or "OS-ELM")."""
    from emran.bench.accuracy import learners

    wanted = {"RBF-ELM": "opensmc RBF-ELM", "OS-ELM": "pyoselm OS-ELM"}[name]
    return next(learner for learner in learners(peers=True) if learner.name == wanted)


def _chi_domain(s: Setting, bounds, dt: float) -> np.ndarray:
    """The box of chi(k) = [q, u_n, n] (33): the workspace, +-U_M, and +-T rho_f."""
    n_bound = np.full(s.n, dt * float(bounds.rho_f))
    return np.stack([np.concatenate([s.workspace[:, 0], -s.voltage_limit, -n_bound]),
                     np.concatenate([s.workspace[:, 1], s.voltage_limit, n_bound])])


def make_estimator(name: str, params: dict, s: Setting, bounds, dt: float, seed: int):
    """A fresh estimator ``name`` of :data:`ESTIMATORS` with its trial ``params`` (None for
    DT-SMC)."""
    from emran.network import EMRAN, Standardized

    n = s.n
    if name == "DT-SMC":
        return None
    if name == TDE_SMC:
        return TimeDelayEstimator(n)
    if name == "TDE2-SMC":
        return SecondOrderDelayEstimator(n)
    if name == "DOB-SMC":
        return DisturbanceObserver.from_pole(n, float(params["pole"]), dt)
    kind = ESTIMATORS.get(name)
    net = None if kind is None or kind.network is None else EMRAN(3 * n, n, kind.network(),
                                                                  seed=seed)
    if name in ("EMRAN (paper)", "EMRAN (online)"):
        return net
    if name == "TDE+EMRAN":
        return DelayResidualEstimator(GuardedEstimator(net, n), n)
    if name == "EMRAN (standardised)":
        return Standardized(net, warmup=STANDARDISED_WARMUP)
    if name == "EMRAN (trajectory)":
        box = _chi_domain(s, bounds, dt)
        n_box = box[:, 2 * n :]  # the sector's +-T rho_f, which also bounds n(k)
        return Standardized(net, x_range=box, y_range=n_box)
    if name in ("RBF-ELM", "OS-ELM"):
        from emran.bench.accuracy import PerOutput

        return PerOutput(peer_learner(name), {"n_hidden": int(params["n_hidden"])}, n,
                         _chi_domain(s, bounds, dt))
    raise ValueError(f"estimator: expected one of {list(ESTIMATORS)}, got {name!r}")


def space(name: str, robot: str) -> dict:
    """The tuned parameters of estimator ``name`` on ``robot``: the surface, then its own."""
    surface = SLIDING_SPACE if setting(robot).per_joint_surface else N_JOINT_SURFACE
    return {**surface, **ESTIMATORS[name].space}


def surface(params: dict, n: int) -> dict:
    """Lambda, alpha, theta of the law from a trial's flat ``params``."""
    if "lambda" in params:
        return {"lambda_": np.full(n, params["lambda"]), "alpha": params["alpha"],
                "theta": np.full(n, params["theta"])}
    return {"lambda_": np.array([params["lambda_2"], params["lambda_3"]]),
            "alpha": params["alpha"], "theta": np.array([params["theta_2"], params["theta_3"]])}


def table2(robot: str) -> dict:
    """The flat surface the objective's reference TDE-SMC runs with: Table II on the 2-link
    arm, :mod:`emran.study.robot_setup`'s on an n-joint robot."""
    if setting(robot).per_joint_surface:
        return {"lambda_2": TABLE2["lambda_"][0], "lambda_3": TABLE2["lambda_"][1],
                "alpha": TABLE2["alpha"], "theta_2": TABLE2["theta"][0],
                "theta_3": TABLE2["theta"][1]}
    from emran.study.robot_setup import SMC_ALPHA, SMC_LAMBDA, SMC_THETA

    return {"lambda": SMC_LAMBDA, "alpha": SMC_ALPHA, "theta": SMC_THETA}


# ------------------------------------------------------------------------ runs


def episode(robot: str, cond: Condition, name: str, params: dict, training, runs) -> list:
    """The protocol of a trial and of the test: estimator ``name`` with ``params`` learns
    along the ``training`` references (a learner only; sensor seed TRAINING_SEED), then each of
    ``runs`` ((reference, sensor seed) pairs) is run from a copy of it. Returns (results, the
    trained estimator's neurons during training, max)."""
    s = setting(robot)
    unc = truth(robot, cond)
    bounds = s.bounds(unc, cond.dt)
    law = surface(params, s.n)

    def run(estimator, reference, seed):
        controller = ctl.sliding_mode(s.model, bounds, cond.dt, estimator=estimator,
                                      voltage_limit=s.voltage_limit, **law)
        return run_closed_loop(controller, s.plant_kind, s.plant_params, unc, seed, reference)

    learned = ESTIMATORS[name].learned
    estimator = make_estimator(name, params, s, bounds, cond.dt, TRAINING_SEED)
    trained_neurons = 0
    if learned:
        for reference in training:
            result = run(estimator, reference, TRAINING_SEED)
            trained_neurons = max(trained_neurons, int(result.n_neurons.max()))
            if not usable(result, s.workspace):
                return None, trained_neurons
    results = []
    for reference, seed in runs:
        fresh = (copy.deepcopy(estimator) if learned
                 else make_estimator(name, params, s, bounds, cond.dt, seed))
        results.append(run(fresh, reference, seed))
    return results, trained_neurons


def _row(result, workspace, dt) -> dict:
    ok = usable(result, workspace)
    return {"iae": [float(v) for v in iae(result.tracking_error, dt)] if ok else None,
            "max_neurons": int(np.max(result.n_neurons))}


def _trial(robot, cond, name, params, refs, reference_rows) -> tuple[float, dict]:
    s = setting(robot)
    try:
        results, neurons = episode(robot, cond, name, params, refs["training"],
                                   [(refs["validation"], VALIDATION_SEED)])
    except (ArithmeticError, np.linalg.LinAlgError):  # a filter or a solve broke down: a
        return FAILED, {"max_neurons": 0}              # failed candidate, not a failed study
    if results is None:
        return FAILED, {"max_neurons": neurons}
    rows = [_row(r, s.workspace, cond.dt) for r in results]
    neurons = max([neurons] + [r["max_neurons"] for r in rows]) if ESTIMATORS[name].learned \
        else 0
    return objective(rows, reference_rows, neurons), {"max_neurons": neurons}


def tune_one(robot: str, cond: Condition, name: str, budget: Budget, refs: dict,
             inner: dict | None = None, seed: int = 0) -> dict:
    """Estimator ``name``'s equal-budget search under ``cond`` (module docstring); ``inner``
    is TDE-SMC's best trial, evaluated first where ``name`` nests it."""
    from emran.sweep.tuning import finished_trials, open_study, optimize

    s = setting(robot)
    base = episode(robot, cond, BASELINE, table2(robot), [], [(refs["validation"],
                                                               VALIDATION_SEED)])[0]
    reference_rows = [_row(r, s.workspace, cond.dt) for r in base]
    if reference_rows[0]["iae"] is None:
        raise NoReference(f"{cond.name}: the reference TDE-SMC (Table II's surface, or the "
                          "robot's) fails on the validation run, so the objective has no "
                          "reference")
    kind = ESTIMATORS[name]
    study = open_study(None, f"{robot} {cond.name} {name}")
    if inner is not None and kind.nests is not None:
        surface_keys = [k for k in space(name, robot) if k not in kind.space]
        study.enqueue_trial({**{k: inner[k] for k in surface_keys}, **kind.nests})
    order = list(ESTIMATORS).index(name)
    optimize(study, budget.trials,
             lambda trial: suggest_space(trial, space(name, robot)),
             lambda jobs: [_trial(robot, cond, name, p, refs, reference_rows) for p in jobs],
             seed=seed + order, batch=budget.batch,
             n_startup_trials=startup_trials(budget.trials))
    kept = finished_trials(study)[: budget.trials]
    best = min(range(len(kept)), key=lambda i: kept[i].value)
    return {"params": dict(kept[best].params), "objective": float(kept[best].value),
            "best_trial": best, "objectives": [float(t.value) for t in kept],
            "nested": inner is not None and kind.nests is not None}


def _corr(a, b) -> float | None:
    if a.size < 3 or np.std(a) == 0.0 or np.std(b) == 0.0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def why(result, name: str) -> dict:
    """The why-measures of one test run (module docstring)."""
    n, n_hat = result.n, result.n_hat
    e = result.residuals[SKIP:]
    e = e[np.all(np.isfinite(e), axis=1)]
    out = {"n_mse": float(np.mean(e ** 2)) if e.size else None,
           "n_bias": float(np.sqrt(np.mean(np.mean(e, axis=0) ** 2))) if e.size else None,
           "n_rms": float(np.sqrt(np.mean(n[SKIP:] ** 2))),
           "inside": float(np.mean(result.inside[SKIP:])),
           "neurons_max": int(result.n_neurons.max()), "neurons_final": int(result.n_neurons[-1])}
    kind = ESTIMATORS[name]
    if kind.learned:
        prior = n if name == "TDE+EMRAN" else np.zeros_like(n_hat)
        out["prior_share"] = float(np.mean(np.all(n_hat[SKIP:] == prior[SKIP:], axis=1)))
    else:
        out["prior_share"] = None
    # what the estimate adds to n(k-1): c(k) = n_hat(k) - n(k-1), against n(k-1) - n(k-2)
    c = (n_hat - n)[SKIP:]
    step = np.diff(n, axis=0)[SKIP - 1:]
    corr = [_corr(c[:, j], step[:, j]) for j in range(c.shape[1])]
    corr = [v for v in corr if v is not None]
    out["corr_step"] = float(np.mean(corr)) if corr else None
    state = np.column_stack([result.q_measured[SKIP:], result.qd_measured[SKIP:],
                             np.ones(len(c))])
    r2 = []
    for j in range(c.shape[1]):
        total = float(np.sum((c[:, j] - c[:, j].mean()) ** 2))
        if total > 0.0:
            coef = np.linalg.lstsq(state, c[:, j], rcond=None)[0]
            r2.append(1.0 - float(np.sum((c[:, j] - state @ coef) ** 2)) / total)
    out["r2_state"] = float(np.mean(r2)) if r2 else None
    return out


def _mean(values):
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def test_one(robot: str, cond: Condition, name: str, params: dict, budget: Budget,
             refs: dict) -> dict:
    """The test runs of estimator ``name`` with its tuned ``params`` (module docstring)."""
    s = setting(robot)
    seeds = list(range(budget.seeds))
    try:
        results, _ = episode(robot, cond, name, params, refs["training"],
                             [(refs["test"], seed) for seed in seeds])
    except ArithmeticError as exc:
        return {"iae": None, "failed": f"{type(exc).__name__}: {exc}"[:200]}
    if results is None:
        return {"iae": None, "failed": "diverged or left the workspace in training"}
    rows = [_row(r, s.workspace, cond.dt) for r in results]
    if any(r["iae"] is None for r in rows):
        return {"iae": None, "failed": "diverged or left the workspace in a test run"}
    measures = [why(r, name) for r in results]
    return {"iae": [r["iae"] for r in rows],
            "why": {key: _mean([m[key] for m in measures]) for key in measures[0]},
            "failed": ""}


class NoReference(RuntimeError):
    """The reference TDE-SMC of the objective fails under a condition: nothing can be tuned
    there (the condition is reported as such, the study goes on)."""


def run_cell(robot: str, cond_name: str, name: str, budget: Budget, inner: dict | None,
             seed: int = 0) -> dict:
    """Tune, then test, estimator ``name`` under condition ``cond_name`` (one job); a cell
    that cannot run says why (``available`` False and ``reason``)."""
    started = time.perf_counter()
    cond = CONDITIONS[cond_name]
    reason = available(ESTIMATORS[name])
    if reason is not None:
        return {"available": False, "reason": reason}
    refs = references(robot, cond, budget)
    try:
        tuned = tune_one(robot, cond, name, budget, refs, inner, seed)
    except NoReference as exc:
        return {"available": False, "reason": str(exc)}
    test = test_one(robot, cond, name, tuned["params"], budget, refs)
    return {"available": True, "tuned": tuned, "test": test,
            "wall_s": time.perf_counter() - started}


def _job(args):
    return run_cell(*args)


def _map(jobs, workers, done):
    """Run ``jobs`` (argument tuples of :func:`run_cell`) on ``workers`` processes (1: here);
    ``done(job, result)`` after each."""
    if workers <= 1:
        out = []
        for job in jobs:
            out.append(_job(job))
            done(job, out[-1])
        return out
    import concurrent.futures
    import multiprocessing

    from emran.workers import end_with_parent

    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx,
                                                initializer=end_with_parent) as pool:
        futures = {pool.submit(_job, job): i for i, job in enumerate(jobs)}
        out = [None] * len(jobs)
        for future in concurrent.futures.as_completed(futures):
            i = futures[future]
            out[i] = future.result()
            done(jobs[i], out[i])
    return out


def _network_settings(kind):
    """The settings of ``kind``'s network as its parts give them (a setting no part reads is
    left at its default), or None."""
    if kind.network is None:
        return None
    from emran.network import EMRANConfig

    return json.loads(EMRANConfig.compose(**kind.network().parts).to_json())


def study_settings(robot: str, budget: Budget, conditions, estimators, seed: int) -> dict:
    """What decides the study's numbers (its hash is the document's ``study_sha256``)."""
    return {"robot": robot, "budget": asdict(budget), "seed": seed,
            "conditions": {c: CONDITIONS[c].describe() for c in conditions},
            "estimators": {e: {"title": ESTIMATORS[e].title, "learned": ESTIMATORS[e].learned,
                               "space": {k: (list(v.options) if isinstance(v, Choice)
                                             else list(v))
                                         for k, v in space(e, robot).items()},
                               "nests": ESTIMATORS[e].nests,
                               "network": _network_settings(ESTIMATORS[e])}
                           for e in estimators},
            "training_seed": TRAINING_SEED, "validation_seed": VALIDATION_SEED,
            "test_seeds": list(range(budget.seeds)), "objective": (
                "sum over joints of IAE / IAE(TDE-SMC, Table II surface) on the validation run,"
                " x (1 + 0.1 per neuron above 20); 1e6 for a failed run")}


def conditions_study(robot: str = "ericc_like", quick: bool = False, conditions=None,
                     estimators=None, budget: Budget | None = None, workers: int = 2,
                     seed: int = 0, progress=None) -> dict:
    """Run the study (module docstring) and return its document (``conditions.json``)."""
    from emran.provenance import provenance

    started = time.perf_counter()
    all_conditions, all_estimators = grid(robot)
    conditions = list(all_conditions if conditions is None else conditions)
    estimators = list(all_estimators if estimators is None else estimators)
    for c in conditions:
        if c not in CONDITIONS:
            raise ValueError(f"conditions: unknown {c!r}, expected some of {list(CONDITIONS)}")
        if CONDITIONS[c].analytic_only and "analytic" not in setting(robot).setup.PLANTS:
            raise ValueError(f"conditions: {c!r} needs the analytic 2-link plant, not {robot}")
    for e in estimators:
        if e not in ESTIMATORS:
            raise ValueError(f"estimators: unknown {e!r}, expected some of {list(ESTIMATORS)}")
    if BASELINE not in estimators:
        estimators.insert(0, BASELINE)
    budget = BUDGETS["quick" if quick else "full"] if budget is None else budget
    total = len(conditions) * len(estimators)
    count = 0

    def done(job, result):
        nonlocal count
        count += 1
        if progress is not None:
            status = "" if result.get("available") else " (unavailable)"
            progress(count, total, f"{job[1]}: {job[2]}{status}")

    # TDE-SMC first under every condition: its best surface opens the nesting searches
    first = _map([(robot, c, BASELINE, budget, None, seed) for c in conditions], workers, done)
    cells = {c: {BASELINE: cell} for c, cell in zip(conditions, first, strict=True)}
    # a condition whose baseline could not run has nothing to compare against: its other
    # cells say why instead of running
    for c in conditions:
        if not cells[c][BASELINE]["available"]:
            for e in estimators:
                if e != BASELINE:
                    cells[c][e] = {"available": False, "reason": f"{BASELINE} did not run "
                                   f"under {c}: {cells[c][BASELINE]['reason']}"}
                    done((robot, c, e), cells[c][e])
    rest = [(robot, c, e, budget, cells[c][BASELINE]["tuned"]["params"], seed)
            for c in conditions if cells[c][BASELINE]["available"]
            for e in estimators if e != BASELINE]
    for job, cell in zip(rest, _map(rest, workers, done), strict=True):
        cells[job[1]][job[2]] = cell
    settings = study_settings(robot, budget, conditions, estimators, seed)
    document = {
        "format": FORMAT, "version": VERSION, "robot": robot, "quick": quick,
        "provenance": provenance(),
        "study_sha256": hashlib.sha256(json.dumps(settings, sort_keys=True).encode())
        .hexdigest(),
        "settings": settings,
        "conditions": {c: {"estimators": {e: cells[c][e] for e in estimators}}
                       for c in conditions},
        "elapsed_s": time.perf_counter() - started,
    }
    return document


# ------------------------------------------------------------------------ verdict


def _sums(cell) -> np.ndarray | None:
    test = cell.get("test") if cell.get("available") else None
    if not test or test.get("iae") is None:
        return None
    return np.array([sum(v) for v in test["iae"]], dtype=float)


def relative_table(document: dict) -> dict:
    """{condition: {estimator: (ratio, low, high) or None (failed or unavailable)}}: summed IAE
    over TDE-SMC's per seed, its 95 % interval; TDE-SMC itself (1, 1, 1)."""
    table = {}
    for c, entry in document["conditions"].items():
        base = _sums(entry["estimators"][BASELINE])
        row = {}
        for e, cell in entry["estimators"].items():
            sums = _sums(cell)
            row[e] = (None if sums is None or base is None
                      else ratio_interval(sums, base) if e != BASELINE else (1.0, 1.0, 1.0))
        table[c] = row
    return table


def _learned(document, name) -> bool:
    return document["settings"]["estimators"][name]["learned"]


def _best(row: dict, names) -> str | None:
    """The name of ``names`` of lowest ratio in ``row`` (a tie to 1e-9 goes to the first)."""
    usable_ = [n for n in names if row.get(n) is not None]
    return min(usable_, key=lambda n: (round(row[n][0], 9), usable_.index(n))) \
        if usable_ else None


def _side(interval) -> str:
    """"better" when a ratio's 95 % interval (ratio, low, high) lies below 1, "worse" above,
    else "tied": the rule every verdict of the study reads."""
    return "better" if interval[2] < 1.0 else "worse" if interval[1] > 1.0 else "tied"


def network_against_fixed(document: dict) -> dict:
    """{condition: (best network, best fixed estimator, (ratio, low, high) of the network's
    IAE over the fixed one's, paired over the seeds)}; None where either has no result."""
    table = relative_table(document)
    out = {}
    for c, row in table.items():
        nets = [e for e in row if _learned(document, e)]
        fixed = [e for e in row if not _learned(document, e)]
        net, fix = _best(row, nets), _best(row, fixed)
        if net is None or fix is None:
            out[c] = None
            continue
        cells = document["conditions"][c]["estimators"]
        out[c] = (net, fix, ratio_interval(_sums(cells[net]), _sums(cells[fix])))
    return out


def condition_order(document: dict) -> list:
    """The conditions, the one most unfavourable to TDE-SMC first (lowest best ratio)."""
    table = relative_table(document)

    def key(c):
        ratios = [r[0] for r in table[c].values() if r is not None]
        return min(ratios) if ratios else math.inf

    return sorted(table, key=key)


def verdict_sentences(document: dict) -> list[str]:
    """At most three sentences, every figure computed from ``document``: whether a fixed
    estimate does as well as the online networks (said first when it does), where TDE-SMC is
    beaten and by what, and what the winning networks' corrections were."""
    against = {c: v for c, v in network_against_fixed(document).items() if v is not None}
    table = relative_table(document)
    n = len(table)
    wins = {c: v for c, v in against.items() if _side(v[2]) == "better"}
    losses = {c: v for c, v in against.items() if _side(v[2]) == "worse"}
    ties = len(against) - len(wins) - len(losses)
    if not wins:
        first = (f"A fixed estimate does as well as the online networks under every condition: "
                 f"in none of the {len(against)} conditions with results does the best network "
                 f"beat the best fixed estimator (none, n(k-1), 2 n(k-1) - n(k-2) or the "
                 f"observer) beyond its 95 % interval; it is tied in {ties} and worse in "
                 f"{len(losses)}.")
    else:
        parts = [f"{c} ({v[0]}, {v[2][0]:.2f} x {v[1]}'s IAE [{v[2][1]:.2f}, {v[2][2]:.2f}])"
                 for c, v in sorted(wins.items(), key=lambda kv: kv[1][2][0])]
        first = (f"A fixed estimate does as well as the online networks in "
                 f"{len(against) - len(wins)} of {len(against)} conditions (tied in {ties}, "
                 f"better in {len(losses)}); a network beats the best fixed estimator beyond "
                 f"its 95 % interval in {len(wins)}: " + "; ".join(parts) + ".")
    beaten = {}
    for c, row in table.items():
        best = _best({e: r for e, r in row.items() if e != BASELINE}, row)
        if best is not None and _side(row[best]) == "better":
            beaten[c] = (best, row[best])
    if beaten:
        c, (e, (r, lo, hi)) = min(beaten.items(), key=lambda kv: kv[1][1][0])
        second = (f"TDE-SMC, the one-line n(k-1), is beaten beyond its interval in "
                  f"{len(beaten)} of {n} conditions, most under {c} by {e} ({r:.2f} x its IAE, "
                  f"[{lo:.2f}, {hi:.2f}]).")
    else:
        second = (f"TDE-SMC, the one-line n(k-1), is beaten beyond its interval in none of the "
                  f"{n} conditions.")
    sentences = [first, second]
    if wins:
        corr = [document["conditions"][c]["estimators"][v[0]]["test"]["why"]["corr_step"]
                for c, v in wins.items()]
        corr = [x for x in corr if x is not None]
        if corr:
            span = (f"{min(corr):.2f}" if f"{min(corr):.2f}" == f"{max(corr):.2f}"
                    else f"{min(corr):.2f} to {max(corr):.2f}")
            sentences.append(f"Where a network wins, its correction n_hat(k) - n(k-1) "
                             f"correlates {span} with the last change n(k-1) - n(k-2) (1 would "
                             f"be the second-order time-delay estimate's extrapolation).")
    else:
        mse_rel = []
        for c in table:
            cells = document["conditions"][c]["estimators"]
            base = cells[BASELINE].get("test", {}).get("why", {}).get("n_mse")
            for e, cell in cells.items():
                value = (cell.get("test") or {}).get("why", {}) if cell.get("available") \
                    else {}
                if _learned(document, e) and value.get("n_mse") and base:
                    mse_rel.append(value["n_mse"] / base)
        if mse_rel:
            above = sum(1 for v in mse_rel if v > 1.0)
            sentences.append(f"Why: the networks' mean-square error of n(k) was above "
                             f"n(k-1)'s in {above} of {len(mse_rel)} condition x network cells "
                             f"(median {np.median(mse_rel):.2f} x).")
    return sentences[:3]


PRESET_IN_LOOP = ("EMRAN (trajectory)", "EMRAN (online)")
"""(estimator, against): the preset chosen on robot data (issue 25), put in the loop and set
beside the recommended one by :func:`preset_sentence`."""


def _without(document: dict, name: str) -> dict:
    """``document`` as if ``name`` had not run (for what its presence changes)."""
    conditions = {c: {**entry, "estimators": {e: cell for e, cell in entry["estimators"].items()
                                              if e != name}}
                  for c, entry in document["conditions"].items()}
    return {**document, "conditions": conditions}


def _outcomes(against_fixed: dict) -> dict:
    """{condition: "better", "tied" or "worse" (the best network against the best fixed
    estimator, :func:`_side`) or None} from :func:`network_against_fixed`."""
    return {c: None if v is None else _side(v[2]) for c, v in against_fixed.items()}


def preset_sentence(document: dict, pair=PRESET_IN_LOOP) -> str | None:
    """Where the robot-data preset, in the loop, is worse and where better than the recommended
    one beyond the 95 % interval paired over the seeds (worse first), in how many conditions it
    is the best network, and in which the networks' verdict against the fixed estimators would
    differ without it; None when the study did not run both."""
    name, against = pair
    first = next(iter(document["conditions"].values()))["estimators"]
    if name not in first or against not in first:
        return None
    worse, better = [], []
    for c, entry in document["conditions"].items():
        ours, theirs = _sums(entry["estimators"][name]), _sums(entry["estimators"][against])
        if ours is None or theirs is None:
            continue
        interval = ratio_interval(ours, theirs)
        side = _side(interval)
        if side != "tied":
            (worse if side == "worse" else better).append((interval[0], c))
    against_fixed = network_against_fixed(document)
    best = sum(1 for v in against_fixed.values() if v is not None and v[0] == name)
    with_it, without = _outcomes(against_fixed), _outcomes(network_against_fixed(
        _without(document, name)))
    changed = [c for c in with_it if with_it[c] != without[c]]

    def listed(items):
        return ", ".join(f"{c} {r:.2f}x" for r, c in sorted(items, reverse=True))

    return (f"{name} is {document['settings']['estimators'][name]['title']}. Against "
            f"{against}, IAE ratio paired over the seeds: worse beyond the 95 % interval in "
            f"{len(worse)} of {len(document['conditions'])} conditions"
            + (f" ({listed(worse)})" if worse else "")
            + f", better in {len(better)}" + (f" ({listed(better)})" if better else "")
            + f". It is the best network in {best}; without it, the best network against the "
            f"best fixed estimator (better, tied or worse beyond the interval) is "
            + ("as it is in every condition." if not changed
               else f"otherwise in {len(changed)}: {', '.join(changed)}."))


# ------------------------------------------------------------------------ report


def _fmt(value, digits=3):
    if value is None:
        return "-"
    if isinstance(value, int | np.integer):
        return str(value)
    return f"{value:.{digits}g}"


def _cell_text(r) -> str:
    return "failed" if r is None else f"{r[0]:.2f} [{r[1]:.2f}, {r[2]:.2f}]"


def verdict_table(document: dict) -> tuple[str, list, list]:
    """(caption, header, rows): estimators x conditions, IAE relative to TDE-SMC with the
    95 % interval, the best of each condition in bold; conditions as :func:`condition_order`."""
    table = relative_table(document)
    order = condition_order(document)
    names = list(next(iter(document["conditions"].values()))["estimators"])
    rows = []
    best = {c: _best(table[c], table[c]) for c in order}
    for e in names:
        row = [e]
        for c in order:
            cell = document["conditions"][c]["estimators"][e]
            if not cell.get("available"):
                row.append("n/a")
                continue
            text = _cell_text(table[c][e])
            row.append(f"**{text}**" if best[c] == e else text)
        rows.append(row)
    caption = (f"IAE relative to TDE-SMC's ({MEASURE}; geometric mean over "
               f"{document['settings']['budget']['seeds']} seeds, 95 % interval); the best of "
               "each condition in bold; the condition most unfavourable to TDE-SMC first.")
    return caption, ["estimator", *order], rows


def verdict_figure(document: dict, path: Path) -> Path:
    """The figure: estimators x conditions, log IAE ratio to TDE-SMC as colour, each cell's
    ratio and interval written in it, the best of each condition boxed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from emran.files import save_figure

    table = relative_table(document)
    order = condition_order(document)
    names = list(next(iter(document["conditions"].values()))["estimators"])
    values = np.full((len(names), len(order)), np.nan)
    for i, e in enumerate(names):
        for j, c in enumerate(order):
            if table[c].get(e) is not None:
                values[i, j] = math.log10(table[c][e][0])
    fig, ax = plt.subplots(figsize=(1.15 * len(order) + 2.5, 0.55 * len(names) + 1.8))
    limit = max(0.3, float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.3)
    ax.imshow(values, cmap="RdBu_r", vmin=-limit, vmax=limit, aspect="auto")
    for j, c in enumerate(order):
        best = _best(table[c], table[c])
        for i, e in enumerate(names):
            r = table[c].get(e)
            available_ = document["conditions"][c]["estimators"][e].get("available")
            text = ("n/a" if not available_ else "failed" if r is None
                    else f"{r[0]:.2f}\n[{r[1]:.2f},{r[2]:.2f}]")
            ax.text(j, i, text, ha="center", va="center", fontsize=6.5)
            if e == best:
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, lw=2.2,
                                       color="k"))
    ax.set_xticks(range(len(order)), order, rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_title("IAE / IAE of TDE-SMC (95 % interval); blue better, best boxed", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


FIGURE = ("fig_conditions.png", "Figure 1. Estimators x conditions: IAE relative to TDE-SMC's "
          "(equal-budget tuning per condition, 95 % interval over the seeds); the best of each "
          "condition boxed.")


def blocks(document: dict) -> list:
    """The report as blocks: ("h", level, text), ("p", text), ("figure", file, caption),
    ("table", caption, header, rows); Markdown and HTML are rendered from them."""
    quick = " (--quick: fewer trials and seeds, shorter references)" if document["quick"] else ""
    out = [("h", 1, f"emran conditions: {document['robot']}{quick}")]
    out += [("p", s) for s in verdict_sentences(document)]
    out.append(("figure", *FIGURE))
    out.append(("table", *verdict_table(document)))
    preset = preset_sentence(document)
    if preset is not None:
        out.append(("h", 2, "The robot-data preset in the loop"))
        out.append(("p", preset))
    out.append(("h", 2, "Per condition (the most unfavourable to TDE-SMC first)"))
    table = relative_table(document)
    for c in condition_order(document):
        cond = document["settings"]["conditions"][c]
        out.append(("h", 3, f"{c}: {cond['title']}"))
        out.append(("p", f"Stresses: {cond['stresses']}."))
        header = ["estimator", "IAE (deg s) per seed, summed", "/ TDE-SMC [95 %]",
                  "tuned parameters", "objective"]
        rows = []
        for e, cell in document["conditions"][c]["estimators"].items():
            if not cell.get("available"):
                rows.append([e, "n/a", "-", cell.get("reason", ""), "-"])
                continue
            sums = _sums(cell)
            rows.append([e, "failed: " + cell["test"]["failed"] if sums is None
                         else ", ".join(f"{v:.3f}" for v in sums),
                         _cell_text(table[c][e]),
                         ", ".join(f"{k}={_fmt(v)}" for k, v in cell["tuned"]["params"].items()),
                         f"{cell['tuned']['objective']:.4g}"])
        out.append(("table", f"{c}: the test runs", header, rows))
    out.append(("h", 2, "Why, measured (test runs, means over the seeds)"))
    out.append(("p", "n MSE and bias: the estimate's error e(k) = n(k) - n_hat(k), mean square "
                "and the RMS over joints of its mean (rad/s per sample); n RMS: the "
                "uncertainty's size; in sector: the share of samples where the estimate is "
                "used; prior: the share where a learner's estimate was its prior (0, or n(k-1) "
                "under the time-delay prior); corr step: the correlation of n_hat(k) - n(k-1) "
                "with n(k-1) - n(k-2); R2 state: the share of n_hat(k) - n(k-1)'s variance "
                "explained linearly by the measured q, qd."))
    keys = ("n_mse", "n_bias", "n_rms", "inside", "prior_share", "neurons_max", "corr_step",
            "r2_state")
    for c in condition_order(document):
        rows = []
        for e, cell in document["conditions"][c]["estimators"].items():
            w = (cell.get("test") or {}).get("why") if cell.get("available") else None
            rows.append([e, *(("-",) * len(keys) if not w else (
                "-" if k.startswith("neurons") and w[k] is not None and w[k] < 0 else _fmt(w[k])
                for k in keys))])
        out.append(("table", f"{c}", ["estimator", "n MSE", "n bias", "n RMS", "in sector",
                                      "prior", "neurons", "corr step", "R2 state"], rows))
    s = document["settings"]
    out.append(("h", 2, "Settings"))
    b = s["budget"]
    out.append(("p", f"Budget per condition and estimator: {b['trials']} trials (batches of "
                f"{b['batch']}), {b['n_training']} training reference(s) of "
                f"{b['training_duration']:g} s (seed {s['training_seed']}), one validation "
                f"reference of {b['validation_duration']:g} s (seed {s['validation_seed']}), "
                f"test reference of {b['test_duration']:g} s ({b['periodic_cycles']} cycles for "
                f"a periodic task) with sensor seeds {s['test_seeds']}. Objective: "
                f"{s['objective']}. Sampler seed {s['seed']}. Study settings sha256 "
                f"{document['study_sha256'][:16]}; provenance {document['provenance']}; "
                f"{document['elapsed_s']:.0f} s."))
    out.append(("table", "Conditions", ["name", "title", "scenario", "changes"],
                [[c, d["title"], d["scenario"],
                  ", ".join(f"{k}={v}" for k, v in d.items()
                            if k not in ("name", "title", "stresses", "scenario")
                            and v != CONDITIONS_DEFAULTS.get(k))]
                 for c, d in s["conditions"].items()]))
    out.append(("table", "Estimators", ["name", "what", "tuned", "nests TDE-SMC at"],
                [[e, d["title"], ", ".join(d["space"]), "-" if d["nests"] is None
                  else json.dumps(d["nests"])] for e, d in s["estimators"].items()]))
    return out


CONDITIONS_DEFAULTS = Condition("", "", "").describe()


def markdown(document: dict) -> str:
    lines = []
    for block in blocks(document):
        if block[0] == "h":
            lines += ["#" * block[1] + " " + block[2], ""]
        elif block[0] == "p":
            lines += [block[1], ""]
        elif block[0] == "figure":
            lines += [f"![{block[2]}]({block[1]})", "", block[2], ""]
        else:
            _, caption, header, rows = block
            lines += [caption, "", "| " + " | ".join(header) + " |",
                      "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
            lines.append("")
    return "\n".join(lines)


def html_report(document: dict) -> str:
    import html

    from emran.experiments.report import STYLE, html_table

    parts = ["<!doctype html><html><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             "<title>emran conditions</title>", f"<style>{STYLE}</style></head><body>"]
    for block in blocks(document):
        if block[0] == "h":
            parts.append(f"<h{block[1]}>{html.escape(block[2])}</h{block[1]}>")
        elif block[0] == "p":
            parts.append(f"<p>{html.escape(block[1])}</p>")
        elif block[0] == "figure":
            parts.append(f"<figure><img src='{html.escape(block[1])}' alt=''><figcaption>"
                         f"{html.escape(block[2])}</figcaption></figure>")
        else:
            _, caption, header, rows = block
            parts.append(f"<p>{html.escape(caption)}</p>{html_table(header, rows)}")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_outputs(document: dict, folder) -> Path:
    """``conditions.json``, the figure, ``report.md`` and ``report.html`` into ``folder``."""
    from emran.files import null_non_finite, write_json, write_text

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "conditions.json", null_non_finite(document), indent=1,
               allow_nan=False)
    verdict_figure(document, folder / FIGURE[0])
    write_text(folder / "report.md", markdown(document))
    write_text(folder / "report.html", html_report(document))
    return folder / "report.md"


# ------------------------------------------------------------------------ the README's answer

README_ROBOT = "ericc_like"
"""The robot whose study is the README's answer (its section carries the figure)."""
README_ROBOTS = (README_ROBOT, "puma560")
"""The robots whose committed studies the README shows (the docs' Results page shows every
committed study): the embedded arm and one n-joint robot keep the README short."""


def readme_markers(robot: str) -> tuple[str, str]:
    """The start and end markers of ``robot``'s generated section: each robot's study is a
    section of its own, so that rewriting one leaves the others.

    >>> readme_markers("puma560")[1]
    '<!-- conditions-puma560:end -->'
    """
    tag = "conditions" if robot == README_ROBOT else f"conditions-{robot}"
    return (f"<!-- {tag}:start (generated by `emran conditions --readme`; do not edit) -->",
            f"<!-- {tag}:end -->")


README_START, README_END = readme_markers(README_ROBOT)


def readme_section(document: dict,
                   source: str = "docs/results/conditions/conditions.json") -> str:
    """The README's answer from a committed study: its verdict sentences, its figure (beside
    ``source``; the :data:`README_ROBOT`'s study only, one figure per page) and one small
    table, per condition (the most unfavourable to TDE-SMC first) the best estimator and the
    best network against the best fixed estimator, between :func:`readme_markers`."""
    start, end = readme_markers(document["robot"])
    folder = source.rsplit("/", 1)[0]
    table, against = relative_table(document), network_against_fixed(document)
    budget = document["settings"]["budget"]
    made = document.get("provenance") or {}
    lines = [start, "",
             f"From the committed study `{source}` (`emran conditions`, robot "
             f"{document['robot']}, {budget['trials']} trials per estimator and condition on "
             f"training references, {budget['seeds']} test seeds, settings sha256 "
             f"{(made.get('settings_sha256') or 'not recorded')[:12]}; "
             f"`{folder}/report.md` has every table and the why-measures).", ""]
    lines += [line for sentence in verdict_sentences(document) for line in (sentence, "")]
    if document["robot"] == README_ROBOT:
        lines += [f"![{FIGURE[1]}]({folder}/{FIGURE[0]})", ""]
    lines += [f"Per condition ({MEASURE}, ratios with 95 % intervals):", "",
              "| condition | best | its IAE / TDE-SMC's | best network / best fixed |",
              "|---|---|---|---|"]
    for c in condition_order(document):
        best = _best(table[c], table[c])
        ratio = _cell_text(table[c][best]) if best is not None else "failed"
        pair = against.get(c)
        versus = (f"{pair[0]} / {pair[1]}: {_cell_text(pair[2])}" if pair is not None
                  else "-")
        lines.append(f"| {c} | {best or '-'} | {ratio} | {versus} |")
    lines += ["", end]
    return "\n".join(lines)
