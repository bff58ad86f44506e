"""MkDocs hook: a marker ``<!-- note: 5 -->`` becomes PAPER-NOTES item 5, quoted in a box;
``<!-- notes: rest -->`` quotes every item no marker of the page placed.

The items are read from ``docs/PAPER-NOTES.md`` (its section 1, "Errata and interpretations") at
build time, so the method page quotes the notes as they stand, never a stale paraphrase. A marker
naming an item that does not exist fails the build.
"""

import re
from pathlib import Path

NOTES = Path(__file__).resolve().parents[1] / "PAPER-NOTES.md"
_ITEM = re.compile(r"^(\d+)\. ")
_MARKER = re.compile(r"<!-- note: (\d+) -->")
_REST = "<!-- notes: rest -->"
_TITLE = re.compile(r"^\*\*(.+?)\*\*\s*")


def paper_notes(text=None):
    """{item number: item text} of PAPER-NOTES section 1, continuation lines dedented."""
    text = NOTES.read_text(encoding="utf-8") if text is None else text
    section = text.split("\n## 1.", 1)[1].split("\n## ", 1)[0]
    items, current = {}, None
    for line in section.splitlines()[1:]:
        match = _ITEM.match(line)
        if match:
            current = int(match.group(1))
            items[current] = [line[match.end():]]
        elif current is not None:
            items[current].append(line[3:] if line.startswith("   ") else line)
    return {n: "\n".join(lines).strip() for n, lines in items.items()}


def admonition(number, body):
    """The note as a Material admonition titled by its bold lead sentence."""
    match = _TITLE.match(body)
    title = match.group(1) if match else ""
    rest = body[match.end():] if match else body
    lines = []
    for line in rest.splitlines():  # Markdown needs a blank line before a list
        if _ITEM.match(line) and lines and lines[-1] and not _ITEM.match(lines[-1].lstrip()):
            lines.append("")
        lines.append(line)
    indented = "\n".join("    " + line if line else "" for line in lines)
    return (f'!!! warning "PAPER-NOTES {number}: {title}"\n\n{indented}\n\n'
            f"    ([all notes](PAPER-NOTES.md))\n")


def on_page_markdown(markdown, page, config, files):
    if "<!-- note: " not in markdown:
        return markdown
    notes = paper_notes()

    quoted = set()

    def replace(match):
        number = int(match.group(1))
        if number not in notes:
            raise ValueError(f"{page.file.src_uri}: PAPER-NOTES has no item {number}")
        quoted.add(number)
        return admonition(number, notes[number])

    markdown = _MARKER.sub(replace, markdown)
    # the items no marker places (a note added since the page was written) are all quoted here
    rest = "\n".join(admonition(n, notes[n]) for n in sorted(notes) if n not in quoted)
    return markdown.replace(_REST, rest)
