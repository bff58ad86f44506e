"""Findings and report are computed from the results: alter the results and they follow."""

import copy
import json
import re
from pathlib import Path

import pytest

from emran.cli import main
from emran.experiments.findings import NEURON_TARGET, findings
from emran.experiments.report import markdown_report, rebuild
from emran.metrics import paired_comparison

COMMITTED = Path(__file__).resolve().parents[2] / "docs" / "results" / "results.json"


@pytest.fixture(scope="module")
def results():
    return json.loads(COMMITTED.read_text())


def by_id(results):
    return {f["id"]: f for f in findings(results)}


def set_means(block, values, scenarios=("no_payload", "payload")):
    """Each cell's mean set to its value, and its per-seed figures (if the results hold them)
    all to that value, so the paired comparison sees the means' order without noise."""
    cells = [(sc, j) for sc in scenarios for j in ("q2", "q3")]
    for (sc, j), v in zip(cells, values, strict=True):
        block[sc][j]["mean"] = v
        if "values" in block[sc][j]:
            block[sc][j]["values"] = [v] * len(block[sc][j]["values"])


def set_seeds(block, cells):
    """Each cell's per-seed figures (and their mean) set, cells ordered as set_means'."""
    keys = [(sc, j) for sc in ("no_payload", "payload", "disturbance") for j in ("q2", "q3")]
    for (sc, j), seeds in zip(keys[:len(cells)], cells, strict=True):
        block[sc][j].update(mean=sum(seeds) / len(seeds), values=list(seeds))


def test_every_finding_is_data_with_its_figures(results):
    found = findings(results)
    assert len({f["id"] for f in found}) == len(found)
    for f in found:
        assert set(f) == {"id", "claim", "holds", "values", "expectation"}
        assert f["holds"] in (True, False, None) and f["claim"].endswith(".")
        assert (f["holds"] is None) == (f["expectation"] is None)
        json.dumps(f["values"])
    holds = [f["holds"] for f in found]
    assert holds == sorted(holds, key={False: 0, True: 1, None: 2}.get)  # unfavourable first


def test_swapping_two_controllers_flips_the_comparison(results):
    altered = copy.deepcopy(results)
    base = altered["baselines"]
    base["TDE-SMC"], base["TDE+NN-SMC"] = base["TDE+NN-SMC"], base["TDE-SMC"]
    before, after = by_id(results)["tde_nn_vs_tde"], by_id(altered)["tde_nn_vs_tde"]
    won_before = set(before["values"]["TDE+NN-SMC wins"])
    won_after = set(after["values"]["TDE+NN-SMC wins"])
    cells = before["values"]["cells"]
    # the cells TDE-SMC won before, by the paired rule on the per-seed figures
    keys = [(sc, j) for sc in ("no_payload", "payload", "disturbance") for j in ("q2", "q3")]
    lost_before = {cell for cell, (sc, j) in zip(cells, keys, strict=True)
                   if paired_comparison(base["TDE-SMC"][sc][j]["values"],
                                        base["TDE+NN-SMC"][sc][j]["values"]).verdict > 0}
    assert won_after == lost_before and not won_after & won_before
    assert after["holds"] == (won_after == set(cells))


def test_the_winner_is_named_with_its_margin():
    results = json.loads(COMMITTED.read_text())
    set_means(results["table3"]["NN-SMC"], [1.0, 1.0, 1.0, 1.0])
    set_means(results["baselines"]["NN-SMC (cold start)"], [2.0, 2.0, 1.5, 1.5])
    warm = by_id(results)["warm_start"]
    assert warm["holds"] is True
    assert warm["claim"].startswith("NN-SMC (trained) beats NN-SMC (cold start) in every cell, "
                                    "with 33-50 % lower IAE")
    set_means(results["baselines"]["NN-SMC (cold start)"], [0.5, 0.25, 2.0, 2.0])
    warm = by_id(results)["warm_start"]
    assert warm["holds"] is False
    assert "NN-SMC (cold start) beats NN-SMC (trained) in 2 of 4 cells (no payload q2, " \
           "no payload q3; 2-4 times lower IAE)" in warm["claim"]


