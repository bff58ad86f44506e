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
from emran.robots import Uncertainty, load
from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT, PLANT_KINDS, run_closed_loop
from emran.study.compiled import CompiledFallback, compiled_supported, simulate_compiled
from emran.study.setups import setup_class, setup_for

__all__ = ["CELL_NAME", "DIVERGED_ERRORS", "RunSpec", "SETTLE_SAMPLES", "TIMING_COLUMNS", "arm",
           "execute", "joint_count", "row_columns"]

SETTLE_SAMPLES = 200
"""The sector statistics skip the first 2 s (the start-up transient)."""
SPEC_VERSION = 1
"""Bumped when the meaning of a spec field or of a row column changes (it is in the hash)."""

REFERENCES = ("paper", "training")
CELL_NAME = re.compile(r"[A-Za-z0-9_.-]*")
"""What a sweep's scenario-table name may hold (it names files and report sections)."""
TIMING_COLUMNS = ("wall_s", "setup_s")
"""Columns that measure the machine, not the run: they differ between equal specs."""
def joint_count(robot: str) -> int:
    """The joints of ``robot`` (a name of :data:`emran.robots.BUILT_IN_ROBOTS`), without
    building its setup; ValueError naming ``robot`` for any other name.

    >>> joint_count("ericc_like"), joint_count("puma560")
    (2, 6)
    """
    setup_class(robot)  # the name checked
    return load(robot).n_joints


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
    plant : one of the robot's setup's ``PLANTS`` (:mod:`emran.study.setups`): ``"analytic"``
        or ``"mujoco"`` on the 2-link arms, ``"mujoco"`` (the MuJoCo truth) on the others.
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
        aliases = self.kind.sweep_aliases
        settings = {aliases.get(key, key): value for key, value in dict(self.settings).items()}
        if len(settings) < len(dict(self.settings)):
            raise ValueError(f"settings: {self.controller!r} got a setting under two names "
                             f"({aliases}), got {dict(self.settings)}")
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
        setup = setup_class(self.robot)
        if self.plant not in setup.PLANTS:
            raise ValueError(f"plant: {self.robot!r} runs on {' or '.join(setup.PLANTS)}, "
                             f"got {self.plant!r}")
        if self.kind.name in setup.FIXED_GAINS and self.settings:
            raise ValueError(f"settings: on {self.robot!r} the {self.controller} takes its "
                             f"gains from the robot ({setup.__module__}), got "
                             f"{dict(self.settings)}")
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

def arm(robot: str):
    """The setup of ``robot`` (:func:`emran.study.setups.setup_for`, built once per
    process): everything the run core asks of a robot."""
    return setup_for(robot)


@functools.lru_cache(maxsize=16)
def _reference(robot: str, kind: str, seed: int, duration: float):
    setup = arm(robot)
    if kind == "paper":
        return setup.test_reference(duration)
    return setup.training_reference(seed, duration)


@functools.lru_cache(maxsize=8)
def _trained(robot: str, plant: str, residual: bool, runs: int, duration: float, seed: int):
    """The network the setup trains online for the NN controllers (``online_network``), once
    per process and training: the NN-SMC drives the no-payload arm along ``runs`` training
    references; the network itself, not wrapped for the time-delay residual."""
    return arm(robot).online_network(seed, residual, runs, duration, plant)


def _network_setting(spec: RunSpec):
    """The cached trained network of an NN controller's ``spec`` (under the time-delay prior:
    learning what the time-delay estimate leaves)."""
    residual = ctl.learns_residual(spec.kind.name)
    return _trained(spec.robot, spec.plant, residual, spec.setting("training_runs"),
                    spec.setting("training_duration"), spec.setting("training_seed"))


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


def build_controller(spec: RunSpec):
    """A fresh controller for ``spec``: its registered kind as its robot's setup builds it,
    with the spec's settings (their defaults where the spec gives none; none for a kind whose
    gains the setup fixes) and a copy of the cached trained network of a kind with one."""
    kind, setup = spec.kind, arm(spec.robot)
    values = ({} if kind.name in setup.FIXED_GAINS
              else {key: spec.setting(key) for key in kind.sweep_settings})
    network = None if kind.network is None else _network_setting(spec)
    return setup.spec_controller(kind, spec.scenario, values, network, spec.seed)


def truth_of(spec: RunSpec) -> Uncertainty:
    """The uncertainty the plant simulates: the scenario's set with the spec's changes."""
    return arm(spec.robot).scenarios[spec.scenario].replace(**dict(spec.truth))


def prepare(spec: RunSpec):
    """(plant parameters, truth, controller, reference) of ``spec``, ready to run."""
    reference = _reference(spec.robot, spec.reference, spec.reference_seed, spec.duration)
    return arm(spec.robot).plant_params, truth_of(spec), build_controller(spec), reference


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
