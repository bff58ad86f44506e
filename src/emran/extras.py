"""The optional dependencies: which extra installs each, and the one error a command gives when
one is missing.

The base install (``pip install -e .``) runs ``emran reproduce`` on the embedded 2-link arm. Every
other package is imported only where it is used; when it is missing, :func:`require` (or the
``ModuleNotFoundError`` it would have raised, caught by the ``emran`` command) becomes a
:class:`MissingExtra` whose message names the extra that installs it.
"""

from __future__ import annotations

import importlib

__all__ = ["EXTRAS", "MissingExtra", "extra_for", "installed", "require"]

EXTRAS = {
    "pinocchio": "robots",
    "example_robot_data": "robots",
    "dask": "sweep",
    "distributed": "sweep",
    "pyarrow": "sweep",
    "pandas": "sweep",
    "optuna": "tune",
    "river": "river",
    "sklearn": "sklearn",
    "mkdocs": "docs",
}
"""Top-level module -> the extra of ``pyproject.toml`` that installs it."""


class MissingExtra(ImportError):
    """An optional package is not installed; the message says which extra installs it."""

    def __init__(self, module: str, extra: str, needed_for: str = ""):
        self.module, self.extra = module, extra
        purpose = f" for {needed_for}" if needed_for else ""
        super().__init__(f"this needs the optional package {module!r}{purpose}: "
                         f'pip install -e ".[{extra}]"', name=module)


def extra_for(exc: BaseException) -> MissingExtra | None:
    """``exc`` as a :class:`MissingExtra` when it is the import error of an optional package,
    else None.

    >>> extra_for(ModuleNotFoundError("No module named 'pinocchio'", name="pinocchio")).extra
    'robots'
    >>> extra_for(ModuleNotFoundError("No module named 'numpyy'", name="numpyy")) is None
    True
    """
    if isinstance(exc, MissingExtra):
        return exc
    if isinstance(exc, ModuleNotFoundError) and exc.name:
        top = exc.name.split(".")[0]
        if top in EXTRAS:
            return MissingExtra(top, EXTRAS[top])
    return None


def require(module: str, needed_for: str = ""):
    """Import and return ``module``, or raise :class:`MissingExtra` naming its extra."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        missing = extra_for(exc)
        if missing is None:
            raise
        raise MissingExtra(missing.module, missing.extra, needed_for) from None


def installed(module: str) -> bool:
    """Whether ``module`` imports here (a peer library a benchmark or study uses if present).

    >>> installed("json"), installed("surely_not_a_module_emran_needs")
    (True, False)
    """
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True
