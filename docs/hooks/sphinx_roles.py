"""MkDocs hook: the docstrings' Sphinx roles (``:class:`~emran.network.EMRAN```) become links.

The package's docstrings are numpy style with Sphinx cross-reference roles; mkdocstrings renders
them as Markdown, which would show the role as text (``:class:EMRAN``). Here each role becomes
its name in code, linked (through mkdocs-autorefs, as an optional reference) to the object's API
entry when the name resolves in the package; a name that does not (``:meth:`paper``` inside its
class, ``numpy.ndarray``) stays plain code. ``~`` shows the last component only, as in Sphinx.
"""

import functools
import re
from pathlib import Path

import griffe

SRC = Path(__file__).resolve().parents[2] / "src"
_ROLE = re.compile(r":(?:py:)?(?:class|meth|func|mod|attr|data|exc|obj):<code>(~?)([\w.]+)</code>")


@functools.cache
def _package():
    return griffe.load("emran", search_paths=[str(SRC)], resolve_aliases=False)


def canonical(name):
    """The canonical dotted path of ``name`` in the package, or None when it does not resolve."""
    if not name.startswith("emran."):
        return None
    try:
        return _package()[name.removeprefix("emran.")].canonical_path
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def _replace(match):
    tilde, name = match.groups()
    shown = f"<code>{name.rpartition('.')[2] if tilde else name}</code>"
    target = canonical(name)
    return f'<autoref identifier="{target}" optional>{shown}</autoref>' if target else shown


def on_page_content(html, page, config, files):
    return _ROLE.sub(_replace, html) if ":<code>" in html else html


def on_serve(server, config, builder):
    _package.cache_clear()  # the sources change while serving
    return server
