"""docs/mutation.md quotes the mutation scores the tools wrote, not figures typed by hand."""

import hashlib
import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCORES = ROOT / "docs" / "mutation"


def _table_tool():
    """tools/mutation_table.py, imported as its script runs: with tools/ on the path."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        spec = importlib.util.spec_from_file_location("mutation_table",
                                                      ROOT / "tools" / "mutation_table.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(ROOT / "tools"))
    return module


def test_a_score_file_is_read_module_by_module(tmp_path):
    tool = _table_tool()
    src = tmp_path / "src" / "emran"
    src.mkdir(parents=True)
    (src / "a.py").write_text("x = 1\n")
    (src / "b.py").write_text("x = 2\n")
    digest = hashlib.sha256(b"x = 1\n").hexdigest()
    scores = tmp_path / "scores"
    (scores / "first").mkdir(parents=True)
    (scores / "first" / "g.txt").write_text(
        "# mutation group g\nemran.a: 3 of 4 killed (75.0 %); killed 3, survived 1\n"
        "    emran.a.x_f__mutmut_1 (survived)\n")
    (scores / "g.txt").write_text(
        f"# mutation group g\n# source emran.a sha256={digest}\n"
        f"# source emran.b sha256={digest}\n"
        "emran.a: 4 of 4 killed (100.0 %); killed 4\n"
        "emran.b: 0 of 0 killed (-); not checked 2\n")
    (scores / "k.txt").write_text(
        "# kernels\nemran._k (numba kernels): 1 of 3 killed (33.3 %); killed 1, survived 2\n")
    assert tool.scores(scores / "g.txt") == {"emran.a": (4, 4), "emran.b": (0, 0)}
    assert tool.sources(scores / "g.txt") == {"emran.a": digest, "emran.b": digest}
    assert tool.table(scores, tmp_path / "src").splitlines()[2:] == [
        "| g | `emran.a` | 3 of 4 (75.0 %) | 4 of 4 (100.0 %) | yes |",
        "| g | `emran.b` | - | 0 of 0 (-) | **no: changed since** |",
        "| k | `emran._k` | - | 1 of 3 (33.3 %) | not recorded |",
    ]


def test_the_score_tools_fingerprint_the_source_the_table_compares(tmp_path):
    """The line mutation_score.py (and mutate_kernels.py) write is the one the table reads."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from mutation_score import module_path, source_line
    finally:
        sys.path.remove(str(ROOT / "tools"))
    path = module_path(ROOT / "src", "emran.metrics")
    assert path == ROOT / "src" / "emran" / "metrics.py"
    (tmp_path / "m.txt").write_text(source_line("emran.metrics", path) + "\n")
    assert _table_tool().sources(tmp_path / "m.txt") == {
        "emran.metrics": hashlib.sha256(path.read_bytes()).hexdigest()}


def test_a_c_file_is_named_by_its_path_under_src(tmp_path):
    """tools/mutate_c.py names the C learner ``emran/export/c/emran_net.c``: the table reads
    its score line and compares the fingerprint with that file under ``src``."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from mutation_score import module_path, source_line
    finally:
        sys.path.remove(str(ROOT / "tools"))
    name = "emran/export/c/emran_net.c"
    c_file = ROOT / "src" / "emran" / "export" / "c" / "emran_net.c"
    assert module_path(ROOT / "src", name) == c_file
    c_dir = tmp_path / "src" / "emran" / "export" / "c"
    c_dir.mkdir(parents=True)
    (c_dir / "emran_net.c").write_text("int x;\n")
    scores = tmp_path / "scores"
    scores.mkdir()
    (scores / "c-learner.txt").write_text(
        f"# mutation of the C learner\n{source_line(name, c_dir / 'emran_net.c')}\n"
        f"{name}: 2 of 3 killed (66.7 %); killed 2, survived 1\n"
        "    line 1: 0.0 -> 1.0: int x = 1.0;\n")
    tool = _table_tool()
    assert tool.table(scores, tmp_path / "src").splitlines()[2:] == [
        f"| c-learner | `{name}` | - | 2 of 3 (66.7 %) | yes |"]
    (c_dir / "emran_net.c").write_text("int y;\n")
    assert tool.table(scores, tmp_path / "src").endswith("| **no: changed since** |")


def test_every_latest_score_records_the_source_it_mutated():
    tool = _table_tool()
    for path in SCORES.glob("*.txt"):
        assert set(tool.scores(path)) <= set(tool.sources(path)), path.name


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
