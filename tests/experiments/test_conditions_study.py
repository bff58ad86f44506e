"""The study of ``emran conditions`` on a tiny grid: a well-formed document, verdict sentences
computed from its numbers, the report, the command (issue 24, parts 3-5)."""

import copy
import json

import numpy as np
import pytest

from emran.experiments import conditions as study
from emran.experiments.conditions import (
    BASELINE,
    Budget,
    conditions_study,
    network_against_fixed,
    preset_sentence,
    relative_table,
    verdict_sentences,
    write_outputs,
)

TINY = Budget(trials=2, seeds=2, test_duration=3.0, n_training=1, training_duration=3.0,
              validation_duration=3.0, periodic_cycles=2, batch=2)
GRID = (("nominal", "actuator_delay"), ("TDE-SMC", "TDE2-SMC", "DOB-SMC", "EMRAN (online)"))


@pytest.fixture(scope="module")
def document():
    return conditions_study("ericc_like", quick=True, conditions=GRID[0], estimators=GRID[1],
                            budget=TINY, workers=1)


def test_document_is_well_formed(document):
    assert document["format"] == study.FORMAT and document["version"] == study.VERSION
    assert set(document["provenance"]) >= {"emran", "commit", "settings_sha256"}
    assert len(document["study_sha256"]) == 64
    assert document["settings"]["test_seeds"] == [0, 1]
    assert document["settings"]["budget"]["trials"] == TINY.trials
    assert list(document["conditions"]) == list(GRID[0])
    for entry in document["conditions"].values():
        assert list(entry["estimators"]) == list(GRID[1])
        for name, cell in entry["estimators"].items():
            assert cell["available"]
            assert len(cell["tuned"]["objectives"]) == TINY.trials
            assert len(cell["test"]["iae"]) == TINY.seeds
            why = cell["test"]["why"]
            assert why["n_mse"] >= 0 and 0 <= why["inside"] <= 1
            assert (why["prior_share"] is None) == (name != "EMRAN (online)")
    json.dumps(document, allow_nan=False)


def test_nesting_opens_with_tde_smcs_best(document):
    for entry in document["conditions"].values():
        inner = entry["estimators"][BASELINE]["tuned"]["params"]
        dob = entry["estimators"]["DOB-SMC"]["tuned"]
        assert dob["nested"]
        assert not entry["estimators"]["TDE2-SMC"]["tuned"]["nested"]
        # its first trial is TDE-SMC's best surface at the pole a = 0, TDE-SMC exactly: its
        # validation objective
        best = entry["estimators"][BASELINE]["tuned"]["objective"]
        assert dob["objectives"][0] == pytest.approx(best, rel=1e-12)
        assert inner


def test_same_spec_same_numbers(document):
    again = conditions_study("ericc_like", quick=True, conditions=GRID[0][:1],
                             estimators=GRID[1][:2], budget=TINY, workers=1)
    a = document["conditions"]["nominal"]["estimators"]["TDE2-SMC"]["test"]["iae"]
    b = again["conditions"]["nominal"]["estimators"]["TDE2-SMC"]["test"]["iae"]
    assert a == b


def test_relative_table_is_paired_over_seeds(document):
    table = relative_table(document)
    cells = document["conditions"]["nominal"]["estimators"]
    a = np.array([sum(v) for v in cells["TDE2-SMC"]["test"]["iae"]])
    b = np.array([sum(v) for v in cells[BASELINE]["test"]["iae"]])
    assert table["nominal"]["TDE2-SMC"][0] == pytest.approx(float(np.exp(np.mean(np.log(a / b)))))
    assert table["nominal"][BASELINE] == (1.0, 1.0, 1.0)


def scaled(document, condition, name, factor):
    doc = copy.deepcopy(document)
    cell = doc["conditions"][condition]["estimators"][name]["test"]
    cell["iae"] = [[factor * v for v in seed] for seed in cell["iae"]]
    return doc


def test_verdict_sentences_follow_the_numbers(document):
    sentences = verdict_sentences(document)
    assert 1 <= len(sentences) <= 3
    # the network made 100 times better under one condition: the first sentence says it wins
    best_fixed = network_against_fixed(document)["actuator_delay"][1]
    fixed = np.array([sum(v) for v in document["conditions"]["actuator_delay"]["estimators"][
        best_fixed]["test"]["iae"]])
    net = np.array([sum(v) for v in document["conditions"]["actuator_delay"]["estimators"][
        "EMRAN (online)"]["test"]["iae"]])
    won = scaled(document, "actuator_delay", "EMRAN (online)",
                 0.01 * float(np.min(fixed / net)))
    first = verdict_sentences(won)[0]
    assert "a network beats the best fixed estimator" in first
    assert "actuator_delay (EMRAN (online), 0.01 x" in first
    assert verdict_sentences(won)[2].startswith("Where a network wins")
    # and made 100 times worse everywhere: a fixed estimate does as well, said first
    lost = scaled(scaled(document, "actuator_delay", "EMRAN (online)", 100.0), "nominal",
                  "EMRAN (online)", 100.0)
    assert verdict_sentences(lost)[0].startswith("A fixed estimate does as well as the online "
                                                 "networks under every condition")
    assert "worse in 2" in verdict_sentences(lost)[0]


