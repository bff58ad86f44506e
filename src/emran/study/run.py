"""A run is data: :class:`RunSpec` names everything that decides one closed-loop run, and
:func:`execute` turns it into one flat result row.

The spec holds the robot, the controller and its settings, the scenario the controller is
designed for (its sector comes from that scenario's uncertainty set), the truth the plant
simulates (the scenario's set with the drawn changes), the reference and the seeds. Two equal
specs give equal rows on any machine and worker, apart from the timing columns
(:data:`TIMING_COLUMNS`); :attr:`RunSpec.hash` is the content hash a sweep keys its results by.

What a worker builds once and reuses (the nominal model, the sectors, the references, the
trained networks) is cached per process by its inputs, so a cached value is the value a fresh
process would compute.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
import platform
import time
from dataclasses import asdict, dataclass, field, fields

import numpy as np

import emran
from emran.metrics import control_total_variation, fraction_inside, iae, ise, max_error
from emran.robots import ArmParameters, NominalModel, Uncertainty
from emran.study import controllers as ctl
from emran.study.closed_loop import DT, PLANT_KINDS, run_closed_loop
from emran.study.compiled import CompiledFallback, compiled_supported, simulate_compiled
from emran.study.scenarios import paper_scenarios, sector_bounds
from emran.study.training import TRAINING_PAYLOADS, new_estimator, train_online
from emran.trajectory import paper_reference, training_references

__all__ = ["CONTROLLERS", "RunSpec", "SETTLE_SAMPLES", "TIMING_COLUMNS", "execute",
           "load_robot", "row_columns"]

SETTLE_SAMPLES = 200
"""The sector statistics skip the first 2 s (the start-up transient)."""
SPEC_VERSION = 1
"""Bumped when the meaning of a spec field or of a row column changes (it is in the hash)."""

_NETWORK = {"training_runs": (int, 4), "training_duration": (float, 60.0),
            "training_seed": (int, 0)}
CONTROLLERS = {
    "SMC": {},
    "TDE-SMC": {},
    "NN-SMC": _NETWORK,
    "TDE+NN-SMC": _NETWORK,
    "boundary-layer SMC": {"slope": (float, 20.0), "layer_gain": (float, 160.0)},
    "PID": {"scale": (float, 1.0)},
}
"""Controller name -> {setting: (type, default)}. The NN controllers' networks learn online
on ``training_runs`` training references first (0: a cold start); the boundary-layer SMC's
defaults and a PID ``scale`` other than 1 come from the benchmarks' tuning on the training
reference (:mod:`emran.bench.controllers`)."""
REFERENCES = ("paper", "training")
TIMING_COLUMNS = ("wall_s", "setup_s")
"""Columns that measure the machine, not the run: they differ between equal specs."""
_BUILTIN_ROBOTS = {"ericc_like": ArmParameters.ericc_like, "siciliano": ArmParameters.siciliano}


def load_robot(name: str) -> ArmParameters:
    """The parameters of the 2-link arm ``name`` (``ericc_like``, ``siciliano``), the arms the
    run core simulates with the analytic plant and the paper's scenarios.

    The n-joint robots of :func:`emran.robots.load` (``puma560``, ``panda``, ``ur5``) have
    their own setup (:mod:`emran.study.robot_setup`), not yet a run spec: they are refused here
    with a clear error, before any run.
    """
    if name in _BUILTIN_ROBOTS:
        return _BUILTIN_ROBOTS[name]()
    known = getattr(emran.robots, "BUILT_IN_ROBOTS", ())
    if name in known:
        raise ValueError(f"robot: {name!r} is an n-joint robot of emran.robots.load; the run "
                         f"core runs the 2-link arms {sorted(_BUILTIN_ROBOTS)} so far")
    raise ValueError(f"robot: expected one of {sorted(_BUILTIN_ROBOTS)}, got {name!r}")


def _frozen(value):
    """``value`` with every list turned into a tuple (hashable, and equal after a JSON trip)."""
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def _pairs(mapping) -> tuple:
    return tuple(sorted((str(k), _frozen(v)) for k, v in dict(mapping).items()))


@dataclass(frozen=True)
class RunSpec:
    """Everything that decides one closed-loop run (see the module docstring).

    Parameters
    ----------
    controller : a name of :data:`CONTROLLERS`.
    settings : the controller's settings, a mapping or (name, value) pairs; missing ones take
        the defaults of :data:`CONTROLLERS`.
    robot : :func:`load_robot` name.
    plant : ``"analytic"`` or ``"mujoco"``.
    scenario : the paper scenario (:func:`~emran.study.scenarios.paper_scenarios`) the
        controller is designed for and whose uncertainty set the truth starts from.
    truth : changes to that set the plant simulates (the draw), :class:`Uncertainty` fields.
    reference : ``"paper"`` (the test reference) or ``"training"`` (seed ``reference_seed``).
    duration : s of reference run.
    seed : the sensor noise's seed.
    draw, draw_seed : which draw of its cell the truth is, and the seed it was drawn from
        (recorded; a sweep sets them).

    Examples
    --------
    >>> spec = RunSpec("PID", {"scale": 2.0}, duration=1.0)
    >>> spec.settings, len(spec.hash)
    ((('scale', 2.0),), 16)
    >>> RunSpec.from_json(spec.to_json()) == spec
    True
    """

    controller: str
    settings: tuple = ()
    robot: str = "ericc_like"
    plant: str = "analytic"
    scenario: str = "no_payload"
    truth: tuple = ()
    reference: str = "paper"
    reference_seed: int = 0
    duration: float = 60.0
    seed: int = 0
    draw: int = 0
    draw_seed: int = 0
    version: int = field(default=SPEC_VERSION)

    def __post_init__(self):
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller: expected one of {sorted(CONTROLLERS)}, got "
                             f"{self.controller!r}")
        allowed = CONTROLLERS[self.controller]
        settings = dict(self.settings)
        for key, value in settings.items():
            if key not in allowed:
                raise ValueError(f"settings: {self.controller!r} takes {sorted(allowed)}, got "
                                 f"{key!r}")
            kind = allowed[key][0]
            if isinstance(value, bool) or not isinstance(value, int | float) or (
                    kind is int and int(value) != value) or not math.isfinite(value):
                raise ValueError(f"settings: {key!r} of {self.controller!r} must be a finite "
                                 f"{kind.__name__}, got {value!r}")
            settings[key] = kind(value)
        object.__setattr__(self, "settings", _pairs(settings))
        if self.plant not in PLANT_KINDS:
            raise ValueError(f"plant: expected one of {PLANT_KINDS}, got {self.plant!r}")
        if self.scenario not in ("no_payload", "payload", "disturbance"):
            raise ValueError(f"scenario: expected 'no_payload', 'payload' or 'disturbance', "
                             f"got {self.scenario!r}")
        truth = _pairs(self.truth)
        Uncertainty().replace(**dict(truth))  # names and values checked here, before any run
        object.__setattr__(self, "truth", truth)
        if self.reference not in REFERENCES:
            raise ValueError(f"reference: expected one of {REFERENCES}, got {self.reference!r}")
        if not (isinstance(self.duration, int | float) and 0 < self.duration <= 60.0):
            raise ValueError(f"duration: expected 0 < duration <= 60 s, got {self.duration!r}")
        object.__setattr__(self, "duration", float(self.duration))
        for name in ("reference_seed", "seed", "draw", "draw_seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
                raise ValueError(f"{name}: expected an integer >= 0, got {value!r}")
            object.__setattr__(self, name, int(value))

    def setting(self, name: str):
        """The value of setting ``name`` (its default where the spec does not give it)."""
        return dict(self.settings).get(name, CONTROLLERS[self.controller][name][1])

    def to_json(self) -> str:
        """The spec as canonical JSON (sorted keys, no spaces): what :attr:`hash` hashes."""
        return json.dumps(asdict(self), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> RunSpec:
        data = json.loads(text)
        names = {f.name for f in fields(cls)}
        if set(data) - names:
            raise ValueError(f"text: unknown RunSpec fields {sorted(set(data) - names)}")
        return cls(**{k: _frozen(v) for k, v in data.items()})

    @property
    def hash(self) -> str:
        """16 hex digits of the SHA-256 of :meth:`to_json`."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]