def test_paper_order_flips_when_the_smc_beats_the_nn_smc(results):
    altered = copy.deepcopy(results)
    t3 = altered["iae_measured"]["table3"]
    t3["NN-SMC"], t3["SMC"] = t3["SMC"], t3["NN-SMC"]
    assert by_id(results)["table3_order"]["holds"] is True
    order = by_id(altered)["table3_order"]
    assert order["holds"] is False
    assert order["claim"].startswith("Table III (IAE on the measured positions, as the paper "
                                     "measured it): SMC beats NN-SMC in every cell")


def test_a_missed_target_is_said_missed(results):
    altered = copy.deepcopy(results)
    altered["network"]["max_neurons"] = NEURON_TARGET + 1
    size = by_id(altered)["network_size"]
    assert size["holds"] is False and "missed" in size["claim"]
    assert f"at most {NEURON_TARGET + 1} neurons" in size["claim"]
    altered["network"]["max_neurons"] = NEURON_TARGET
    assert by_id(altered)["network_size"]["holds"] is True


def test_sector_minimum_leaves_out_table_two_runs(results):
    """The issue's wrong minimum: Table II's rho_s runs are not the computed sector's."""
    altered = copy.deepcopy(results)
    inside = altered["sector"]["fraction_inside"]
    for key in inside:
        inside[key] = 0.0 if key.startswith("NN-SMC, Table II rho_s") else 1.0
    inside["TDE-SMC/payload"] = 0.95
    sector = by_id(altered)["sector_inside"]
    assert sector["holds"] is True and "at least 95 %" in sector["claim"]
    assert sector["values"]["lowest_run"] == "TDE-SMC/payload"
    inside["TDE-SMC/payload"] = 0.5
    assert by_id(altered)["sector_inside"]["holds"] is False


def test_payload_growth_and_table5_follow_the_ratios(results):
    altered = copy.deepcopy(results)
    altered["payload_growth"]["ours"] = [p + 0.01 for p in altered["payload_growth"]["paper"]]
    assert by_id(altered)["payload_growth"]["holds"] is False
    altered["payload_growth"]["ours"] = [0.0, 0.0]
    assert by_id(altered)["payload_growth"]["holds"] is True
    altered["table5_ratio"]["ours"] = [0.5, 0.5]
    t5 = by_id(altered)["table5"]
    assert t5["holds"] is True and "at least the paper's" in t5["claim"]


def test_the_aekf_sentence_quotes_the_configured_start(results):
    altered = copy.deepcopy(results)
    altered["network"]["config"]["measurement_noise0"] = 7.5e-4
    assert "R = 0.00075)" in by_id(altered)["table5"]["claim"]


def test_no_measured_figure_is_a_literal_in_the_source():
    """The figures the findings quote come from the results: none of the committed run's
    leading figures appears in findings.py or report.py."""
    results = json.loads(COMMITTED.read_text())
    source = "".join((Path(__file__).resolve().parents[2] / "src" / "emran" / "experiments" / f)
                     .read_text() for f in ("findings.py", "report.py"))
    figures = [results["table3"][c][sc][j]["mean"] for c in results["table3"]
               for sc in ("no_payload", "payload") for j in ("q2", "q3")]
    figures += [results["sector"]["g_min_per_scenario"]["payload"],
                results["smc_mechanism"]["predicted_deg"][0]]
    numbers = set(re.findall(r"(?<![\w.])\d+\.\d+(?![\w.])", source))
    for v in figures:
        assert f"{v:.2f}" not in numbers and f"{v:.3g}" not in numbers


