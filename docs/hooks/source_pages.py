"""MkDocs hook: one page per module of ``src/emran``, its source with a numbered anchor per line.

The method page links each equation to the lines that implement it (``#__codelineno-0-N``, the
anchors pymdownx.highlight writes with ``anchor_linenums``), so a reader goes from the paper's
formula to the code in one click, offline. The pages are generated at build time from the files
themselves, never copied into docs/.
"""

import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "src" / "emran"


def modules():
    """Every module of the package, as paths relative to ``src`` (``emran/network/rbf.py``)."""
    return sorted(p.relative_to(PACKAGE.parent).as_posix() for p in PACKAGE.rglob("*.py"))


def page_uri(module):
    """Where the source page of ``emran/network/rbf.py`` lives in the site's docs."""
    return f"source/{module}.md"


def line_anchor(line):
    """The anchor of source line ``line`` (1-based) on a source page (its only code block)."""
    return f"__codelineno-0-{line}"


def _page(module):
    code = (PACKAGE.parent / module).read_text(encoding="utf-8")
    return (f"# `{module}`\n\n[All modules](../" + "../" * module.count("/") + "index.md)\n\n"
            f'```python linenums="1"\n{code}```\n')


def _index():
    rows = "\n".join(f"- [`{m}`]({m}.md)" for m in modules())
    return ("# Source\n\nThe package's modules as the docs were built from them, line by line; the "
            "method page links each equation here.\n\n" + rows + "\n")


_LINE_ID = re.compile(r'id="(__codelineno-[0-9-]+)"')


def on_page_content(html, page, config, files):
    # The line anchors are inside highlighted code, which MkDocs' anchor check does not read:
    # register the ids the final HTML really has, so links to a missing line still fail.
    if page.file.src_uri.startswith("source/"):
        page.present_anchor_ids.update(_LINE_ID.findall(html))
    return html


def on_files(files, config):
    files.append(File.generated(config, "source/index.md", content=_index()))
    for module in modules():
        files.append(File.generated(config, page_uri(module), content=_page(module)))
    return files