# ------------------------------------------------------------------- per-process caches

@functools.lru_cache(maxsize=8)
def _arm(robot: str):
    params = load_robot(robot)
    return params, NominalModel(params), paper_scenarios(params)


@functools.lru_cache(maxsize=32)
def _bounds(robot: str, uncertainty: Uncertainty):
    return sector_bounds(_arm(robot)[1], uncertainty, DT)


@functools.lru_cache(maxsize=16)
def _reference(kind: str, seed: int, duration: float):
    if kind == "paper":
        return paper_reference(DT, duration=duration)
    return training_references(seed, n=1, dt=DT, duration=duration)[0]


@functools.lru_cache(maxsize=8)
def _trained(robot: str, plant: str, residual: bool, runs: int, duration: float, seed: int):
    """A network trained online as ``reproduce`` does (:class:`~emran.study.paper_setup.
    PaperSetup.train`): the NN-SMC drives the no-payload arm along ``runs`` training
    references with the protocol's payloads, in the sector of the heaviest."""
    params, model, scenarios = _arm(robot)
    base = scenarios["no_payload"].uncertainty
    estimator = new_estimator(True, seed, residual=residual)
    if runs > 0:
        bounds = _bounds(robot, base.replace(payload_mass=max(TRAINING_PAYLOADS)))
        refs = training_references(seed, n=runs, dt=DT, duration=duration)
        train_online(estimator, model, bounds,
                     lambda controller, ref, payload: run_closed_loop(
                         controller, plant, params, base.replace(payload_mass=payload), seed,
                         ref), refs)
    return estimator