def test_report_rebuilds_from_a_results_file(tmp_path, results):
    assert main(["report", str(COMMITTED), "--out", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_text()
    md = (tmp_path / "results.md").read_text()
    assert page.index("Summary") < page.index("Table III") < page.index("Settings")
    assert "<pre>" not in page  # the settings are a table, not a JSON dump
    for f in findings(results):
        assert f["claim"] in md
    rebuilt = json.loads((tmp_path / "results.json").read_text())
    assert rebuilt["findings"] == findings(results)
    assert md == markdown_report(rebuilt)


def test_report_of_a_foreign_file_fails_cleanly(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text(json.dumps({"version": 1}))
    assert main(["report", str(bad), "--out", str(tmp_path / "o")]) == 1
    assert "results_json" in capsys.readouterr().err
    with pytest.raises(ValueError, match="results_json"):
        rebuild(bad, tmp_path / "o")


def test_markdown_tables_have_their_header_width(results):
    md = markdown_report({**results, "findings": findings(results)})
    for block in re.split(r"\n\n", md):
        rows = [r for r in block.splitlines() if r.startswith("|")]
        if rows:
            widths = {len(re.split(r"(?<!\\)\|", r)) for r in rows}
            assert len(widths) == 1


def _estimate_cells(nn, tde):
    """Estimate-error cells of the NN-SMC and TDE-SMC runs: ``nn`` and ``tde`` per scenario."""
    cell = lambda v: {"q2": {"mean": v, "std": 0.0}, "q3": {"mean": v, "std": 0.0}}  # noqa: E731
    scenarios = ("no_payload", "payload", "disturbance")
    return {**{f"NN-SMC/{sc}": cell(v) for sc, v in zip(scenarios, nn, strict=True)},
            **{f"TDE-SMC/{sc}": cell(v) for sc, v in zip(scenarios, tde, strict=True)}}


def test_nn_smc_against_tde_says_where_it_is_worse_and_why():
    results = json.loads(COMMITTED.read_text())
    tde = results["baselines"]["TDE-SMC"]
    # no worse in the payload and disturbance cells, worse without payload
    set_means(results["table3"]["NN-SMC"],
              [tde["no_payload"]["q2"]["mean"] * 2, tde["no_payload"]["q3"]["mean"],
               tde["payload"]["q2"]["mean"], tde["payload"]["q3"]["mean"] / 2])
    for j in ("q2", "q3"):
        results["table5"]["AEKF-EMRAN SMC"][j]["mean"] = tde["disturbance"][j]["mean"]
        results["table5"]["AEKF-EMRAN SMC"][j].pop("values", None)
        tde["disturbance"][j].pop("values", None)
    results["estimate_mse"] = _estimate_cells([3e-5, 1e-5, 1e-5], [2e-5, 1e-5, 1e-5])
    results["estimate_bias"] = _estimate_cells([1e-4, 1e-4, 1e-4], [1e-4, 1e-4, 1e-4])
    finding = by_id(results)["nn_vs_tde"]
    assert finding["holds"] is False
    assert finding["values"]["NN-SMC worse"] == ["no payload q2"]
    assert "worse than TDE-SMC in 1 of 6 cells" in finding["claim"]
    assert "no payload q2: its estimate of n(k) is worse" in finding["claim"]
    # a smaller mean square but a larger steady bias is still a worse estimate
    results["estimate_mse"] = _estimate_cells([1e-5, 1e-5, 1e-5], [2e-5, 1e-5, 1e-5])
    results["estimate_bias"] = _estimate_cells([3e-4, 1e-4, 1e-4], [1e-4, 1e-4, 1e-4])
    assert "no payload q2: its estimate of n(k) is worse" in by_id(results)["nn_vs_tde"]["claim"]
    # the same loss with an estimate no worse than TDE's: the sector is named instead
    results["estimate_bias"] = _estimate_cells([1e-4, 1e-4, 1e-4], [1e-4, 1e-4, 1e-4])
    assert "no payload q2: its estimate is no worse" in by_id(results)["nn_vs_tde"]["claim"]
    # ties count as no worse
    set_means(results["table3"]["NN-SMC"], _means_of(tde))
    finding = by_id(results)["nn_vs_tde"]
    assert finding["holds"] is True and "no worse than TDE-SMC in every cell" in finding["claim"]


def _means_of(block):
    return [block[sc][j]["mean"] for sc in ("no_payload", "payload") for j in ("q2", "q3")]


def test_a_difference_within_the_seeds_uncertainty_is_a_tie():
    """Hand-made per-seed IAEs: TDE-SMC's seed luck (the same sensor noise for both) moves
    both controllers; a paired difference well inside its interval is a tie, a consistent one
    of the same mean size is not."""
    results = json.loads(COMMITTED.read_text())
    luck = [0.0, 0.05, -0.04, 0.02, -0.03]
    tde = [[1.0 + x for x in luck]] * 6
    noisy = [0.004, -0.006, 0.005, -0.002, 0.003]  # mean 0.0008, std 0.0046
    nn = [[a + d for a, d in zip(cell, noisy, strict=True)] for cell in tde]
    set_seeds(results["baselines"]["TDE-SMC"], tde)
    set_seeds(results["table3"]["NN-SMC"], nn[:4])
    for j, cell in zip(("q2", "q3"), nn[4:], strict=True):
        results["table5"]["AEKF-EMRAN SMC"][j].update(mean=sum(cell) / 5, values=cell)
    finding = by_id(results)["nn_vs_tde"]
    assert finding["holds"] is True
    assert "6 of 6 cells tie" in finding["claim"] or "tie in every cell" in finding["claim"]
    # the same small mean difference on every seed is beyond the seeds' uncertainty
    worse = [[a + 0.0008 for a in cell] for cell in tde]
    set_seeds(results["table3"]["NN-SMC"], worse[:4])
    finding = by_id(results)["nn_vs_tde"]
    assert finding["holds"] is False
    assert finding["values"]["NN-SMC worse"] == ["no payload q2", "no payload q3",
                                                 "payload q2", "payload q3"]


def test_nn_vs_tde_says_how_often_the_estimate_was_the_time_delay_one(results):
    altered = copy.deepcopy(results)
    altered["delay_share"] = {"NN-SMC/no_payload": 0.9, "NN-SMC/payload": 0.5,
                              "NN-SMC/disturbance": 0.25, "TDE-SMC/no_payload": 1.0}
    claim = by_id(altered)["nn_vs_tde"]["claim"]
    assert "time-delay one (its network not used) in 90, 50, 25 % of the samples" in claim
    altered["delay_share"] = {f"NN-SMC/{sc}": 0.0
                              for sc in ("no_payload", "payload", "disturbance")}
    assert "time-delay one" not in by_id(altered)["nn_vs_tde"]["claim"]


def test_a_loss_with_the_time_delay_estimate_throughout_is_the_surfaces():
    results = json.loads(COMMITTED.read_text())
    tde = results["baselines"]["TDE-SMC"]
    set_means(results["table3"]["NN-SMC"],
              [tde["no_payload"]["q2"]["mean"] * 2, *_means_of(tde)[1:]])
    for j in ("q2", "q3"):
        results["table5"]["AEKF-EMRAN SMC"][j].update(mean=tde["disturbance"][j]["mean"])
        results["table5"]["AEKF-EMRAN SMC"][j].pop("values", None)
        tde["disturbance"][j].pop("values", None)
    results["estimate_mse"] = _estimate_cells([3e-5, 1e-5, 1e-5], [2e-5, 1e-5, 1e-5])
    results["estimate_bias"] = _estimate_cells([1e-4, 1e-4, 1e-4], [1e-4, 1e-4, 1e-4])
    results["delay_share"] = {f"NN-SMC/{sc}": 1.0
                              for sc in ("no_payload", "payload", "disturbance")}
    claim = by_id(results)["nn_vs_tde"]["claim"]
    assert "no payload q2: its estimate was the time-delay one at every sample" in claim
    assert "the loss is its surface's" in claim
    results["delay_share"]["NN-SMC/no_payload"] = 0.7
    assert "no payload q2: its estimate of n(k) is worse" in by_id(results)["nn_vs_tde"]["claim"]
