"""A committed result that no longer matches the shipped settings is a defect: every committed
artefact records the hash of the settings it ran with, and it must be the shipped one's."""

import json
import re
from pathlib import Path

import pytest

from emran.provenance import provenance, settings_hash
from emran.study.settings import shipped

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"


def _benchmarks():
    text = (ROOT / "BENCHMARKS.md").read_text()
    raw = re.search(r"## Raw figures\n\n```json\n(.*?)\n```", text, re.S)
    return json.loads(raw.group(1)).get("provenance") if raw else None


def _json(*parts):
    return lambda: json.loads(RESULTS.joinpath(*parts).read_text()).get("provenance")


ARTEFACTS = {
    "results": (_json("results.json"), "emran reproduce --out DIR, copy DIR/results.json to "
                "docs/results, then emran report docs/results/results.json --out docs/results "
                "--readme README.md"),
    "faults": (_json("faults", "faults.json"), "emran faults --out docs/results/faults --readme "
               "docs/guide.md"),
    "sweep": (_json("sweep-2link", "summary.json"), "emran sweep examples/sweep_2link.toml --out "
              "DIR, copy its sweep.json, summary.json and report.html to "
              "docs/results/sweep-2link, then emran sweep-report --readme docs/guide.md"),
    **{folder.name: (_json(folder.name, "conditions.json"),
                     "emran conditions " + ("" if folder.name == "conditions" else
                                            f"--robot {folder.name.split('-', 1)[1]} ")
                     + f"--out docs/results/{folder.name} --readme README.md")
       for folder in sorted(RESULTS.glob("conditions*"))},
    "benchmarks": (_benchmarks, "emran bench --out BENCHMARKS.md"),
}
"""Every committed artefact: how to read its provenance, and the command that regenerates it."""


@pytest.mark.parametrize("artefact", ARTEFACTS)
def test_a_committed_artefact_ran_with_the_shipped_settings(artefact):
    read, command = ARTEFACTS[artefact]
    made = read()
    assert made is not None, f"{artefact} records no provenance: regenerate it ({command})"
    assert made["settings_sha256"] == settings_hash(), (
        f"{artefact} ran with settings {made['settings_sha256'][:12]}, the shipped ones are "
        f"{settings_hash()[:12]}: regenerate it ({command})")
    assert made["emran"] and "commit" in made


def test_the_hash_follows_every_controller_setting():
    document = shipped()
    changed = json.loads(json.dumps(document))
    name = next(iter(changed["controllers"]))
    changed["controllers"][name]["settings"]["__probe__"] = 1
    assert settings_hash(changed) != settings_hash(document)
    assert settings_hash(json.loads(json.dumps(document))) == settings_hash(document)
    history = json.loads(json.dumps(document))
    history["elapsed_s"] = -1.0  # not a setting: the same settings, the same hash
    assert settings_hash(history) == settings_hash(document)


def test_provenance_records_the_version_and_the_settings():
    made = provenance()
    assert made["settings_sha256"] == settings_hash() and len(made["settings_sha256"]) == 64
    assert made["commit"] is None or re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", made["commit"])


@pytest.mark.parametrize("folder", sorted(p.name for p in RESULTS.glob("conditions*")))
def test_the_committed_conditions_study_is_the_shipped_study(folder):
    """Its settings (conditions, estimators, spaces, budget, seeds) are today's full study's."""
    import hashlib

    from emran.experiments.conditions import BUDGETS, study_settings

    document = json.loads((RESULTS / folder / "conditions.json").read_text())
    settings = document["settings"]
    now = study_settings(document["robot"], BUDGETS["full"], list(settings["conditions"]),
                         list(settings["estimators"]), settings["seed"])
    assert not document["quick"]
    assert json.loads(json.dumps(now)) == settings, f"regenerate: {ARTEFACTS[folder][1]}"
    assert hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest() \
        == document["study_sha256"]


@pytest.mark.parametrize("folder", sorted(p.name for p in RESULTS.glob("conditions*")))
def test_the_committed_conditions_report_is_what_its_document_gives(folder):
    """Every verdict, table and sentence of report.md comes from conditions.json by today's
    code (a sentence reworded without rewriting the report fails here). The settings section
    is left out: the run wrote it from tuples that its JSON file reads back as lists."""
    from emran.experiments.conditions import markdown

    document = json.loads((RESULTS / folder / "conditions.json").read_text())
    written = (RESULTS / folder / "report.md").read_text()
    assert markdown(document).split("## Settings")[0] == written.split("## Settings")[0], (
        f"rewrite it: emran.experiments.conditions.write_outputs of docs/results/{folder}/"
        "conditions.json")
