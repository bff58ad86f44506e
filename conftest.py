"""Test-suite settings: optional adapters' doctests and hypothesis profiles.

numba compiles a kernel on its first call (seconds on a cold cache), which hypothesis would
report as a deadline miss of whatever example came first, so no test has a deadline. Under CI the
example sequence is fixed (``derandomize``), so that a run's verdict depends on the code alone;
elsewhere hypothesis explores afresh each run.
"""

import importlib.util
import os

from hypothesis import settings

collect_ignore = []
for module, path in (("river", "src/emran/compat/river.py"),
                     ("sklearn", "src/emran/compat/sklearn.py")):
    if importlib.util.find_spec(module) is None:
        collect_ignore.append(path)

settings.register_profile("emran", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "emran")
