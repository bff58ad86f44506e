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
import re
import time
from dataclasses import asdict, dataclass, field, fields

import numpy as np

import emran
from emran.metrics import control_total_variation, fraction_inside, iae, ise, max_error
from emran.robots import (
    BUILT_IN_ROBOTS,
    TWO_LINK_ARMS,
    ArmParameters,
    NominalModel,
    Uncertainty,
    load,
)
from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT, PLANT_KINDS, run_closed_loop
from emran.study.compiled import CompiledFallback, compiled_supported, simulate_compiled
from emran.study.names import BOUNDARY_LAYER_SMC, NN_SMC, PID, PID_RETUNED, TDE_NN_SMC
from emran.study.robot_setup import RobotSetup
from emran.study.scenarios import paper_scenarios, sector_bounds
from emran.study.training import TRAINING_PAYLOADS, new_estimator, train_online
from emran.trajectory import joint_space_reference, paper_reference, training_references

__all__ = ["CELL_NAME", "DIVERGED_ERRORS", "N_JOINT_ROBOTS", "RunSpec", "SETTLE_SAMPLES",
           "TIMING_COLUMNS", "arm", "execute", "joint_count", "load_robot", "row_columns"]

SETTLE_SAMPLES = 200
"""The sector statistics skip the first 2 s (the start-up transient)."""
SPEC_VERSION = 1
"""Bumped when the meaning of a spec field or of a row column changes (it is in the hash)."""

REFERENCES = ("paper", "training")
CELL_NAME = re.compile(r"[A-Za-z0-9_.-]*")
"""What a sweep's scenario-table name may hold (it names files and report sections)."""
TIMING_COLUMNS = ("wall_s", "setup_s")
"""Columns that measure the machine, not the run: they differ between equal specs."""
N_JOINT_ROBOTS = tuple(name for name in BUILT_IN_ROBOTS if name not in TWO_LINK_ARMS)
"""The robots of :func:`emran.robots.load` the run core runs through their n-joint setup
(:class:`~emran.study.robot_setup.RobotSetup`: Pinocchio nominal model, MuJoCo truth, its
reference, scenarios, sectors and controllers). The 2-link names (``ericc_like``,
``siciliano``) keep the paper's setup: the analytic plant (or its MuJoCo twin) and the paper's
scenarios."""
N_JOINT_FIXED_GAINS = (PID, BOUNDARY_LAYER_SMC)
"""On the n-joint robots these take their gains from the robot (:mod:`~emran.study.
robot_setup`), so a spec gives them no settings."""


def load_robot(name: str) -> ArmParameters:
    """The parameters of the 2-link arm ``name`` (``ericc_like``, ``siciliano``), the arms the
    run core simulates with the analytic plant and the paper's scenarios; the robots of
    :data:`N_JOINT_ROBOTS` have no such parameters (:func:`arm` builds them)."""
    if name in TWO_LINK_ARMS:
        return TWO_LINK_ARMS[name]()
    if name in N_JOINT_ROBOTS:
        raise ValueError(f"robot: {name!r} is an n-joint robot: its run core setup is arm(name), "
                         f"not 2-link arm parameters")
    raise ValueError(f"robot: expected one of {list(BUILT_IN_ROBOTS)}, got {name!r}")


