"""One registry of the controllers: each declared once, found by every command that runs one.

A :class:`ControllerKind` says everything the commands need of a controller: its display name
(the one every table, plot, settings file and command line uses), how to build it for a robot
(``build(model, bounds, dt, settings, estimator) -> controller``, the controller protocol of
:func:`emran.sim.simulate`), its tuning space and how a trial's parameters become its settings
(``emran tune``), the settings a sweep spec may give it (``emran sweep``), and whether it
carries a network (which the tuner and the sweeps train first). ``emran tune`` tunes every
registered kind that has a space, ``emran sweep`` runs every registered kind a spec names.

The built-in controllers are declared at the end of this module, in the order that seeds the
tuner's samplers (``seed + index``, so their order is part of the shipped settings). A user's
controller is declared in their own module and registered from a function::

    # my_controllers.py
    from emran.study.registry import ControllerKind, register

    def declare():
        register(ControllerKind("PD", build=..., space={"kp": (1.0, 500.0, True)}))

and the commands find it when the environment names that function (every process of a Dask
cluster inherits it)::

    EMRAN_PLUGINS=my_controllers:declare emran tune --controllers PD --trials 20 --out pd.json

Examples
--------
>>> names(tuned=True)[:3]
('NN-SMC', 'EKF-EMRAN SMC', 'TDE+NN-SMC')
>>> get("boundary-layer SMC").name  # the sweeps' older spelling
'Boundary-layer SMC'
>>> get("LQR")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: controller: expected one of ['NN-SMC', 'EKF-EMRAN SMC', ...], got 'LQR'
"""

from __future__ import annotations

import functools
import importlib
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from emran.study import controllers as ctl
from emran.study.names import (
    BOUNDARY_LAYER_SMC,
    COMPUTED_TORQUE,
    EKF_EMRAN_SMC,
    NN_SMC,
    OLD_SPELLINGS,
    PID,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
)
from emran.study.spaces import NESTS, NETWORKED, SPACES, Choice, settings_from

__all__ = ["BUILT_IN", "PLUGINS_ENV", "ControllerKind", "get", "load_plugins", "names", "register",
           "unregister"]

PLUGINS_ENV = "EMRAN_PLUGINS"
"""Environment variable: comma-separated ``module:function`` entries, each called once (with
no argument) before the registry is first read, to register a user's controllers."""


@dataclass(frozen=True)
class ControllerKind:
    """One controller as the commands know it.

    Parameters
    ----------
    name : str
        The display name.
    build : callable
        ``build(model, bounds, dt, settings, estimator=None)``: a fresh controller for a robot
        with nominal ``model``, the sector ``bounds`` (a ModelBounds; ``bounds.voltage_limit``
        is the input limit), sampling time ``dt`` and ``settings`` (a dict); ``estimator`` is
        the trained network's estimate for a kind with ``network``. The sliding mode kinds
        also take the law's keyword options (Table II's ``rho_s``, ...).
    space : mapping, optional
        The tuning space ``{parameter: (low, high, log) or Choice}``; empty: not tuned.
    settings_from : callable, optional
        A trial's flat parameters -> the settings ``build`` takes (default: the parameters).
    sweep_settings : mapping or None
        ``{setting: (int or float, default)}`` a sweep spec may give; None: not in sweeps.
    from_sweep : callable, optional
        ``from_sweep(settings, values) -> settings``: the settings ``build`` takes when a
        sweep spec gives ``values`` (every sweep setting, defaults filled in) to a kind whose
        robot's setup runs it with ``settings``; default: ``values`` replace those keys.
    sweep_aliases : mapping
        ``{older name: setting}``: earlier names of sweep settings, which a spec may still use
        (a committed sweep's spelling).
    network : bool or None
        None without a network; True for an AEKF-EMRAN, False for an EKF-EMRAN (the tuner
        trains it before each trial).
    nests : str or None
        The kind whose space this one holds as a special case (PAPER-NOTES 26).
    aliases : tuple of str
        Older names that find this kind (a sweep spec's spelling).
    """

    name: str
    build: Callable
    space: Mapping = field(default_factory=dict)
    settings_from: Callable | None = None
    sweep_settings: Mapping | None = None
    from_sweep: Callable | None = None
    sweep_aliases: Mapping = field(default_factory=dict)
    network: bool | None = None
    nests: str | None = None
    aliases: tuple = ()

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"name: expected a non-empty string, got {self.name!r}")
        for what in ("build", "settings_from", "from_sweep"):
            value = getattr(self, what)
            if value is not None and not callable(value):
                raise ValueError(f"{what}: expected a callable, got {value!r}")
        if self.build is None:
            raise ValueError("build: expected a callable, got None")
        for key, entry in dict(self.space).items():
            if not (isinstance(entry, Choice) or _range(entry)):
                raise ValueError(f"space: {key!r} must be (low, high, log) with low < high "
                                 f"(low > 0 on a log scale) or a Choice, got {entry!r}")
        for key, entry in dict(self.sweep_settings or {}).items():
            if not (isinstance(entry, tuple) and len(entry) == 2 and entry[0] in (int, float)):
                raise ValueError(f"sweep_settings: {key!r} must be (int or float, default), "
                                 f"got {entry!r}")
        for old, new in dict(self.sweep_aliases).items():
            if new not in dict(self.sweep_settings or {}) or old in dict(self.sweep_settings):
                raise ValueError(f"sweep_aliases: {old!r} -> {new!r} must name a sweep setting "
                                 "under a name that is not one")
        if self.network not in (None, True, False):
            raise ValueError(f"network: expected None, True or False, got {self.network!r}")

    @property
    def tuned(self) -> bool:
        return bool(self.space)

    def settings(self, params: dict) -> dict:
        """The settings of a trial's flat ``params``."""
        return dict(params) if self.settings_from is None else self.settings_from(params)

    def swept(self, settings: dict, values: dict) -> dict:
        """The settings ``build`` takes when a sweep gives ``values`` to this kind, which its
        setup runs with ``settings`` (see ``from_sweep``); no ``values``: ``settings``."""
        if not values:
            return dict(settings)
        if self.from_sweep is None:
            return {**settings, **values}
        return self.from_sweep(settings, values)


