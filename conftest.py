"""Test-suite settings: optional adapters' doctests, hypothesis profiles, and the system
dependencies checked once, before any test runs.

numba compiles a kernel on its first call (seconds on a cold cache), which hypothesis would
report as a deadline miss of whatever example came first, so no test has a deadline. Under CI the
example sequence is fixed (``derandomize``), so that a run's verdict depends on the code alone;
elsewhere hypothesis explores afresh each run.
"""

import importlib.util
import os
from pathlib import Path

import pytest
from hypothesis import settings

collect_ignore = []
for module, path in (("river", "src/emran/compat/river.py"),
                     ("sklearn", "src/emran/compat/sklearn.py")):
    if importlib.util.find_spec(module) is None:
        collect_ignore.append(path)

settings.register_profile("emran", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "emran")

SYSTEM_DEPENDENCIES = {
    "/usr/bin/chromium": "tests/docs/test_browser.py (Debian's chromium)",
    "/usr/bin/clang": "tests/export/test_export_fuzz.py (Debian's clang, libFuzzer)",
}
"""What the suite needs from the system; tools/install-system-deps.sh installs each."""


def pytest_collection_finish(session):
    """Stop with one line, before the first test, when a collected test needs a system package
    that is missing (rather than one error per test)."""
    needed = {item.path.name for item in session.items}
    missing = [f"{path} for {who}" for path, who in SYSTEM_DEPENDENCIES.items()
               if Path(who.split()[0]).name in needed and not Path(path).is_file()]
    if missing:
        pytest.exit(f"missing system dependency: {'; '.join(missing)}: run "
                    "`bash tools/install-system-deps.sh`", returncode=4)