def joint_count(robot: str) -> int:
    """The joints of ``robot`` (a name of :data:`emran.robots.BUILT_IN_ROBOTS`), without
    building its model; ValueError naming ``robot`` for any other name.

    >>> joint_count("ericc_like"), joint_count("puma560")
    (2, 6)
    """
    if robot in TWO_LINK_ARMS:
        return 2
    if robot in N_JOINT_ROBOTS:
        return load(robot).n_joints
    raise ValueError(f"robot: expected one of {list(BUILT_IN_ROBOTS)}, got {robot!r}")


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
    controller : a registered controller that takes part in sweeps (:mod:`emran.study.registry`).
    settings : the controller's settings, a mapping or (name, value) pairs; missing ones take
        the defaults of its registered ``sweep_settings``.
    robot : a name of :data:`emran.robots.BUILT_IN_ROBOTS`.
    plant : ``"analytic"`` or ``"mujoco"`` for the 2-link arms; ``"mujoco"`` (their MuJoCo
        truth) for the robots of :data:`N_JOINT_ROBOTS`.
    scenario : the paper scenario (:func:`~emran.study.scenarios.paper_scenarios`) the
        controller is designed for and whose uncertainty set the truth starts from.
    truth : changes to that set the plant simulates (the draw), :class:`Uncertainty` fields.
    reference : ``"paper"`` (the test reference) or ``"training"`` (seed ``reference_seed``).
    duration : s of reference run.
    seed : the sensor noise's seed.
    draw, draw_seed : which draw of its cell the truth is, and the seed it was drawn from
        (recorded; a sweep sets them).
    cell : the sweep's name of the scenario table the draw belongs to, when it is not the
        ``scenario`` itself (a condition such as ``fast_disturbance`` drawn on the design of
        ``no_payload``); rows record it as their ``scenario`` and the design scenario as
        ``design_scenario``. Letters, digits, ``_``, ``-`` and ``.`` only (a file name).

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
    cell: str = ""
    version: int = field(default=SPEC_VERSION)

    def __post_init__(self):
        allowed = _sweep_settings(self.controller)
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
        if not isinstance(self.cell, str) or not CELL_NAME.fullmatch(self.cell):
            raise ValueError(f"cell: expected letters, digits, '_', '-' or '.' (or ''), got "
                             f"{self.cell!r}")
        n_joints = joint_count(self.robot)
        if self.robot in N_JOINT_ROBOTS:
            if self.plant != "mujoco":
                raise ValueError(f"plant: the n-joint robot {self.robot!r} runs on its MuJoCo "
                                 f"truth, expected 'mujoco', got {self.plant!r}")
            if self.kind.name in N_JOINT_FIXED_GAINS and self.settings:
                raise ValueError(f"settings: on the n-joint robot {self.robot!r} the "
                                 f"{self.controller} takes its gains from the robot "
                                 f"(emran.study.robot_setup), got {dict(self.settings)}")
        truth = _pairs(self.truth)
        # names and values checked here, before any run
        Uncertainty(n_joints=n_joints).replace(**dict(truth))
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

    @property
    def kind(self):
        """The registered controller this spec names (under its current name, whichever
        spelling the spec uses: :data:`~emran.study.names.OLD_SPELLINGS`)."""
        return registry.get(self.controller)

    def setting(self, name: str):
        """The value of setting ``name`` (its default where the spec does not give it)."""
        return dict(self.settings).get(name, _sweep_settings(self.controller)[name][1])

    def to_json(self) -> str:
        """The spec as canonical JSON (sorted keys, no spaces): what :attr:`hash` hashes.

        An empty ``cell`` is left out, so a spec keeps the hash it had before sweeps named
        their cells (the rows of an earlier sweep are found again)."""
        data = asdict(self)
        if not data["cell"]:
            del data["cell"]
        return json.dumps(data, sort_keys=True, separators=(",", ":"))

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

@dataclass(frozen=True)
class Arm:
    """What the run core builds once per robot (:func:`arm`)."""

    plant_params: object
    """What :func:`~emran.study.closed_loop.make_plant` builds the truth from: the 2-link
    arm's :class:`~emran.robots.ArmParameters`, or the n-joint :class:`~emran.robots.Robot`."""
    model: object
    """The nominal model the controllers use."""
    scenarios: dict
    """Scenario name -> the :class:`~emran.robots.Uncertainty` a controller is designed for
    and a draw changes."""
    voltage_limit: np.ndarray
    """U_M per joint (the input limit), in command units."""
    setup: RobotSetup | None
    """The n-joint setup (None for the 2-link arms)."""

    @property
    def n_joints(self) -> int:
        return int(self.voltage_limit.shape[0])


@functools.lru_cache(maxsize=8)
def arm(robot: str) -> Arm:
    """The :class:`Arm` of ``robot`` (built once per process)."""
    if robot in N_JOINT_ROBOTS:
        setup = RobotSetup(robot)
        return Arm(setup.robot, setup.model, dict(setup.scenarios),
                   np.array(setup.limit, dtype=float), setup)
    params = load_robot(robot)
    scenarios = {name: sc.uncertainty for name, sc in paper_scenarios(params).items()}
    return Arm(params, NominalModel(params), scenarios,
               np.full(2, float(params.voltage_limit)), None)


@functools.lru_cache(maxsize=32)
def _bounds(robot: str, uncertainty: Uncertainty):
    return sector_bounds(arm(robot).model, uncertainty, DT)


def _sector(robot: str, scenario: str):
    """The sector bounds of the controllers designed for ``scenario``."""
    setup = arm(robot).setup
    if setup is not None:
        return setup.bounds[scenario]
    return _bounds(robot, arm(robot).scenarios[scenario])


@functools.lru_cache(maxsize=16)
def _reference(robot: str, kind: str, seed: int, duration: float):
    setup = arm(robot).setup
    if setup is None:
        if kind == "paper":
            return paper_reference(DT, duration=duration)
        return training_references(seed, n=1, dt=DT, duration=duration)[0]
    if kind == "paper":
        return joint_space_reference(setup.robot.home, setup.robot.q_limits, DT, duration)
    return training_references(seed, n=1, dt=DT, duration=duration,
                               workspace=setup.workspace)[0]


