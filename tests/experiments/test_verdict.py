"""The answer first: the verdict's table and sentences are computed from the results, and move
when the results do."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from emran.experiments.verdict import (
    BASELINE,
    relative_table,
    verdict_figure,
    verdict_markdown,
    verdict_sentences,
)
from emran.metrics import ratio_interval

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def committed():
    return json.loads((ROOT / "docs" / "results" / "results.json").read_text())


def _scale(results, name, scenario, factor):
    """``results`` with ``name``'s tuned IAE in ``scenario`` multiplied by ``factor``."""
    out = copy.deepcopy(results)
    tuned = out["tuned"]
    block = next(tuned[b] for b in ("table3", "baselines") if name in tuned[b]
                 and scenario in tuned[b][name])
    for joint in ("q2", "q3"):
        cell = block[name][scenario][joint]
        cell["values"] = [v * factor for v in cell["values"]]
        cell["mean"] *= factor
    return out


def test_the_table_is_the_paired_ratio_of_summed_iae(committed):
    table = relative_table(committed["tuned"])
    tuned = committed["tuned"]
    mine = np.add(*(tuned["baselines"]["TDE+NN-SMC"]["payload"][j]["values"] for j in ("q2", "q3")))
    base = np.add(*(tuned["baselines"][BASELINE]["payload"][j]["values"] for j in ("q2", "q3")))
    assert table["TDE+NN-SMC"]["payload"] == ratio_interval(mine, base)
    assert BASELINE not in table
    worst = [max(r[0] for r in cells.values()) for cells in table.values()]
    assert worst == sorted(worst, reverse=True)  # the unfavourable first


def test_no_winner_says_the_fixed_estimate_does_as_well(committed):
    results = copy.deepcopy(committed)
    for block in ("table3", "baselines", "table5"):
        for name, cells in results["tuned"][block].items():
            if name == BASELINE:
                continue
            joints = [cells] if block == "table5" else list(cells.values())
            for by_joint in joints:
                for cell in by_joint.values():
                    cell["values"] = [v * 10.0 for v in cell["values"]]
    first = verdict_sentences(results)[0]
    assert first.startswith("Tuned with the same budget, no controller beats TDE-SMC")
    assert "the fixed estimate does as well as the network" in first


def test_the_sentences_follow_the_numbers(committed):
    first = verdict_sentences(committed)[0]
    assert "EKF-EMRAN SMC in the disturbance scenario" in first
    faster = _scale(committed, "Boundary-layer SMC", "no_payload", 0.1)
    changed = verdict_sentences(faster)[0]
    assert "Boundary-layer SMC in the no payload scenario" in changed
    assert "in 2 of 3 scenarios" in changed
    assert len(verdict_sentences(committed)) <= 3


def test_the_markdown_marks_one_best_per_scenario(committed):
    text = verdict_markdown(committed, "fig.png")
    rows = [line for line in text.splitlines() if line.startswith("| ")][1:]
    for column in range(1, 4):
        assert sum("**" in row.split(" | ")[column] for row in rows) == 1
    assert "![Figure 1." in text and "(fig.png)" in text


def test_the_figure_is_written(committed, tmp_path):
    path = verdict_figure(committed, tmp_path / "f.png")
    assert path.read_bytes()[:4] == b"\x89PNG"
