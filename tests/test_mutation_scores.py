"""docs/mutation.md quotes the mutation scores the tools wrote, not figures typed by hand."""

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCORES = ROOT / "docs" / "mutation"


def _table_tool():
    spec = importlib.util.spec_from_file_location("mutation_table",
                                                  ROOT / "tools" / "mutation_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_score_file_is_read_module_by_module(tmp_path):
    tool = _table_tool()
    (tmp_path / "first").mkdir()
    (tmp_path / "first" / "g.txt").write_text(
        "# mutation group g\nemran.a: 3 of 4 killed (75.0 %); killed 3, survived 1\n"
        "    emran.a.x_f__mutmut_1 (survived)\n")
    (tmp_path / "g.txt").write_text(
        "# mutation group g\nemran.a: 4 of 4 killed (100.0 %); killed 4\n"
        "emran.b: 0 of 0 killed (-); not checked 2\n")
    (tmp_path / "k.txt").write_text(
        "# kernels\nemran._k (numba kernels): 1 of 3 killed (33.3 %); killed 1, survived 2\n")
    assert tool.scores(tmp_path / "g.txt") == {"emran.a": (4, 4), "emran.b": (0, 0)}
    assert tool.table(tmp_path).splitlines()[2:] == [
        "| g | `emran.a` | 3 of 4 (75.0 %) | 4 of 4 (100.0 %) |",
        "| g | `emran.b` | - | 0 of 0 (-) |",
        "| k | `emran._k` | - | 1 of 3 (33.3 %) |",
    ]


def test_the_note_quotes_the_table_of_the_committed_score_files():
    tool = _table_tool()
    note = (ROOT / "docs" / "mutation.md").read_text(encoding="utf-8")
    assert tool.with_table(note, SCORES) == note, "run python tools/mutation_table.py"


def test_every_score_the_note_quotes_in_its_text_is_in_a_score_file():
    note = (ROOT / "docs" / "mutation.md").read_text(encoding="utf-8")
    text = note[note.index(_table_tool().END):]  # the prose after the table
    written = "\n".join(path.read_text(encoding="utf-8") for path in SCORES.rglob("*.txt"))
    for quoted in re.findall(r"\d+ of \d+ killed \(\d+\.\d %\)", text):
        assert quoted in written, quoted