@functools.lru_cache(maxsize=8)
def _trained(robot: str, plant: str, residual: bool, runs: int, duration: float, seed: int):
    """A network trained online as ``reproduce`` does (:class:`~emran.study.paper_setup.
    PaperSetup.train`): the NN-SMC drives the no-payload arm along ``runs`` training
    references with the protocol's payloads, in the sector of the heaviest. On an n-joint
    robot, :meth:`RobotSetup.train <emran.study.robot_setup.RobotSetup.train>` (its payload
    protocol); the network itself, not wrapped for the time-delay residual."""
    setup = arm(robot).setup
    if setup is not None:
        return setup.train(seed, residual, runs=runs, duration=duration)
    params, base = arm(robot).plant_params, arm(robot).scenarios["no_payload"]
    estimator = new_estimator(True, seed, residual=residual)
    if runs > 0:
        bounds = _bounds(robot, base.replace(payload_mass=max(TRAINING_PAYLOADS)))
        refs = training_references(seed, n=runs, dt=DT, duration=duration)
        train_online(estimator, arm(robot).model, bounds,
                     lambda controller, ref, payload: run_closed_loop(
                         controller, plant, params, base.replace(payload_mass=payload), seed,
                         ref), refs)
    return estimator


def _network_setting(spec: RunSpec):
    """The cached trained network of an NN controller's ``spec``."""
    return _trained(spec.robot, spec.plant, spec.kind.name == TDE_NN_SMC,
                    spec.setting("training_runs"), spec.setting("training_duration"),
                    spec.setting("training_seed"))


def _sweep_settings(name: str) -> dict:
    """{setting: (type, default)} a spec may give controller ``name`` (its registered
    ``sweep_settings``, :mod:`emran.study.registry`); ValueError if it takes no part in sweeps.
    A networked controller's network learns online on ``training_runs`` training references
    first (0: a cold start); the boundary-layer SMC's defaults and a PID ``scale`` other than 1
    come from the benchmarks' tuning on the training reference (:mod:`emran.bench.controllers`).
    """
    kind = registry.get(name)
    if kind.sweep_settings is None:
        raise ValueError(f"controller: {name!r} takes no part in sweeps; expected one of "
                         f"{list(registry.names(swept=True))}")
    return dict(kind.sweep_settings)


def build_controller(spec: RunSpec, model, bounds, voltage_limit):
    """A fresh controller for ``spec`` (a copy of the cached trained network, if any): a
    built-in one as the reproduction builds it, any other registered one by its ``build``
    with the spec's settings (its defaults where the spec gives none)."""
    kind = spec.kind
    name = kind.name
    if name not in registry.BUILT_IN:
        settings = {key: spec.setting(key) for key in kind.sweep_settings}
        return kind.build(model, bounds, DT, settings)
    setup = arm(spec.robot).setup
    if setup is not None:
        networks = {}
        if name in (NN_SMC, TDE_NN_SMC):
            networks = {"AEKF" if name == NN_SMC else "TDE+AEKF": _network_setting(spec)}
        return setup.controller(name, spec.scenario, networks, spec.seed)
    if name == BOUNDARY_LAYER_SMC:
        return ctl.boundary_layer(model, bounds, DT, spec.setting("slope"),
                                  spec.setting("layer_gain"))
    if name == PID:
        scale = spec.setting("scale")
        return ctl.shared_controller(PID if scale == 1.0 else PID_RETUNED, model, bounds,
                                     voltage_limit, pid_scale=scale)
    estimator = None
    if name in (NN_SMC, TDE_NN_SMC):
        estimator = copy.deepcopy(_network_setting(spec))
    return ctl.shared_controller(name, model, bounds, voltage_limit, estimator)


def truth_of(spec: RunSpec) -> Uncertainty:
    """The uncertainty the plant simulates: the scenario's set with the spec's changes."""
    return arm(spec.robot).scenarios[spec.scenario].replace(**dict(spec.truth))


def prepare(spec: RunSpec):
    """(plant parameters, truth, controller, reference) of ``spec``, ready to run."""
    robot = arm(spec.robot)
    controller = build_controller(spec, robot.model, _sector(spec.robot, spec.scenario),
                                  robot.plant_params.voltage_limit
                                  if robot.setup is None else robot.voltage_limit)
    reference = _reference(spec.robot, spec.reference, spec.reference_seed, spec.duration)
    return robot.plant_params, truth_of(spec), controller, reference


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