def build_controller(spec: RunSpec, model, bounds, voltage_limit):
    """A fresh controller for ``spec`` (a copy of the cached trained network, if any)."""
    name = spec.controller
    if name == "boundary-layer SMC":
        return ctl.boundary_layer(model, bounds, DT, spec.setting("slope"),
                                  spec.setting("layer_gain"))
    if name == "PID":
        scale = spec.setting("scale")
        return ctl.shared_controller("PID" if scale == 1.0 else "PID (retuned)", model, bounds,
                                     voltage_limit, pid_scale=scale)
    estimator = None
    if name in ("NN-SMC", "TDE+NN-SMC"):
        estimator = copy.deepcopy(_trained(
            spec.robot, spec.plant, name == "TDE+NN-SMC", spec.setting("training_runs"),
            spec.setting("training_duration"), spec.setting("training_seed")))
    return ctl.shared_controller(name, model, bounds, voltage_limit, estimator)


def truth_of(spec: RunSpec) -> Uncertainty:
    """The uncertainty the plant simulates: the scenario's set with the spec's changes."""
    return _arm(spec.robot)[2][spec.scenario].uncertainty.replace(**dict(spec.truth))


def prepare(spec: RunSpec):
    """(plant parameters, truth, controller, reference) of ``spec``, ready to run."""
    params, model, scenarios = _arm(spec.robot)
    bounds = _bounds(spec.robot, scenarios[spec.scenario].uncertainty)
    controller = build_controller(spec, model, bounds, params.voltage_limit)
    reference = _reference(spec.reference, spec.reference_seed, spec.duration)
    return params, truth_of(spec), controller, reference


def simulate_spec(spec: RunSpec):
    """The :class:`~emran.sim.SimulationResult` of ``spec``, through the compiled loop where it
    runs the controller (:mod:`emran.study.compiled`: the same samples), else
    :func:`~emran.sim.simulate`; and the seconds spent building what the run needs."""
    started = time.perf_counter()
    params, truth, controller, reference = prepare(spec)
    setup = time.perf_counter() - started
    if compiled_supported(spec.plant, controller):
        try:
            return simulate_compiled(params, truth, spec.seed, controller, reference, DT), setup
        except CompiledFallback:
            controller = prepare(spec)[2]
    return run_closed_loop(controller, spec.plant, params, truth, spec.seed, reference), setup


