"""The sweep's spec file (TOML): robots x controllers x scenarios x draws of the uncertainty.

A spec (``examples/sweep_2link.toml`` is one)::

    draws = 1000          # draws of the uncertainty per cell (robot x scenario)
    seed = 2026           # the draws' seeds derive from it, the draw index and the cell
    duration = 60.0       # s of the paper's test reference
    plant = "analytic"    # or "mujoco"
    robots = ["ericc_like"]

    [[controllers]]
    name = "boundary-layer SMC"
    settings = { lambda_c = 20.0, layer_gain = 160.0 }   # or settings_file = "tuned.json"

    [uncertainty]          # distributions shared by every scenario
    mass_error = { uniform = [-0.1, 0.1] }

    [scenarios.payload.uncertainty]   # a scenario adds (or replaces) distributions
    payload_mass = { uniform = [1.0, 3.0] }

    [scenarios.fast_disturbance]      # a cell of its own name, on a paper scenario's design
    base = "no_payload"
    uncertainty = { disturbance_frequency = { loguniform = [1.0, 10.0] }, ... }

A scenario table named after a paper scenario (``no_payload``, ``payload``, ``disturbance``)
is that scenario; any other name needs ``base``, the paper scenario whose uncertainty set the
controllers are designed for and the draws start from (the conditions of ``emran conditions``
that change the truth alone are drawn this way: a faster disturbance, noisier sensors, more
friction).

Every controller of a cell runs on the same draws (a paired comparison). Draw ``i`` of a cell
comes from its own seed (:func:`draw_seed`), so it is the same whatever ``draws``, the order or
the worker. Every field is checked when the file is read; a bad one raises ``ValueError``
naming it, before anything runs.
"""

from __future__ import annotations

import json
import math
import tomllib
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emran.study import registry
from emran.study.closed_loop import PLANT_KINDS
from emran.study.run import CELL_NAME, RunSpec, arm
from emran.study.scenarios import SCENARIOS

__all__ = ["PARAMETERS", "SweepSpec", "draw_seed", "draw_truth", "load_spec"]

PARAMETERS = {
    "mass_error": "relative error of each link mass (per joint, drawn independently)",
    "inertia_error": "relative error of each link inertia (per joint)",
    "friction_error": "relative error of each motor's viscous friction (per joint)",
    "coulomb_scale": "factor on the scenario's Coulomb friction (both joints)",
    "payload_mass": "kg at the tip",
    "payload_time": "s, when the payload is picked up",
    "sensor_noise": "factor on the scenario's sensor noise and quantisation",
    "disturbance_amplitude": "fraction of U_M of a sine added to each joint's voltage "
                             "(per joint; replaces the scenario's disturbance)",
    "disturbance_frequency": "Hz of that sine (its phases are drawn uniform per joint)",
}
"""The uncertainty a spec can draw, and what each value means."""
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "fixed")
PER_JOINT = ("mass_error", "inertia_error", "friction_error", "disturbance_amplitude")
_TOP = {"draws", "seed", "duration", "plant", "robots", "controllers", "scenarios",
        "uncertainty", "reference"}


def _check_distribution(where: str, value) -> tuple:
    if not isinstance(value, dict) or len(value) != 1:
        raise ValueError(f"{where}: expected one of {{{', '.join(DISTRIBUTIONS)} = ...}}, got "
                         f"{value!r}")
    (kind, args), = value.items()
    if kind not in DISTRIBUTIONS:
        raise ValueError(f"{where}: unknown distribution {kind!r}, expected one of "
                         f"{DISTRIBUTIONS}")
    args = [args] if kind == "fixed" else args
    if not isinstance(args, list) or len(args) != (1 if kind == "fixed" else 2) or not all(
            isinstance(a, int | float) and not isinstance(a, bool) and math.isfinite(a)
            for a in args):
        raise ValueError(f"{where}: {kind} takes " + ("a finite number" if kind == "fixed"
                         else "[a, b] of finite numbers") + f", got {args!r}")
    a, b = float(args[0]), float(args[-1])
    if kind in ("uniform", "loguniform") and not a <= b:
        raise ValueError(f"{where}: {kind} needs low <= high, got {args!r}")
    if kind == "loguniform" and a <= 0:
        raise ValueError(f"{where}: loguniform needs low > 0, got {args!r}")
    if kind == "normal" and b < 0:
        raise ValueError(f"{where}: normal needs a std >= 0, got {args!r}")
    return (kind, a, b)


