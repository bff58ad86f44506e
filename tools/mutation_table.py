"""The score table of docs/mutation.md, from the score files the mutation tools write.

    python tools/mutation_table.py      # rewrites the table between the markers of docs/mutation.md

``docs/mutation/GROUP.txt`` holds the latest run of a group (tools/mutation.sh, or
tools/mutate_kernels.py or tools/mutate_c.py with ``--out``; a C file is named by its path
under ``src``), ``docs/mutation/first/GROUP.txt`` its first run, kept
as it was; the table gives both per module, so the note never quotes a score by hand
(tests/test_mutation_scores.py checks that the committed table is this one). Its last column
says whether the latest run mutated the module as it is now: the SHA-256 the report recorded
against the file's. An edit of a scored module changes the table (the test then asks for it
to be written again), and the table then says the score is of the source before the edit.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from mutation_score import fingerprint, module_path  # this folder is on a script's path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- scores:begin -->", "<!-- scores:end -->"
SCORE_LINE = re.compile(r"^(\S+)(?: \(numba kernels\))?: (\d+) of (\d+) killed \(([^)]*)\)")
SOURCE_LINE = re.compile(r"^# source (\S+) sha256=([0-9a-f]{64})$")


def scores(path: Path) -> dict[str, tuple[int, int]]:
    """Module -> (killed, mutants that ran) from one score file."""
    found = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        match = SCORE_LINE.match(line)
        if match:
            found[match.group(1)] = (int(match.group(2)), int(match.group(3)))
    return found


def sources(path: Path) -> dict[str, str]:
    """Module -> the SHA-256 of its file as the run recorded it in the score file."""
    found = (SOURCE_LINE.match(line) for line in path.read_text(encoding="utf-8").splitlines())
    return {m.group(1): m.group(2) for m in found if m}


def _current(module: str, recorded: str | None, src: Path) -> str:
    if recorded is None:
        return "not recorded"
    path = module_path(src, module)
    now = fingerprint(path) if path.exists() else None
    return "yes" if now == recorded else "**no: changed since**"


def _cell(counts: tuple[int, int] | None) -> str:
    if counts is None:
        return "-"
    killed, ran = counts
    percent = f"{100.0 * killed / ran:.1f} %" if ran else "-"
    return f"{killed} of {ran} ({percent})"


def table(folder: Path, src: Path = ROOT / "src") -> str:
    """The Markdown table: group, module, first run, latest run (killed of the mutants run),
    and whether the latest run mutated the module's current source (under ``src``)."""
    rows = ["| group | module | first run | latest run | latest run on the current source |",
            "|---|---|---|---|---|"]
    for latest_file in sorted(folder.glob("*.txt")):
        group = latest_file.stem
        first_file = folder / "first" / latest_file.name
        first = scores(first_file) if first_file.exists() else {}
        recorded = sources(latest_file)
        for module, counts in sorted(scores(latest_file).items()):
            rows.append(f"| {group} | `{module}` | {_cell(first.get(module))} | {_cell(counts)} "
                        f"| {_current(module, recorded.get(module), src)} |")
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
