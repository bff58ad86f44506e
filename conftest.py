"""Skip doctest collection of the optional adapters when their extra is not installed."""

import importlib.util

collect_ignore = []
for module, path in (("river", "src/emran/compat/river.py"), ("sklearn", "src/emran/compat/sklearn.py")):
    if importlib.util.find_spec(module) is None:
        collect_ignore.append(path)
