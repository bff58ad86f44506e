"""``emran report`` on a results.json it did not write: every problem of the file is one line
naming the file, the JSON path and the expectation, exit code 1, no traceback, and nothing is
written into --out (nor outside it)."""

import copy
import json
import os
from pathlib import Path

import pytest

from emran.cli import main
from emran.experiments import report as report_module
from emran.experiments import results_file
from emran.experiments.report import rebuild
from emran.experiments.results_file import MAX_DEPTH, load_results, validate_results
from emran.experiments.verdict import FIGURE

COMMITTED = Path(__file__).resolve().parents[2] / "docs" / "results" / "results.json"
HUGE, NAN = "__huge__", "__nan__"  # replaced in the text: json.dumps writes neither


@pytest.fixture(scope="module")
def committed():
    return json.loads(COMMITTED.read_text())


def _write(folder: Path, document) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    text = json.dumps(document).replace(f'"{HUGE}"', "1e400").replace(f'"{NAN}"', "NaN")
    path = folder / "results.json"
    path.write_text(text)
    return path


def _set(document, path, value):
    node = document
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return document


def _refused(capsys, source: Path, out: Path, *fragments):
    """The CLI's answer to ``source``: exit 1, one line holding ``fragments``, out empty."""
    assert main(["report", str(source), "--out", str(out)]) == 1
    captured = capsys.readouterr()
    err = captured.err
    assert err.count("\n") == 1 and err.startswith("emran report: error:"), err
    assert "Traceback" not in err and captured.out == ""
    for fragment in fragments:
        assert fragment in err
    # the CLI makes the folder to prove it takes files (cli.py); nothing is put in it
    assert not out.exists() or sorted(out.iterdir()) == []
    return err


CASES = [
    (("version",), KeyError, "at $: 'version' is a required property"),
    (("version",), 99, "at $.version: expected 2, got 99"),
    (("version",), "2", "at $.version: expected 2, got '2'"),
    (("table3", "SMC", "payload", "q2", "mean"), "big",
     "at $.table3.SMC.payload.q2.mean: expected a finite number"),
    (("table3", "SMC", "payload", "q2", "mean"), 10**400,
     "at $.table3.SMC.payload.q2.mean: expected a finite number"),
    (("table3", "SMC", "payload", "q2", "mean"), HUGE,
     "at $.table3.SMC.payload.q2.mean: expected a finite number of size at most 1e+100, "
     "got inf"),
    (("table3", "SMC", "payload", "q2", "mean"), 1e300, "expected a finite number"),
    (("iae_measured", "table3", "PID", "no_payload", "q3", "values", 0), NAN,
     "at $.iae_measured.table3.PID.no_payload.q3.values[0]: expected a finite number"),
    (("table3", "NN-SMC", "no_payload", "q2", "mean"), 0.0,
     "at $.table3['NN-SMC'].no_payload.q2.mean: 0.0 is less than or equal to the minimum of 0"),
    (("duration",), "60", "at $.duration: expected a finite number"),
    (("seeds",), "0,1", "at $.seeds: expected array"),
    (("network", "max_neurons"), 3.5, "at $.network.max_neurons: expected a finite integer"),
    (("network", "whiteness", "passed"), True, "at $.network.whiteness.passed: expected array"),
    (("table5",), KeyError, "at $: 'table5' is a required property"),
    (("sector", "g_min_per_scenario", "no_payload"), 0, "g_min_per_scenario.no_payload"),
    (("paper", "network", "residual_mse", 0), 0, "paper.network.residual_mse[0]"),
    (("ratios", "NN-SMC / SMC", "ours"), [0.1, 0.2], "ratios['NN-SMC / SMC'].ours"),
    (("tuned", "settings", "controllers"), KeyError,
     "at $.tuned.settings: 'controllers' is a required property"),
    (("figures", 0, 0), "../outside.png", "at $.figures[0]"),
    (("figures", 0), "/etc/passwd", "at $.figures[0]"),
]


