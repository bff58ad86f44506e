"""The score table of docs/mutation.md, from the score files the mutation tools write.

    python tools/mutation_table.py      # rewrites the table between the markers of docs/mutation.md

``docs/mutation/GROUP.txt`` holds the latest run of a group (tools/mutation.sh, or
tools/mutate_kernels.py with ``--out``), ``docs/mutation/first/GROUP.txt`` its first run, kept
as it was; the table gives both per module, so the note never quotes a score by hand
(tests/test_mutation_scores.py checks that the committed table is this one).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- scores:begin -->", "<!-- scores:end -->"
SCORE_LINE = re.compile(r"^(\S+)(?: \(numba kernels\))?: (\d+) of (\d+) killed \(([^)]*)\)")


def scores(path: Path) -> dict[str, tuple[int, int]]:
    """Module -> (killed, mutants that ran) from one score file."""
    found = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        match = SCORE_LINE.match(line)
        if match:
            found[match.group(1)] = (int(match.group(2)), int(match.group(3)))
    return found


def _cell(counts: tuple[int, int] | None) -> str:
    if counts is None:
        return "-"
    killed, ran = counts
    percent = f"{100.0 * killed / ran:.1f} %" if ran else "-"
    return f"{killed} of {ran} ({percent})"


def table(folder: Path) -> str:
    """The Markdown table: group, module, first run, latest run (killed of the mutants run)."""
    rows = ["| group | module | first run | latest run |", "|---|---|---|---|"]
    for latest_file in sorted(folder.glob("*.txt")):
        group = latest_file.stem
        first_file = folder / "first" / latest_file.name
        first = scores(first_file) if first_file.exists() else {}
        for module, counts in sorted(scores(latest_file).items()):
            rows.append(f"| {group} | `{module}` | {_cell(first.get(module))} | {_cell(counts)} |")
    return "\n".join(rows)


def with_table(note: str, folder: Path) -> str:
    """``note`` with the text between the markers replaced by :func:`table`."""
    start, stop = note.index(BEGIN) + len(BEGIN), note.index(END)
    return note[:start] + "\n" + table(folder) + "\n" + note[stop:]


def main() -> int:
    sys.path.insert(0, str(ROOT / "src"))  # the repository's own emran
    from emran.files import write_text

    note = ROOT / "docs" / "mutation.md"
    write_text(note, with_table(note.read_text(encoding="utf-8"), ROOT / "docs" / "mutation"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
