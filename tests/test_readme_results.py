"""The README's answer comes from the committed run, the guide's faults and sweep sections from
theirs: each section is regenerated and compared; the README's code runs as written."""

import json
import re
from pathlib import Path

import pytest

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


GUIDE = ROOT / "docs" / "guide.md"
"""Where the faults and sweep sections live (``--readme docs/guide.md``)."""


def _section(start, end):
    text = GUIDE.read_text()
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


def test_the_readme_is_read_in_two_minutes():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) < 200
    assert lines[0] == "# emran"
    commands = [i for i, line in enumerate(lines) if "python -m pip install -e " in line
                and not line.startswith("-")]
    assert len(commands) == 2 and "emran reproduce" in lines[commands[0]]
    assert "python -m pytest" in lines[commands[1]]
    assert lines.index("## The answer") < 40  # the answer comes right after the commands


@pytest.mark.parametrize("index", [0, 1])
def test_the_readme_code_runs_as_written(index, tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) == 2  # the learner and the controller
    assert len(blocks[index].strip().splitlines()) <= 16
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(blocks[index], f"README.md block {index}", "exec"), namespace)
    if index == 0:
        assert (tmp_path / "hermite.npz").is_file() and 1 <= namespace["net"].n_neurons <= 25
    else:
        assert namespace["result"].tracking_error.shape[1] == 2


def _readme_studies():
    from emran.experiments.conditions import README_ROBOTS

    return [p.name for p in sorted(COMMITTED.glob("conditions*"))
            if json.loads((p / "conditions.json").read_text())["robot"] in README_ROBOTS]


def test_the_readme_shows_a_committed_study_of_each_of_its_robots():
    from emran.experiments.conditions import README_ROBOTS

    robots = {json.loads((COMMITTED / f / "conditions.json").read_text())["robot"]
              for f in _readme_studies()}
    assert robots == set(README_ROBOTS)


@pytest.mark.parametrize("folder", _readme_studies())
def test_readme_answer_is_the_committed_conditions_study(folder):
    """Every committed study of the README's robots (the 2-link arm's, the Puma's) is its
    README section, rewritten from its results by the code that writes it."""
    from emran.experiments.conditions import readme_markers, readme_section

    text = (ROOT / "README.md").read_text()
    source = f"docs/results/{folder}/conditions.json"
    document = json.loads((ROOT / source).read_text())
    start_marker, end_marker = readme_markers(document["robot"])
    start, end = text.index(start_marker), text.index(end_marker) + len(end_marker)
    assert text[start:end] == readme_section(document, source)
    assert start < text.index("<!-- results:start")  # the answer comes first