@pytest.mark.parametrize("path, value, message", CASES,
                         ids=[f"{'.'.join(map(str, p))}={v!r:.20}" for p, v, _ in CASES])
def test_a_hostile_results_file_is_refused_on_one_line(committed, tmp_path, capsys, path,
                                                       value, message):
    source = _write(tmp_path / "in", _set(copy.deepcopy(committed), path, value))
    _refused(capsys, source, tmp_path / "out", f"results_json: {source}", message)


@pytest.mark.parametrize("text, message", [
    ("[1, 2]", "at $: expected object, got [1, 2]"),
    ('{"version": 2,', "not valid JSON"),
    ("\xff\xfe{", "not valid JSON"),
    ("[" * 100000 + "]" * 100000, "nested deeper than"),
])
def test_a_file_that_is_no_results_document_is_refused(tmp_path, capsys, text, message):
    source = tmp_path / "in" / "results.json"
    source.parent.mkdir()
    source.write_text(text, encoding="latin-1")
    _refused(capsys, source, tmp_path / "out", message)


def test_nesting_is_bounded_without_recursion(committed, tmp_path, capsys):
    deep = []
    for _ in range(MAX_DEPTH + 5):
        deep = [deep]
    source = _write(tmp_path / "in", {**committed, "settings": {"x": deep}})
    _refused(capsys, source, tmp_path / "out", f"nested deeper than {MAX_DEPTH} levels")


def test_a_file_larger_than_the_limit_is_refused_before_it_is_read(tmp_path, capsys,
                                                                   monkeypatch):
    source = tmp_path / "in" / "results.json"
    source.parent.mkdir()
    source.write_bytes(COMMITTED.read_bytes())
    monkeypatch.setattr(results_file, "MAX_BYTES", 1000)
    monkeypatch.setattr(Path, "read_bytes", None)  # the check must not read it whole
    _refused(capsys, source, tmp_path / "out", f"{source.stat().st_size} bytes, larger than "
                                               "the 1000 a results.json may have")


def test_a_figure_linked_from_outside_the_folder_is_refused(committed, tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("not for the report")
    name = committed["figures"][0][0]
    source = _write(tmp_path / "in", committed)
    os.symlink(secret, source.parent / name)
    err = _refused(capsys, source, tmp_path / "out", "results_json: figures[0]",
                   f"{name!r} leads outside")
    assert str(secret) in err


def test_a_failure_while_writing_leaves_out_as_it_was(committed, tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.html").write_text("the previous report")
    source = _write(tmp_path / "in", committed)

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(report_module, "write_report", full_disk)
    with pytest.raises(OSError, match="No space left"):
        rebuild(source, out)
    assert sorted(p.name for p in out.iterdir()) == ["report.html"]  # no results.json, no
    assert (out / "report.html").read_text() == "the previous report"  # staging left behind


def test_figures_beside_the_file_are_copied_and_a_rebuild_in_place_works(committed, tmp_path,
                                                                         capsys):
    folder = tmp_path / "run"
    source = _write(folder, committed)
    name = committed["figures"][0][0]
    (folder / name).write_bytes(b"\x89PNG figure")
    out = tmp_path / "out"
    assert main(["report", str(source), "--out", str(out)]) == 0
    assert (out / name).read_bytes() == b"\x89PNG figure"
    assert f"<img src='{name}'" in (out / "report.html").read_text()
    assert sorted(p.name for p in out.iterdir()) == sorted([name, "report.html", "results.json",
                                                            "results.md", FIGURE[0]])
    assert main(["report", str(source), "--out", str(folder)]) == 0  # into its own folder
    assert (folder / name).read_bytes() == b"\x89PNG figure"
    assert load_results(folder / "results.json")["version"] == 2
    capsys.readouterr()


def test_the_committed_results_pass_the_schema(committed):
    validate_results(committed)
    validate_results(committed["tuned"] | {"paper": committed["paper"],
                                           "sweeps": committed["sweeps"], "elapsed_s": 1.0,
                                           "workers": 1, "baselines": committed["baselines"],
                                           "sector": committed["sector"]})
