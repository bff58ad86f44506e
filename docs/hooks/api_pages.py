"""MkDocs hook: the API reference, one page per subpackage, generated from the package itself.

Every public module (no leading underscore) of every public subpackage of ``src/emran`` gets a
``::: emran.x.y`` entry that mkdocstrings renders from its docstrings; the top-level modules
(``emran.sim``, ``emran.metrics``, ``emran.cli``) share a page. A subpackage or module added to
the package appears in the reference and in its nav section at the next build, with no edit
here. ``emran.bench`` is left out: its modules are the cases behind ``emran bench``, whose
output is the Results page.
"""

import ast
import sys
from pathlib import Path

from mkdocs.structure.files import File

sys.path.insert(0, str(Path(__file__).resolve().parent))
from source_pages import PACKAGE  # noqa: E402

LEFT_OUT = {"bench"}
NAV_TITLE = "API reference"
TOP_LEVEL = "modules"  # the page of the top-level modules: api/modules.md


def _public(path):
    return not path.name.startswith("_")


def subpackages():
    """The public subpackages, ``["compat", "control", ...]``, in name order."""
    return sorted(p.name for p in PACKAGE.iterdir()
                  if p.is_dir() and (p / "__init__.py").is_file() and _public(p)
                  and p.name not in LEFT_OUT)


def modules_of(package):
    """The dotted names of the public modules of a subpackage (or of the top level, None), a
    package inside it (``network/parts``) and its modules included."""
    folder = PACKAGE / package if package else PACKAGE
    prefix = f"emran.{package.replace('/', '.')}." if package else "emran."
    names = [prefix + p.stem for p in sorted(folder.glob("*.py"))
             if _public(p) and p.stem != "__init__"]
    if package:
        for inner in sorted(p for p in folder.iterdir()
                            if p.is_dir() and (p / "__init__.py").is_file() and _public(p)):
            names += [prefix + inner.name, *modules_of(f"{package}/{inner.name}")]
    return names


def api_modules():
    """Every module the reference renders, packages included."""
    names = set(modules_of(None))
    for package in subpackages():
        names.add(f"emran.{package}")
        names.update(modules_of(package))
    return names


def summary(path):
    """The first line of a module's docstring, '' when it has none."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _package_page(package):
    lines = [f"# emran.{package}", "", f"::: emran.{package}", "    options:",
             "      members: false", "      show_source: false", ""]
    for module in modules_of(package):
        lines += [f"::: {module}", ""]
    return "\n".join(lines)


def _top_level_page():
    lines = ["# Top-level modules", ""]
    for module in modules_of(None):
        lines += [f"::: {module}", ""]
    return "\n".join(lines)


def package_table():
    """Markdown table of the reference's pages, each with its docstring's first line."""
    rows = ["| page | what it holds |", "|---|---|"]
    for package in subpackages():
        rows.append(f"| [`emran.{package}`]({package}.md) | "
                    f"{summary(PACKAGE / package / '__init__.py')} |")
    names = ", ".join(f"`{m}`" for m in modules_of(None))
    rows.append(f"| [{names}]({TOP_LEVEL}.md) | the closed loop, the metrics, the command line |")
    return "\n".join(rows)


def on_config(config):
    entries = ["api/index.md"] + [{f"emran.{p}": f"api/{p}.md"} for p in subpackages()]
    entries.append({"emran.sim, metrics, cli": f"api/{TOP_LEVEL}.md"})
    for item in config.nav or []:
        if isinstance(item, dict) and NAV_TITLE in item:
            item[NAV_TITLE] = entries
    return config


def on_files(files, config):
    for package in subpackages():
        files.append(File.generated(config, f"api/{package}.md", content=_package_page(package)))
    files.append(File.generated(config, f"api/{TOP_LEVEL}.md", content=_top_level_page()))
    return files


def on_page_markdown(markdown, page, config, files):
    return markdown.replace("<!-- api-packages -->", package_table())