def _range(entry) -> bool:
    """Whether ``entry`` is a float range (low, high, log) Optuna takes."""
    if not (isinstance(entry, tuple) and len(entry) == 3 and isinstance(entry[2], bool)):
        return False
    low, high = entry[:2]
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in (low, high)):
        return False
    return (0 < low < high) if entry[2] else low < high


_KINDS: dict[str, ControllerKind] = {}
_ALIASES: dict[str, str] = {}
_LOADED: set[str] = set()


def register(kind: ControllerKind) -> ControllerKind:
    """Add ``kind``; ValueError if its name or an alias is taken."""
    if not isinstance(kind, ControllerKind):
        raise ValueError(f"kind: expected a ControllerKind, got {kind!r}")
    for name in (kind.name, *kind.aliases):
        if name in _KINDS or name in _ALIASES:
            raise ValueError(f"name: a controller {name!r} is registered already")
    _KINDS[kind.name] = kind
    _ALIASES.update(dict.fromkeys(kind.aliases, kind.name))
    return kind


def unregister(name: str) -> None:
    """Remove the kind ``name`` and its aliases (a test's toy, after the test)."""
    kind = _KINDS.pop(get(name).name)
    for alias in kind.aliases:
        _ALIASES.pop(alias, None)


def load_plugins() -> None:
    """Call each ``module:function`` of :data:`PLUGINS_ENV` not called yet in this process."""
    for entry in filter(None, (e.strip() for e in os.environ.get(PLUGINS_ENV, "").split(","))):
        if entry in _LOADED:
            continue
        module, _, function = entry.partition(":")
        if not module or not function:
            raise ValueError(f"{PLUGINS_ENV}: expected module:function entries, got {entry!r}")
        _LOADED.add(entry)
        getattr(importlib.import_module(module), function)()


def get(name: str) -> ControllerKind:
    """The kind ``name`` (or an alias); ValueError naming the registered ones."""
    load_plugins()
    kind = _KINDS.get(_ALIASES.get(name, name)) if isinstance(name, str) else None
    if kind is None:
        raise ValueError(f"controller: expected one of {list(_KINDS)}, got {name!r}")
    return kind


def names(tuned: bool | None = None, swept: bool | None = None) -> tuple:
    """The registered names in declaration order; ``tuned``/``swept`` keep those with (True)
    or without (False) a tuning space / sweep settings."""
    load_plugins()
    return tuple(k.name for k in _KINDS.values()
                 if (tuned is None or k.tuned == tuned)
                 and (swept is None or (k.sweep_settings is not None) == swept))


# ------------------------------------------------------------------------------ the built-ins

_NETWORK_SWEEP = {"training_runs": (int, 4), "training_duration": (float, 60.0),
                  "training_seed": (int, 0)}
"""A networked controller's settings in a sweep: its network learns online on
``training_runs`` training references first (0: a cold start)."""
_SWEEP = {NN_SMC: _NETWORK_SWEEP, TDE_NN_SMC: _NETWORK_SWEEP, SMC: {}, TDE_SMC: {},
          # the benchmarks' tuning on the training reference (emran.bench.controllers)
          BOUNDARY_LAYER_SMC: {"lambda_c": (float, 20.0), "layer_gain": (float, 160.0)},
          PID: {"scale": (float, 1.0)}}
"""The settings a sweep spec gives each built-in controller (a PID ``scale`` multiplies the
gains its setup runs it with)."""
_SWEEP_ALIASES = {BOUNDARY_LAYER_SMC: {"slope": "lambda_c"}}
"""The committed 2-link sweep (``docs/results/sweep-2link``) spells Lambda_c ``slope``."""


def _trained_only(settings: dict, values: dict) -> dict:
    """A networked controller's sweep values say how its network is trained first (the run
    core reads them); its law runs with its setup's settings."""
    return settings


_FROM_SWEEP = {NN_SMC: _trained_only, TDE_NN_SMC: _trained_only, PID: ctl.scaled_gains}

_BUILDS = {NN_SMC: ctl.sliding_mode_of, EKF_EMRAN_SMC: ctl.sliding_mode_of,
           TDE_NN_SMC: ctl.sliding_mode_of, SMC: ctl.sliding_mode_of, TDE_SMC: ctl.time_delay_of,
           BOUNDARY_LAYER_SMC: ctl.boundary_layer_of, PID: ctl.pid_of,
           COMPUTED_TORQUE: ctl.computed_torque_of}
"""How each built-in is built from its settings (:mod:`emran.study.controllers`)."""
BUILT_IN = tuple(_BUILDS)
"""The built-in controllers, in the order that seeds the tuner's samplers. Their ``build`` is
what the tuner, the reproduction and the paper's setup call; the sweeps and the n-joint setups
train and copy the networks their own way first."""

for _name in BUILT_IN:
    register(ControllerKind(
        _name, build=_BUILDS[_name], space=SPACES[_name],
        settings_from=functools.partial(settings_from, _name), sweep_settings=_SWEEP.get(_name),
        from_sweep=_FROM_SWEEP.get(_name), sweep_aliases=_SWEEP_ALIASES.get(_name, {}),
        network=NETWORKED.get(_name), nests=NESTS.get(_name),
        aliases=OLD_SPELLINGS.get(_name, ())))
del _name