def _check_distributions(where: str, table) -> dict:
    if not isinstance(table, dict):
        raise ValueError(f"{where}: expected a table of distributions, got {table!r}")
    out = {}
    for name, value in table.items():
        if name not in PARAMETERS:
            raise ValueError(f"{where}.{name}: unknown uncertainty, expected one of "
                             f"{sorted(PARAMETERS)}")
        out[name] = _check_distribution(f"{where}.{name}", value)
    return out


def _sample(rng: np.random.Generator, dist: tuple, size=None):
    kind, a, b = dist
    if kind == "fixed":
        return np.full(size, a) if size else a
    if kind == "uniform":
        return rng.uniform(a, b, size)
    if kind == "loguniform":
        return np.exp(rng.uniform(math.log(a), math.log(b), size))
    return rng.normal(a, b, size)


def draw_seed(seed: int, robot: str, scenario: str, index: int) -> int:
    """The seed of draw ``index`` of the cell (``robot``, ``scenario``): a function of these
    alone (crc32 of the names, stable across processes and Python versions).

    >>> draw_seed(1, "ericc_like", "payload", 3) == draw_seed(1, "ericc_like", "payload", 3)
    True
    >>> draw_seed(1, "ericc_like", "payload", 3) != draw_seed(1, "ericc_like", "payload", 4)
    True
    """
    sequence = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(robot.encode()),
                                                       zlib.crc32(scenario.encode()), index))
    return int(sequence.generate_state(1, np.uint64)[0] >> np.uint64(1))