DIVERGED_ERRORS = (ArithmeticError, np.linalg.LinAlgError, ValueError)
"""What a run that leaves the finite numbers raises: an ArithmeticError (OverflowError,
FloatingPointError, ZeroDivisionError), a singular matrix, or the ValueError by which the law,
the plant and the metrics refuse a non-finite value. The spec was checked when it was made, so
these come from the draw; anything else (TypeError, KeyError, ...) is a programming error and
propagates."""
REASON_CHARS = 300
"""A diverged row's ``reason`` is cut to this many characters (the refusals quote arrays)."""
METRICS = ("iae", "iae_measured", "ise", "max_error", "control_tv", "saturation")
"""The per-joint measures of a row; each has one column per joint and their sum (saturation:
their mean)."""


def execute(spec: RunSpec) -> dict:
    """Run ``spec`` and return its row (:func:`row_columns` names the columns).

    A run that leaves the finite numbers (a non-finite state or voltage, an error of
    :data:`DIVERGED_ERRORS`, or a measure that overflows) gives a row with ``diverged`` True,
    ``reason`` saying why, and NaN measures (:func:`diverged_row`): a bad draw is a result of
    the sweep, not the end of it.

    >>> row = execute(RunSpec("SMC", duration=0.5))
    >>> row["controller"], row["n_joints"], row["iae_1"] > 0, row["diverged"], row["reason"]
    ('SMC', 2, True, False, '')
    """
    started = time.perf_counter()
    try:
        result, setup = simulate_spec(spec)
        reason = _non_finite(result)
        if reason is None:
            wall = time.perf_counter() - started - setup
            # finite samples can still overflow a sum (a 1e200 error squared): raise, so the
            # row says so, instead of an inf measure in a row that claims to have converged
            with np.errstate(over="raise"):
                return result_row(spec, result, arm(spec.robot).voltage_limit, wall, setup)
    except DIVERGED_ERRORS as exc:
        reason = f"{type(exc).__name__}: {exc}"
    return diverged_row(spec, time.perf_counter() - started, reason)


def _non_finite(result) -> str | None:
    """Why ``result`` holds a non-finite sample the measures would read, or None."""
    for name in ("q", "q_measured", "u"):
        values = np.asarray(getattr(result, name))
        bad = ~np.isfinite(values)
        if bad.any():
            sample, joint = (int(i) for i in np.argwhere(bad)[0])
            return (f"non-finite result: {name} of joint {joint + 1} is {values[sample, joint]} "
                    f"at sample {sample} (t = {sample * DT:.2f} s)")
    return None


def _spec_columns(spec: RunSpec, n_joints: int, reason: str | None) -> dict:
    # one definition of a diverged row: ``finite`` (kept for the readers of older sweeps) is
    # its negation, and ``reason`` is empty for a run that converged
    return {"spec_hash": spec.hash, "controller": spec.controller,
            "settings": json.dumps(dict(spec.settings), sort_keys=True), "robot": spec.robot,
            "plant": spec.plant, "scenario": spec.cell or spec.scenario,
            "design_scenario": spec.scenario,
            "truth": json.dumps(dict(spec.truth), sort_keys=True), "reference": spec.reference,
            "reference_seed": spec.reference_seed, "duration": spec.duration,
            "seed": spec.seed, "draw": spec.draw, "draw_seed": spec.draw_seed,
            "n_joints": n_joints, "finite": reason is None, "diverged": reason is not None,
            "reason": "" if reason is None else " ".join(reason.split())[:REASON_CHARS]}


def diverged_row(spec: RunSpec, wall: float, reason: str) -> dict:
    """The row of a run that left the finite numbers: ``diverged`` True, ``reason`` (a
    non-empty text), NaN measures and no network (-1 neurons)."""
    if not isinstance(reason, str) or not reason.strip():
        raise ValueError(f"reason: expected a non-empty text, got {reason!r}")
    n_joints = arm(spec.robot).n_joints
    row = _spec_columns(spec, n_joints, reason)
    for name in row_columns(n_joints)[len(row):]:
        row[name] = math.nan
    row.update(neurons_final=-1, neurons_max=-1, wall_s=wall, setup_s=0.0, **versions())
    return row


def result_row(spec: RunSpec, result, voltage_limit, wall: float, setup: float) -> dict:
    """The flat row of ``spec``'s :class:`~emran.sim.SimulationResult` (deg, deg*s, V)."""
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
    row = _spec_columns(spec, int(error.shape[1]), None)
    for name in METRICS:  # the columns' order
        values = np.atleast_1d(per_joint[name])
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
    head = ["spec_hash", "controller", "settings", "robot", "plant", "scenario",
            "design_scenario", "truth",
            "reference", "reference_seed", "duration", "seed", "draw", "draw_seed", "n_joints",
            "finite", "diverged", "reason"]
    metrics = []
    for name in METRICS:
        metrics += [f"{name}_{j + 1}" for j in range(n_joints)] + [name]
    return head + metrics + ["sector_fraction", "neurons_final", "neurons_max",
                             *TIMING_COLUMNS, *versions()]
