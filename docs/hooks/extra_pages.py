"""MkDocs hook: pages added to docs/ by other work join the nav without an edit of mkdocs.yml.

A Markdown file in ``docs/`` that the nav does not list (say ``docs/adaptive-filter.md``, written
with the code it describes) is appended to the nav's "Topics" section, created after "The
method" when needed; one in ``docs/tutorials/`` to "Tutorials". Each is titled by its first
heading. Generated pages (``api/``, ``source/``) and the hooks are not touched.
"""

from pathlib import Path

DOCS = Path(__file__).resolve().parents[1]
TOPICS, TUTORIALS, AFTER = "Topics", "Tutorials", "The method"


def _listed(nav):
    found = set()
    for item in nav:
        if isinstance(item, str):
            found.add(item)
        elif isinstance(item, dict):
            for value in item.values():
                found |= _listed(value) if isinstance(value, list) else {value}
    return found


def _section(nav, title, after=None):
    for item in nav:
        if isinstance(item, dict) and title in item:
            return item[title]
    entries = []
    names = [next(iter(i)) if isinstance(i, dict) else i for i in nav]
    position = names.index(after) + 1 if after in names else len(nav)
    nav.insert(position, {title: entries})
    return entries


def _title(path):
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    return path.stem.replace("-", " ").capitalize()


def unlisted_pages(nav):
    """The docs/*.md and docs/tutorials/*.md files the nav does not list, as docs paths."""
    listed = _listed(nav)
    pages = sorted(DOCS.glob("*.md")) + sorted((DOCS / "tutorials").glob("*.md"))
    return [p.relative_to(DOCS).as_posix() for p in pages
            if p.relative_to(DOCS).as_posix() not in listed]


def on_config(config):
    if not config.nav:
        return config
    for page in unlisted_pages(config.nav):
        title = TUTORIALS if page.startswith("tutorials/") else TOPICS
        section = _section(config.nav, title, after=AFTER)
        section.append({_title(DOCS / page): page})
    return config