def test_a_beaten_tde_is_named_with_its_ratio(document):
    doc = scaled(document, "nominal", "TDE2-SMC", 1e-3)
    ratio = relative_table(doc)["nominal"]["TDE2-SMC"][0]
    assert (f"most under nominal by TDE2-SMC ({ratio:.2f} x its IAE"
            in verdict_sentences(doc)[1])


def with_copy(document, name, factors):
    """``document`` with ``name``: EMRAN (online)'s cells, the test IAE times factors[c]."""
    doc = copy.deepcopy(document)
    for c, entry in doc["conditions"].items():
        cell = copy.deepcopy(entry["estimators"]["EMRAN (online)"])
        cell["test"]["iae"] = [[factors[c] * v for v in seed] for seed in cell["test"]["iae"]]
        entry["estimators"][name] = cell
    doc["settings"]["estimators"][name] = {**doc["settings"]["estimators"]["EMRAN (online)"],
                                           "title": "a copy"}
    return doc


def test_the_preset_sentence_reports_worse_first_and_what_it_changes(document):
    pair = ("copy", "EMRAN (online)")
    assert preset_sentence(document, pair) is None  # the study did not run it
    worse = with_copy(document, "copy", {"nominal": 2.0, "actuator_delay": 0.5})
    text = preset_sentence(worse, pair)
    assert text.startswith("copy is a copy. Against EMRAN (online)")
    assert ("worse beyond the 95 % interval in 1 of 2 conditions (nominal 2.00x), better in 1 "
            "(actuator_delay 0.50x)") in text
    both = preset_sentence(with_copy(document, "copy", {"nominal": 3.0, "actuator_delay": 2.0}),
                           pair)
    assert "in 2 of 2 conditions (nominal 3.00x, actuator_delay 2.00x), better in 0." in both
    assert both.endswith("It is the best network in 0; without it, the best network against the "
                         "best fixed estimator (better, tied or worse beyond the interval) is as "
                         "it is in every condition.")
    # a million times better under one condition: the best network there, which beats the
    # fixed estimators only with it (the tiny study's networks do not, or by less)
    doc = with_copy(document, "copy", {"nominal": 1.0, "actuator_delay": 1e-6})
    before = network_against_fixed(document)["actuator_delay"][2]
    wins = preset_sentence(doc, pair)
    assert "It is the best network in 1;" in wins
    assert wins.endswith("as it is in every condition." if before[2] < 1.0
                         else "otherwise in 1: actuator_delay.")


def test_report_opens_with_the_verdict(document, tmp_path):
    write_outputs(document, tmp_path)
    text = (tmp_path / "report.md").read_text()
    lines = [line for line in text.splitlines() if line]
    sentences = verdict_sentences(document)
    assert lines[0].startswith("# emran conditions: ericc_like")
    assert lines[1:1 + len(sentences)] == sentences
    assert lines[1 + len(sentences)].startswith("![Figure 1.")
    assert text.index("## Per condition") < text.index("## Why, measured") < text.index(
        "## Settings")
    assert (tmp_path / "fig_conditions.png").stat().st_size > 1000
    html = (tmp_path / "report.html").read_text()
    assert "fig_conditions.png" in html and "<table>" in html
    saved = json.loads((tmp_path / "conditions.json").read_text())
    assert saved["study_sha256"] == document["study_sha256"]


def test_unknown_names_are_refused():
    with pytest.raises(ValueError, match="conditions"):
        conditions_study("ericc_like", conditions=["nope"], budget=TINY, workers=1)
    with pytest.raises(ValueError, match="estimators"):
        conditions_study("ericc_like", conditions=["nominal"], estimators=["nope"],
                         budget=TINY, workers=1)


def test_the_hashed_settings_follow_each_networks_preset_and_build_it(monkeypatch):
    """A preset that changes changes the study's settings (so a committed study run on the
    old one fails tests/test_committed_artefacts.py); the estimator built is that preset's."""
    from dataclasses import replace

    from emran import EMRANConfig
    from emran.experiments.conditions import BUDGETS, study_settings

    def settings():
        return study_settings("ericc_like", BUDGETS["full"], ["nominal"],
                              ["TDE-SMC", "EMRAN (trajectory)"], 0)

    before = settings()
    recorded = before["estimators"]["EMRAN (trajectory)"]["network"]
    assert (recorded["tail_degree"], recorded["joint_output_weights"]) == (2, True)
    assert recorded == json.loads(EMRANConfig.trajectory().to_json())  # the preset as shipped
    assert before["estimators"]["TDE-SMC"]["network"] is None
    kind = study.ESTIMATORS["EMRAN (trajectory)"]
    changed = replace(kind, network=lambda: EMRANConfig.trajectory(tail_degree=1))
    monkeypatch.setitem(study.ESTIMATORS, "EMRAN (trajectory)", changed)
    assert settings()["estimators"]["EMRAN (trajectory)"]["network"]["tail_degree"] == 1
    monkeypatch.setitem(study.ESTIMATORS, "EMRAN (online)",
                        replace(study.ESTIMATORS["EMRAN (online)"],
                                network=lambda: EMRANConfig.online(max_neurons=7)))
    s = study.setting("ericc_like")
    built = study.make_estimator("EMRAN (online)", {}, s, None, 0.005, 0)
    assert built.config == EMRANConfig.online(max_neurons=7)


