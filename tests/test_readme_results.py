"""The README's results come from the committed run: its section is regenerated and compared."""

import json
from pathlib import Path

from emran.experiments.report import README_END, README_START, markdown_report, readme_section

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "results"


def test_readme_results_section_is_the_committed_runs():
    text = (ROOT / "README.md").read_text()
    start, end = text.index(README_START), text.index(README_END) + len(README_END)
    results = json.loads((COMMITTED / "results.json").read_text())
    assert text[start:end] == readme_section(results)


def test_committed_results_md_is_the_committed_runs():
    results = json.loads((COMMITTED / "results.json").read_text())
    assert (COMMITTED / "results.md").read_text() == markdown_report(results)


def _section(start, end):
    text = (ROOT / "README.md").read_text()
    return text[text.index(start):text.index(end) + len(end)]


def test_readme_faults_section_is_the_committed_faults_run():
    from emran.faults.report import README_END, README_START, findings, readme_section

    results = json.loads((COMMITTED / "faults" / "faults.json").read_text())
    assert results["findings"] == findings(results)  # the saved sentences are the table's
    assert _section(README_START, README_END) == readme_section(results)


def test_readme_sweep_section_is_the_committed_sweep():
    from emran.sweep.report import README_END, README_START, findings, readme_section

    summary = json.loads((COMMITTED / "sweep-2link" / "summary.json").read_text())
    assert summary["findings"] == findings(summary["cells"])
    assert _section(README_START, README_END) == readme_section(summary)