def execute(spec: RunSpec) -> dict:
    """Run ``spec`` and return its row (:func:`row_columns` names the columns).

    A run that leaves the finite numbers (the law or the plant rejects a non-finite value)
    gives a row with ``finite`` False and infinite error measures.

    >>> row = execute(RunSpec("SMC", duration=0.5))
    >>> row["controller"], row["n_joints"], row["iae_1"] > 0, row["finite"]
    ('SMC', 2, True, True)
    """
    started = time.perf_counter()
    try:
        result, setup = simulate_spec(spec)
    except (ValueError, np.linalg.LinAlgError, FloatingPointError):
        return diverged_row(spec, time.perf_counter() - started)
    wall = time.perf_counter() - started - setup
    return result_row(spec, result, _arm(spec.robot)[0].voltage_limit, wall, setup)


def _spec_columns(spec: RunSpec, n_joints: int, finite: bool) -> dict:
    return {"spec_hash": spec.hash, "controller": spec.controller,
            "settings": json.dumps(dict(spec.settings), sort_keys=True), "robot": spec.robot,
            "plant": spec.plant, "scenario": spec.scenario,
            "truth": json.dumps(dict(spec.truth), sort_keys=True), "reference": spec.reference,
            "reference_seed": spec.reference_seed, "duration": spec.duration,
            "seed": spec.seed, "draw": spec.draw, "draw_seed": spec.draw_seed,
            "n_joints": n_joints, "finite": finite}


def diverged_row(spec: RunSpec, wall: float) -> dict:
    """The row of a run that left the finite numbers: infinite error measures."""
    n_joints = _arm(spec.robot)[1].n_joints
    row = _spec_columns(spec, n_joints, False)
    for name in row_columns(n_joints)[len(row):]:
        row[name] = math.inf
    row.update(saturation=math.nan, sector_fraction=math.nan, neurons_final=-1,
               neurons_max=-1, wall_s=wall, setup_s=0.0, **versions())
    for j in range(n_joints):
        row[f"saturation_{j + 1}"] = math.nan
    return row


def result_row(spec: RunSpec, result, voltage_limit, wall: float, setup: float) -> dict:
    """The flat row of ``spec``'s :class:`~emran.sim.SimulationResult` (deg, deg*s, V)."""
    finite = bool(np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.u)))
    error = result.tracking_error
    measured = result.q_measured - result.q_ref
    per_joint = {
        "iae": iae(error, DT),                         # (40) on the true position
        "iae_measured": iae(measured, DT),             # (40) on the potentiometer readings
        "ise": ise(error, DT),
        "max_error": max_error(error),
        "control_tv": control_total_variation(result.u),
        "saturation": np.mean(np.abs(result.u) >= np.asarray(voltage_limit) * (1 - 1e-12),
                              axis=0),
    }
    sliding = bool(np.any(np.isfinite(result.sigma_tilde)))
    row = _spec_columns(spec, int(error.shape[1]), finite)
    for name, values in per_joint.items():
        values = np.atleast_1d(values)
        for j, value in enumerate(values):
            row[f"{name}_{j + 1}"] = float(value)
        row[name] = float(np.sum(values)) if name != "saturation" else float(np.mean(values))
    row["sector_fraction"] = (fraction_inside(result.inside, start=SETTLE_SAMPLES)
                              if sliding and result.inside.size > SETTLE_SAMPLES else math.nan)
    row["neurons_final"] = int(result.n_neurons[-1])
    row["neurons_max"] = int(result.n_neurons.max())
    row.update(wall_s=wall, setup_s=setup, **versions())
    return row


@functools.lru_cache(maxsize=1)
def _versions() -> tuple:
    import numba

    return (("emran_version", emran.__version__), ("numpy_version", np.__version__),
            ("numba_version", numba.__version__), ("python_version", platform.python_version()))


def versions() -> dict:
    """The versions a row records."""
    return dict(_versions())


def row_columns(n_joints: int = 2) -> list[str]:
    """The columns of a row of an ``n_joints`` robot, in order (the schema a sweep keeps)."""
    head = ["spec_hash", "controller", "settings", "robot", "plant", "scenario", "truth",
            "reference", "reference_seed", "duration", "seed", "draw", "draw_seed", "n_joints",
            "finite"]
    metrics = []
    for name in ("iae", "iae_measured", "ise", "max_error", "control_tv", "saturation"):
        metrics += [f"{name}_{j + 1}" for j in range(n_joints)] + [name]
    return head + metrics + ["sector_fraction", "neurons_final", "neurons_max",
                             *TIMING_COLUMNS, *versions()]