def test_unavailable_peer_is_a_row_not_an_error(monkeypatch):
    kind = study.EstimatorKind("X", "a missing peer", True, library="no_such_module_here")
    monkeypatch.setitem(study.ESTIMATORS, "X", kind)
    cell = study.run_cell("ericc_like", "nominal", "X", TINY, None)
    assert cell == {"available": False, "reason": "no_such_module_here is not installed"}


def test_cli(monkeypatch, tmp_path, capsys):
    from emran.cli import main

    monkeypatch.setitem(study.BUDGETS, "quick", TINY)
    monkeypatch.setattr(study, "grid", lambda robot: (("nominal",), ("TDE-SMC", "TDE2-SMC")))
    out = tmp_path / "out"
    assert main(["conditions", "--quick", "--workers", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr()
    assert printed.err.startswith("emran conditions: 2 estimators x 1 conditions on ericc_like "
                                  "(--quick)")
    assert {"conditions.json", "report.md", "report.html", "fig_conditions.png"} <= {
        p.name for p in out.iterdir()}
    document = json.loads((out / "conditions.json").read_text())
    assert printed.out.splitlines()[0] == verdict_sentences(document)[0]


def test_cli_help_says_what_quick_is(capsys):
    from emran.cli import main

    with pytest.raises(SystemExit):
        main(["conditions", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "under 10 minutes on 2 cores" in text and "2 test seeds" in text


def test_the_readme_section_is_the_verdict_and_one_row_per_condition(document):
    from emran.experiments.conditions import (
        FIGURE,
        README_END,
        README_START,
        condition_order,
        readme_section,
    )

    text = readme_section(document, "out/conditions.json")
    assert text.startswith(README_START) and text.endswith(README_END)
    for sentence in verdict_sentences(document):
        assert sentence in text
    assert f"(out/{FIGURE[0]})" in text
    rows = [line for line in text.splitlines() if line.startswith("| ")][1:]
    assert [row.split(" | ")[0][2:] for row in rows] == condition_order(document)


def test_another_robots_section_has_its_own_markers_and_no_figure(document):
    """Each robot's study is a README section of its own; the figure is the 2-link arm's."""
    from emran.experiments.conditions import FIGURE, README_START, readme_markers, readme_section

    other = {**document, "robot": "puma560"}
    start, end = readme_markers("puma560")
    text = readme_section(other, "docs/results/conditions-puma560/conditions.json")
    assert text.startswith(start) and text.endswith(end) and start != README_START
    assert "robot puma560" in text and FIGURE[0] not in text
    assert readme_markers(document["robot"])[0] == README_START


def test_a_condition_without_a_reference_is_reported_and_the_study_goes_on(monkeypatch,
                                                                            tmp_path):
    """Where the objective's reference TDE-SMC fails (the Panda under a one-sample delay),
    that condition's cells say why, the others run, and the report is written."""
    real = study.tune_one

    def tune_one(robot, cond, name, *args, **kwargs):
        if cond.name == "actuator_delay":
            raise study.NoReference("actuator_delay: the reference TDE-SMC fails")
        return real(robot, cond, name, *args, **kwargs)

    monkeypatch.setattr(study, "tune_one", tune_one)
    doc = conditions_study("ericc_like", quick=True, conditions=GRID[0],
                           estimators=GRID[1][:2], budget=TINY, workers=1)
    failed = doc["conditions"]["actuator_delay"]["estimators"]
    assert not failed[BASELINE]["available"] and "reference TDE-SMC fails" in \
        failed[BASELINE]["reason"]
    assert failed["TDE2-SMC"] == {"available": False, "reason": "TDE-SMC did not run under "
                                  "actuator_delay: actuator_delay: the reference TDE-SMC fails"}
    assert doc["conditions"]["nominal"]["estimators"]["TDE2-SMC"]["available"]
    assert relative_table(doc)["actuator_delay"] == {BASELINE: None, "TDE2-SMC": None}
    assert verdict_sentences(doc)
    write_outputs(doc, tmp_path)
    assert (tmp_path / "report.html").is_file()
