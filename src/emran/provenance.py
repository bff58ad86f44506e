"""What every committed artefact records about how it was made: the code version and the hash of
the settings it ran with, so that a result that no longer matches the shipped settings is found
(``tests/test_committed_artefacts.py``) instead of read.

The settings hash covers what decides the experiments' controllers: the paper's settings
(:func:`emran.study.settings.paper_settings`) and the controllers' settings of the shipped tuner
run (:func:`emran.study.settings.shipped`), as canonical JSON.
"""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from pathlib import Path

import numpy as np

import emran

__all__ = ["provenance", "settings_hash"]


def settings_hash(document: dict | None = None) -> str:
    """SHA-256 of the paper's settings and of the controllers' settings of ``document`` (a
    settings document of :mod:`emran.study.settings`; default: the shipped one)."""
    from emran.study.settings import controller_settings, paper_settings, shipped

    document = shipped() if document is None else document
    both = {"paper": paper_settings(), "tuned": controller_settings(document)}
    return hashlib.sha256(json.dumps(both, sort_keys=True, allow_nan=False).encode()).hexdigest()


def _commit() -> str | None:
    """The git commit of the checkout the package runs from (``+dirty`` with local changes),
    or None outside a git checkout."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"],
                                capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def provenance(document: dict | None = None) -> dict:
    """``{"emran", "commit", "settings_sha256", "python", "numpy"}`` for an artefact made now
    with the settings ``document`` (default: the shipped one)."""
    return {"emran": emran.__version__, "commit": _commit(),
            "settings_sha256": settings_hash(document), "python": platform.python_version(),
            "numpy": np.__version__}