def draw_truth(distributions: dict, base, voltage_limit, seed: int) -> tuple[dict, int]:
    """One draw: the :class:`~emran.robots.Uncertainty` changes to ``base`` (the scenario's
    set, of ``base.n_joints`` joints) for ``distributions``, and the sensor-noise seed, from
    ``seed``; ``voltage_limit`` is U_M (a number, or one per joint).

    Parameters are drawn in the fixed order of :data:`PARAMETERS` whatever the spec's order.
    """
    rng = np.random.default_rng(seed)
    n = base.n_joints
    values = {name: _sample(rng, distributions[name], n if name in PER_JOINT else None)
              for name in PARAMETERS if name in distributions}
    changes = {}
    for name in ("mass_error", "inertia_error", "friction_error"):
        if name in values:
            changes[name] = tuple(float(v) for v in values[name])
    if "coulomb_scale" in values:
        changes["coulomb_friction"] = tuple(float(values["coulomb_scale"]) * c
                                            for c in base.coulomb_friction)
    for name in ("payload_mass", "payload_time"):
        if name in values:
            changes[name] = float(max(0.0, values[name]))
    if "sensor_noise" in values:
        factor = float(max(0.0, values["sensor_noise"]))
        for name in ("position_noise", "velocity_noise", "position_resolution",
                     "velocity_resolution"):
            changes[name] = tuple(factor * v for v in getattr(base, name))
    if "disturbance_amplitude" in values:
        amplitude = np.abs(values["disturbance_amplitude"]) * np.asarray(voltage_limit)
        changes["disturbance_amplitude"] = (tuple(float(a) for a in amplitude),)
        changes["disturbance_frequency"] = (float(abs(values["disturbance_frequency"])),)
        changes["disturbance_phase"] = (tuple(float(p) for p in rng.uniform(0, 2 * np.pi, n)),)
    sensor_seed = int(rng.integers(2**31))
    return changes, sensor_seed


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep spec (see the module docstring); :meth:`expand` gives its runs."""

    draws: int
    seed: int
    duration: float
    plant: str
    robots: tuple
    controllers: tuple
    """((name, settings dict as sorted pairs), ...)"""
    scenarios: tuple
    """((cell name, paper scenario it is designed on, {parameter: distribution}), ...)"""
    source: str = ""

    def expand(self, draws: int | None = None) -> list[RunSpec]:
        """Every run: draw x robot x scenario x controller (draws ``0 .. draws - 1``), draw
        by draw, so that a sweep stopped early has every cell on its first draws."""
        draws = self.draws if draws is None else draws
        arms = {robot: arm(robot) for robot in self.robots}
        specs = []
        for index in range(draws):
            for robot, robot_arm in arms.items():
                for cell, base, distributions in self.scenarios:
                    seed = draw_seed(self.seed, robot, cell, index)
                    truth, sensor_seed = draw_truth(distributions, robot_arm.scenarios[base],
                                                    robot_arm.voltage_limit, seed)
                    specs += [RunSpec(name, settings, robot=robot, plant=self.plant,
                                      scenario=base, truth=truth, duration=self.duration,
                                      seed=sensor_seed, draw=index, draw_seed=seed,
                                      cell="" if cell == base else cell)
                              for name, settings in self.controllers]
        return specs

    def to_json(self) -> dict:
        return {"draws": self.draws, "seed": self.seed, "duration": self.duration,
                "plant": self.plant, "robots": list(self.robots),
                "controllers": [{"name": n, "settings": dict(s)} for n, s in self.controllers],
                "scenarios": {cell: {**({} if cell == base else {"base": base}),
                                     **{k: list(v) for k, v in d.items()}}
                              for cell, base, d in self.scenarios},
                "source": self.source}


def _integer(where, value, low):
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{where}: expected an integer >= {low}, got {value!r}")
    return value


def _controller(i, entry, folder: Path):
    where = f"controllers[{i}]"
    if not isinstance(entry, dict) or "name" not in entry:
        raise ValueError(f"{where}: expected a table with a name, got {entry!r}")
    unknown = set(entry) - {"name", "settings", "settings_file"}
    if unknown:
        raise ValueError(f"{where}: unknown fields {sorted(unknown)} (expected name, settings, "
                         f"settings_file)")
    name = entry["name"]
    try:
        registry.get(name)
    except ValueError:
        raise ValueError(f"{where}.name: expected one of {list(registry.names(swept=True))}, "
                         f"got {name!r}") from None
    settings = {}
    if "settings_file" in entry:
        path = folder / entry["settings_file"]
        try:
            settings = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{where}.settings_file: cannot read {path} as JSON ({exc})") from None
        if not isinstance(settings, dict):
            raise ValueError(f"{where}.settings_file: {path} must hold a JSON object")
    settings = {**settings, **entry.get("settings", {})}
    try:
        checked = RunSpec(name, settings, duration=1.0).settings
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    return name, checked


def load_spec(source, folder: Path | None = None) -> SweepSpec:
    """Read and check a sweep spec: a path to a TOML file, or a dict of its contents
    (``folder``: where ``settings_file`` paths are relative to).

    Examples
    --------
    >>> spec = load_spec({"draws": 2, "controllers": [{"name": "SMC"}],
    ...                   "scenarios": {"no_payload": {}},
    ...                   "uncertainty": {"mass_error": {"uniform": [-0.1, 0.1]}}})
    >>> len(spec.expand()), spec.expand()[0].truth[0][0]
    (2, 'mass_error')
    >>> load_spec({"draws": 2, "controllers": [{"name": "SMC"}], "speed": 3})
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: speed: unknown field (expected one of controllers, draws, ...)
    """
    text = ""
    if isinstance(source, str | Path):
        path = Path(source)
        try:
            text = path.read_text()
            data = tomllib.loads(text)
        except OSError as exc:
            raise ValueError(f"spec: cannot read {path} ({exc.strerror or exc})") from None
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"spec: {path} is not valid TOML ({exc})") from None
        folder = path.parent if folder is None else folder
    else:
        data = dict(source)
    folder = Path(".") if folder is None else folder
    for key in data:
        if key not in _TOP:
            raise ValueError(f"{key}: unknown field (expected one of {', '.join(sorted(_TOP))})")
    draws = _integer("draws", data.get("draws", 100), 1)
    seed = _integer("seed", data.get("seed", 0), 0)
    duration = data.get("duration", 60.0)
    if isinstance(duration, bool) or not isinstance(duration, int | float) or not (
            0 < duration <= 60.0):
        raise ValueError(f"duration: expected 0 < duration <= 60 s, got {duration!r}")
    plant = data.get("plant", "analytic")
    if plant not in PLANT_KINDS:
        raise ValueError(f"plant: expected one of {PLANT_KINDS}, got {plant!r}")
    if data.get("reference", "paper") != "paper":
        raise ValueError(f"reference: only 'paper' (the test reference), got "
                         f"{data['reference']!r}")
    robots = data.get("robots", ["ericc_like"])
    if not isinstance(robots, list) or not robots:
        raise ValueError(f"robots: expected a non-empty list of names, got {robots!r}")
    entries = data.get("controllers")
    if not isinstance(entries, list) or not entries:
        raise ValueError("controllers: expected a non-empty array of tables ([[controllers]])")
    controllers = tuple(_controller(i, e, folder) for i, e in enumerate(entries))
    if len(set(controllers)) != len(controllers):
        raise ValueError("controllers: the same controller and settings appear twice")
    for i, robot in enumerate(robots):
        for name, settings in controllers:
            try:  # the robot's name, its plant and the controllers it takes
                RunSpec(name, settings, robot=robot, plant=plant, duration=1.0)
            except (ValueError, KeyError, TypeError) as exc:
                raise ValueError(f"robots[{i}]: {exc}") from None
    common = _check_distributions("uncertainty", data.get("uncertainty", {}))
    tables = data.get("scenarios", {name: {} for name in SCENARIOS})
    if not isinstance(tables, dict) or not tables:
        raise ValueError(f"scenarios: expected a table of {SCENARIOS}, got {tables!r}")
    scenarios = []
    for name, table in tables.items():
        if not isinstance(table, dict) or set(table) - {"uncertainty", "base"}:
            raise ValueError(f"scenarios.{name}: only 'base' and an 'uncertainty' table are "
                             f"allowed, got {table!r}")
        base = table.get("base", name if name in SCENARIOS else None)
        if base not in SCENARIOS:
            raise ValueError(f"scenarios.{name}: base: expected one of {SCENARIOS} (the paper "
                             f"scenario the controllers are designed for), got {base!r}")
        if name in SCENARIOS and base != name:
            raise ValueError(f"scenarios.{name}: is the paper scenario of that name; give "
                             f"another name to draw on the design of {base!r}")
        if not name or not CELL_NAME.fullmatch(name):
            raise ValueError(f"scenarios.{name}: a name of letters, digits, '_', '-' or '.' "
                             "(it names report sections and files)")
        merged = {**common, **_check_distributions(f"scenarios.{name}.uncertainty",
                                                   table.get("uncertainty", {}))}
        if ("disturbance_amplitude" in merged) != ("disturbance_frequency" in merged):
            raise ValueError(f"scenarios.{name}: disturbance_amplitude and "
                             f"disturbance_frequency are drawn together (give both)")
        scenarios.append((name, base, merged))
    return SweepSpec(draws, seed, float(duration), plant, tuple(robots), controllers,
                     tuple(scenarios), text)
