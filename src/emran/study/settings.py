"""Controller settings as data: the paper's (Tables I, II, IV) and the tuner's (a versioned file).

A controller's settings are a JSON object, by kind:

- a sliding mode law (27)-(32): ``"sliding": {"lambda_": [l2, l3], "alpha": a, "theta": [t2, t3]}``;
- with a network (NN-SMC, EKF-EMRAN SMC, TDE+NN-SMC): also ``"network"``, the
  :class:`~emran.network.EMRANConfig` fields that differ from Table I;
- ``PID``: ``"kp"``, ``"ki"``, ``"kd"`` per joint (V/rad, V/(rad s), V s/rad);
- ``Computed torque``: ``"kp"``, ``"kd"`` per joint (1/s^2, 1/s);
- ``Boundary-layer SMC``: ``"lambda_c"`` per joint (1/s) and ``"layer_gain"``, K / phi (1/s^2
  per unit of s), the layer's width phi following from the uncertainty bound K of the sector.

A settings file (written by ``emran tune``) is ``{"format": "emran-settings", "version": 1,
"command", "seed", "trials", "versions", "objective", "controllers": {name: {"settings",
"best_objective", "trials": [{"number", "params", "objective", ...}]}}}``; :func:`load` checks the
format and version. The package ships the output of one recorded run (:data:`SHIPPED`).
"""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path

from emran.control import PAPER_TABLE2, PAPER_TABLE4
from emran.network import EMRANConfig
from emran.study.names import EKF_EMRAN_SMC, NN_SMC, PID, SMC, TDE_NN_SMC, TDE_SMC

__all__ = ["FORMAT", "SETTINGS_VERSION", "SHIPPED", "TABLE2", "load", "paper_settings", "save",
           "shipped", "network_config_of"]

FORMAT = "emran-settings"
SETTINGS_VERSION = 1
SHIPPED = "tuned-settings.json"
"""The file in ``emran.study`` that ``emran reproduce`` uses by default."""

TABLE2 = {key: list(v) if isinstance(v, tuple) else v for key, v in PAPER_TABLE2.items()}
"""Table II's Lambda, alpha and theta as settings (the sector rho_s is computed from our
arm)."""
TABLE4 = {key: list(v) for key, v in PAPER_TABLE4.items()}
"""Table IV's PID gains as settings (PAPER-NOTES 10)."""


def paper_settings() -> dict:
    """The paper's settings of its controllers, and Table II's for the other sliding mode laws:
    Table I's network (``EMRANConfig.paper()``), Table II's surface, Table IV's PID."""
    sliding = {"sliding": dict(TABLE2)}
    with_network = {"sliding": dict(TABLE2), "network": {}}
    return {NN_SMC: with_network, EKF_EMRAN_SMC: with_network, TDE_NN_SMC: with_network,
            SMC: sliding, TDE_SMC: sliding, PID: dict(TABLE4)}


def network_config_of(settings: dict, adaptive: bool) -> EMRANConfig:
    """The EMRANConfig of a controller's settings: Table I changed by its ``"network"``."""
    return EMRANConfig.paper(adaptive=adaptive, **settings.get("network", {}))


def save(document: dict, path) -> Path:
    """Write a settings document whole (temporary name in the same folder, then os.replace)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_text(json.dumps(document, indent=1, allow_nan=False))
    os.replace(tmp, path)
    return path


def load(path) -> dict:
    """A settings document from ``path``, its format and version checked."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"settings: {path} is not JSON ({exc})") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ValueError(f"settings: {path} is not an {FORMAT} file")
    if document.get("version") != SETTINGS_VERSION:
        raise ValueError(f"settings: {path} has version {document.get('version')!r}, expected "
                         f"{SETTINGS_VERSION}")
    return document


def shipped() -> dict:
    """The settings the package ships (one recorded run of ``emran tune``)."""
    with resources.as_file(resources.files("emran.study") / SHIPPED) as path:
        return load(path)


def controller_settings(document: dict) -> dict:
    """{controller name: settings} of a settings document."""
    return {name: entry["settings"] for name, entry in document["controllers"].items()}
