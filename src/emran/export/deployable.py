"""The controllers of a reproduction that ``emran export`` can deploy, and where it finds them.

``emran reproduce`` writes, into ``RESULTS_DIR/controllers/``, each sliding mode controller of
both passes (the paper's settings and the equal-budget tuned ones) as ``emran export`` reads it:
its settings file (:mod:`emran.export.settings`) and, for a networked one, its trained learner
(``EMRAN.save``, seed 0, before any test run), designed for the payload scenario's sector (the
widest of the three, so the controller covers the arm with and without its 2 kg). The manifest
``controllers.json`` lists every controller, with its files or the reason the C library cannot
run it yet. ``emran export --from RESULTS_DIR --controller NAME`` then needs nothing else.
"""

from __future__ import annotations

import json
from pathlib import Path

from emran.control.deployed import c_estimator
from emran.export.settings import ControllerSettings
from emran.files import file_stem, write_json, write_text

__all__ = ["DESIGN_SCENARIO", "FOLDER", "MANIFEST", "c_estimator", "find", "write_deployable"]

FOLDER, MANIFEST = "controllers", "controllers.json"
MANIFEST_VERSION = 1
DESIGN_SCENARIO = "payload"
"""The scenario whose sector the exported controllers are designed for."""


def write_deployable(folder: Path, controllers: dict) -> dict:
    """Write ``controllers`` ({pass: {name: (controller, bounds)}}) into ``folder``/FOLDER as
    settings and learner files with the manifest; returns the manifest."""
    from emran.export.learner_file import read_learner

    target = Path(folder) / FOLDER
    target.mkdir()
    manifest = {"version": MANIFEST_VERSION, "design_scenario": DESIGN_SCENARIO, "seed": 0,
                "controllers": {}}
    for pass_name, named in controllers.items():
        entries = manifest["controllers"].setdefault(pass_name, {})
        for name, (controller, bounds) in named.items():
            stem = f"{pass_name}-{file_stem(name)}"
            try:
                kind, guard, network = c_estimator(controller)
                entry = {"estimator": kind, "guarded": guard,
                         "settings": f"{stem}.settings.json", "network": None}
                if network is not None:
                    entry["network"] = f"{stem}.network.npz"
                    network.save(target / entry["network"])
                    read_learner(target / entry["network"])  # the exporter's own check
                settings = ControllerSettings.from_controller(controller, bounds, kind, guard)
                write_text(target / entry["settings"], settings.to_json())
            except ValueError as exc:
                for leftover in target.glob(f"{stem}.*"):
                    leftover.unlink()
                entry = {"not_exportable": str(exc)}
            entries[name] = entry
    write_json(target / MANIFEST, manifest, indent=1)
    return manifest


def find(results_dir, controller: str, pass_name: str = "paper") -> tuple[Path, Path | None]:
    """The settings file and learner file (None without a network) of ``controller`` of
    ``pass_name`` in the folder ``emran reproduce`` wrote; ValueError naming what is missing."""
    folder = Path(results_dir) / FOLDER
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"--from: {results_dir} has no {FOLDER}/{MANIFEST}; run `emran "
                         f"reproduce --out {results_dir}` first") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"--from: {folder / MANIFEST} is not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("version") != MANIFEST_VERSION:
        raise ValueError(f"--from: {folder / MANIFEST} is not a version-{MANIFEST_VERSION} "
                         "manifest of emran reproduce")
    passes = manifest.get("controllers", {})
    if pass_name not in passes:
        raise ValueError(f"--pass: expected one of {sorted(passes)}, got {pass_name!r}")
    entries = passes[pass_name]
    if controller not in entries:
        raise ValueError(f"--controller: expected one of {sorted(entries)}, got {controller!r}")
    entry = entries[controller]
    if "not_exportable" in entry:
        raise ValueError(f"--controller: {controller} ({pass_name} settings) cannot be "
                         f"exported: {entry['not_exportable']}")
    for key in ("settings", "network"):  # the manifest names files, never paths
        if entry.get(key) is not None and Path(entry[key]).name != entry[key]:
            raise ValueError(f"--from: {folder / MANIFEST}: {key} must be a file name, got "
                             f"{entry[key]!r}")
    network = folder / entry["network"] if entry.get("network") else None
    return folder / entry["settings"], network
