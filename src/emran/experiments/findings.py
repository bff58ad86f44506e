"""The reproduction's findings, as data computed from ``results``.

Each finding is ``{"id", "claim", "holds", "values", "expectation"}``: ``claim`` is a sentence
phrased from the numbers (a comparison names the side that won and by how much), ``expectation``
what it tests (a claim of the paper, or a target of the reproduction), ``holds`` whether that
held (None where the finding only reports), and ``values`` the figures it rests on. Nothing here
holds a measured figure: the paper's printed figures come from ``results["paper"]``, the targets
are the module constants, everything else from the runs. :func:`findings` lists the ones that do
not hold first.

Comparisons with the paper use the IAE on the measured positions (``results["iae_measured"]``,
what the ERICC arm's potentiometers gave, PAPER-NOTES 4); comparisons the paper does not make
use the true positions (``results["table3"]`` ...), stated in each claim.

A cell-by-cell comparison of two controllers is paired over the seeds where the results hold
each seed's figure (``"values"`` beside ``"mean"``): the same seed means the same sensor noise,
and a mean difference within its confidence interval is a tie
(:func:`emran.metrics.paired_comparison`). Results without the per-seed figures are compared
on the means as they are.
"""

from __future__ import annotations

import numpy as np

from emran.metrics import TIE_LEVEL, paired_comparison
from emran.study.names import (
    AEKF_EMRAN_SMC,
    EKF_EMRAN_SMC,
    NN_SMC,
    NN_SMC_COLD,
    PID,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
)

__all__ = ["findings"]

SCENARIOS = ("no_payload", "payload", "disturbance")
CELLS = ("no payload q2", "no payload q3", "payload q2", "payload q3")
ALL_CELLS = (*CELLS, "disturbance q2", "disturbance q3")
PAYLOAD_GROWTH_TARGET = 0.05
"""Stretch target: the NN-SMC's IAE grows by at most 5 % with the payload."""
NEURON_TARGET = 20
NN_OVER_SMC_TARGET = 0.5
"""Beyond the paper: IAE(NN-SMC) at most half the standard SMC's in every cell."""
SECTOR_TARGET = 0.9
"""With the computed sector the loop is inside it in at least 90 % of the samples after 2 s."""
MECHANISM_TOLERANCE = 0.1
"""The predicted steady error is within 10 % of the simulated one."""
TABLE2_NAMES = ("NN-SMC, Table II rho_s", "NN-SMC, Table II rho_s, u_n = 0 outside")


def _finding(id_, claim, holds, values, expectation=None) -> dict:
    return {"id": id_, "claim": claim, "holds": None if holds is None else bool(holds),
            "values": values, "expectation": expectation}


def _num(v) -> str:
    """A figure in three significant digits (no exponent for everyday magnitudes)."""
    v = float(v)
    if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
        return f"{v:.3g}"
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"


def _list(values, fmt=_num) -> str:
    return ", ".join(fmt(v) for v in values)


def _span(values, fmt=_num, sep="-") -> str:
    """"a-b" over ``values`` (one figure when they agree at the printed precision)."""
    lo, hi = fmt(min(values)), fmt(max(values))
    return lo if lo == hi else f"{lo}{sep}{hi}"


def _pct(v) -> str:
    return f"{100 * v:.0f}"


def _means(block, scenarios=("no_payload", "payload")) -> list[float]:
    return [block[sc][j]["mean"] for sc in scenarios for j in ("q2", "q3")]


def _seeds(block, scenarios=("no_payload", "payload")) -> list | None:
    """Each cell's per-seed figures (ordered as :func:`_means`), None where a cell lacks them."""
    cells = [block[sc][j].get("values") for sc in scenarios for j in ("q2", "q3")]
    return None if any(c is None for c in cells) else cells


def _verdicts(a, b, a_seeds=None, b_seeds=None) -> list[int]:
    """Per cell -1 (``a`` lower), 1 (``b`` lower) or 0 (a tie): paired over the seeds when
    both sides have them (module docstring), else the means' order (0 only where equal)."""
    if a_seeds is None or b_seeds is None:
        return [int(np.sign(x - y)) for x, y in zip(a, b, strict=True)]
    return [paired_comparison(x, y).verdict for x, y in zip(a_seeds, b_seeds, strict=True)]


def _margin(winner, loser) -> str:
    """How much lower the winner's figures are than the loser's: a factor when it is at least
    2 everywhere, a percentage otherwise."""
    factors = [b / a if a > 0 else np.inf for a, b in zip(winner, loser, strict=True)]
    if min(factors) >= 2:
        return f"{_span(factors)} times lower IAE"
    return f"{_span([1 - a / b for a, b in zip(winner, loser, strict=True)], _pct)} % lower IAE"


def _versus(name_a, a, name_b, b, labels, a_seeds=None, b_seeds=None) -> tuple[str, list[str]]:
    """The sentence of a cell-by-cell IAE comparison, and the cells ``name_a`` won (beyond
    the seeds' uncertainty when ``a_seeds`` and ``b_seeds`` give each cell's per-seed
    figures, :func:`_verdicts`)."""
    verdicts = _verdicts(a, b, a_seeds, b_seeds)
    a_wins = [i for i, v in enumerate(verdicts) if v < 0]
    b_wins = [i for i, v in enumerate(verdicts) if v > 0]

    def pick(values, idx):
        return [values[i] for i in idx]

    def cells(idx):
        return ", ".join(labels[i] for i in idx)

    n = len(labels)
    if len(a_wins) == n:
        text = f"{name_a} beats {name_b} in every cell, with {_margin(a, b)}"
    elif len(b_wins) == n:
        text = f"{name_b} beats {name_a} in every cell, with {_margin(b, a)}"
    else:
        parts = []
        for winner, loser, idx, w, l_ in ((name_a, name_b, a_wins, a, b),
                                          (name_b, name_a, b_wins, b, a)):
            if idx:
                parts.append(f"{winner} beats {loser} in {len(idx)} of {n} cells ({cells(idx)}; "
                             f"{_margin(pick(w, idx), pick(l_, idx))})")
        ties = [i for i, v in enumerate(verdicts) if v == 0]
        if ties:
            parts.append(f"{len(ties)} of {n} cells tie ({cells(ties)})")
        text = "; ".join(parts) if parts else f"{name_a} and {name_b} tie in every cell"
    if a_seeds is not None and b_seeds is not None:
        text += (f" (paired over {len(a_seeds[0])} seeds: a difference within its "
                 f"{_pct(TIE_LEVEL)} % interval is a tie)")
    return text, [labels[i] for i in a_wins]


def _comparison(id_, results, name_a, a, name_b, b, labels, expectation, measure,
                a_must_win=True, a_seeds=None, b_seeds=None):
    text, won = _versus(name_a, a, name_b, b, labels, a_seeds, b_seeds)
    holds = len(won) == len(labels) if a_must_win else None
    return _finding(id_, f"{text} ({measure}): IAE {name_a} {_list(a)} against {name_b} "
                    f"{_list(b)} deg*s.", holds,
                    {name_a: a, name_b: b, "cells": list(labels), f"{name_a} wins": won},
                    expectation)


def findings(results: dict) -> list[dict]:
    """Every finding of the reproduction (module docstring), the unfavourable first:
    those of the paper's settings (``results`` itself), then, ids prefixed ``tuned/``, those of
    the equal-budget table (``results["tuned"]``) that apply to it."""
    out = [f(results) for f in (
        _table3_order, _ratios_against_paper, _nn_over_smc_target, _smc_against_pid,
        _sweep_crossover, _tde_against_nn, _tde_nn_against_tde, _cold_start,
        _chattering, _payload_growth, _payload_gain, _table5, _network_size, _residual_mse,
        _whiteness, _table2_sector, _sector_inside, _smc_mechanism, _uncertainty_fraction,
        _measured_against_true)]
    if "tuned" in results:
        view = {**results["tuned"], "paper": results["paper"]}
        for f in (_table3_order, _ratios_against_paper, _nn_over_smc_target, _smc_against_pid,
                  _tde_against_nn, _tde_nn_against_tde, _cold_start, _chattering,
                  _payload_growth, _table5, _network_size, _sector_inside, _smc_mechanism):
            finding = f(view)
            out.append({**finding, "id": f"tuned/{finding['id']}",
                        "claim": f"Equal-budget tuning: {finding['claim']}"})
    order = {False: 0, True: 1, None: 2}
    return sorted(out, key=lambda f: order[f["holds"]])


MEASURED = "IAE on the measured positions, as the paper measured it"
TRUE = "IAE on the true positions"


def _table3_order(results):
    t3 = results["iae_measured"]["table3"]
    nn, smc, pid = (_means(t3[c]) for c in (NN_SMC, SMC, PID))
    nn_s, smc_s, pid_s = (_seeds(t3[c]) for c in (NN_SMC, SMC, PID))
    smc_text, smc_won = _versus(NN_SMC, nn, SMC, smc, CELLS, nn_s, smc_s)
    pid_text, pid_won = _versus(NN_SMC, nn, PID, pid, CELLS, nn_s, pid_s)
    holds = len(smc_won) == len(pid_won) == len(CELLS)
    return _finding("table3_order", f"Table III ({MEASURED}): {smc_text}; {pid_text}.", holds,
                    {NN_SMC: nn, SMC: smc, PID: pid, "cells": list(CELLS)},
                    "paper: the NN-SMC beats the standard SMC and the PID in every cell")


def _ratios_against_paper(results):
    r_smc, r_pid = results["ratios"]["NN-SMC / SMC"], results["ratios"]["PID / NN-SMC"]
    good = ([o <= p for o, p in zip(r_smc["ours"], r_smc["paper"], strict=True)]
            + [o >= p for o, p in zip(r_pid["ours"], r_pid["paper"], strict=True)])
    claim = (f"IAE(NN-SMC)/IAE(SMC) = {_list(r_smc['ours'])} (paper {_list(r_smc['paper'])}) "
             f"and IAE(PID)/IAE(NN-SMC) = {_list(r_pid['ours'])} (paper "
             f"{_list(r_pid['paper'])}), {MEASURED}: {sum(good)} of {len(good)} ratios are at "
             "least as good for the NN-SMC as the paper's.")
    return _finding("table3_ratios", claim, all(good),
                    {"NN-SMC / SMC": r_smc, "PID / NN-SMC": r_pid},
                    "the NN-SMC's advantage is at least the paper's in every cell")


def _nn_over_smc_target(results):
    ratios = results["ratios"]["NN-SMC / SMC"]["ours"]
    worst = max(ratios)
    met = worst <= NN_OVER_SMC_TARGET
    return _finding("nn_over_smc_target",
                    f"The largest IAE(NN-SMC)/IAE(SMC) over the Table III cells is {_num(worst)}: "
                    f"the target <= {NN_OVER_SMC_TARGET:g} is {'met' if met else 'missed'}.", met,
                    {"largest_ratio": worst, "target": NN_OVER_SMC_TARGET},
                    f"IAE(NN-SMC)/IAE(SMC) <= {NN_OVER_SMC_TARGET:g} in every cell")


def _smc_against_pid(results):
    t3 = results["iae_measured"]["table3"]
    finding = _comparison("smc_vs_pid", results, SMC, _means(t3[SMC]), PID,
                          _means(t3[PID]), CELLS,
                          "paper: the standard SMC beats Table IV's PID in every cell", MEASURED,
                          a_seeds=_seeds(t3[SMC]), b_seeds=_seeds(t3[PID]))
    return finding


def _sweep_crossover(results):
    sweep = results["sweeps"]["uncertainty"]
    values = np.asarray(sweep["values"])
    smc = np.asarray(sweep["iae"][SMC]).sum(axis=1)
    parts, data = [], {"scales": values.tolist(), SMC: smc.tolist()}
    for name in [n for n in sweep["iae"] if n.startswith(PID)]:
        pid = np.asarray(sweep["iae"][name]).sum(axis=1)
        data[name] = pid.tolist()
        better = values[smc < pid]
        if better.size == values.size:
            parts.append(f"the SMC beats the {name} at every model-error scale tried "
                         f"({_list(values, '{:g}'.format)})")
        elif better.size == 0:
            parts.append(f"the {name} beats the SMC at every model-error scale tried "
                         f"({_list(values, '{:g}'.format)})")
        else:
            parts.append(f"the SMC beats the {name} at the scales {_list(better, '{:g}'.format)} "
                         "and loses at the others")
    return _finding("model_error_sweep",
                    "Model-error sweep (no payload, summed IAE of both joints, first seed): "
                    + "; ".join(parts) + ".", None, data)


def _all_cells(results, name, table5_name=None):
    """(means, per-seed figures or None) of ``name`` over :data:`ALL_CELLS`: its Table III
    block and its Table V one (``table5_name``), or its baseline block of every scenario."""
    if table5_name is None:
        block = results["baselines"][name]
        return _means(block, SCENARIOS), _seeds(block, SCENARIOS)
    t3, t5 = results["table3"][name], results["table5"][table5_name]
    means = _means(t3) + [t5[j]["mean"] for j in ("q2", "q3")]
    seeds = _seeds(t3)
    extra = [t5[j].get("values") for j in ("q2", "q3")]
    return means, (None if seeds is None or None in extra else seeds + extra)


def _tde_against_nn(results):
    nn, nn_s = _all_cells(results, NN_SMC, AEKF_EMRAN_SMC)
    tde, tde_s = _all_cells(results, TDE_SMC)
    text, won = _versus(NN_SMC, nn, "TDE-SMC (n_hat = n(k-1))", tde, ALL_CELLS, nn_s, tde_s)
    worse = [i for i, v in enumerate(_verdicts(nn, tde, nn_s, tde_s)) if v > 0]
    verdict = ("no worse than TDE-SMC in every cell" if not worse else
               f"worse than TDE-SMC in {len(worse)} of {len(ALL_CELLS)} cells")
    why = _why_worse(results, NN_SMC, TDE_SMC, worse) + _delay_share(results, NN_SMC)
    return _finding("nn_vs_tde", f"The NN-SMC is {verdict}: {text} ({TRUE}): IAE NN-SMC "
                    f"{_list(nn)} against TDE-SMC {_list(tde)} deg*s{why}.", not worse,
                    {NN_SMC: nn, TDE_SMC: tde, "cells": list(ALL_CELLS), "NN-SMC wins": won,
                     "NN-SMC worse": [ALL_CELLS[i] for i in worse]},
                    "the paper's controller is no worse than the simplest estimate of n(k), "
                    "the last measured one, in any cell")


def _delay_share(results, name) -> str:
    """How often ``name``'s estimate was the time-delay one, n_hat(k) = n(k-1) (where its
    guarded network under the time-delay prior was not used, PAPER-NOTES 24, 25); "" where
    the results do not hold it or it never was."""
    share = results.get("delay_share", {})
    values = [share.get(f"{name}/{sc}") for sc in SCENARIOS]
    if None in values or not any(values):
        return ""
    return (f". Its estimate was the time-delay one (its network not used) in "
            f"{_list(values, _pct)} % of the samples after 2 s (no payload, payload, "
            "disturbance)")


def _why_worse(results, name, baseline, cells) -> str:
    """Why ``name`` lost the cells (indices of :data:`ALL_CELLS`), from the runs: inside the
    sector sigma(k+1) = T (n(k) - n_hat(k)) (34), so either its estimate of n(k) was worse (a
    larger mean square or a larger steady bias of n - n_hat, which the surface sums) or the
    loop was outside the sector more often."""
    mse, bias = results.get("estimate_mse"), results.get("estimate_bias")
    inside = results["sector"]["fraction_inside"]
    if not cells:
        return ""
    if mse is None or bias is None:
        return "; these results hold no estimate errors to say why"
    parts = []
    for i in cells:
        sc, j = SCENARIOS[i // 2], ("q2", "q3")[i % 2]
        m = [mse[f"{n}/{sc}"][j]["mean"] for n in (name, baseline)]
        b = [bias[f"{n}/{sc}"][j]["mean"] for n in (name, baseline)]
        figures = (f"mean square of n - n_hat {_num(m[0])} against {_num(m[1])} (rad/s)^2, "
                   f"bias {_num(b[0])} against {_num(b[1])} rad/s")
        if baseline == TDE_SMC and results.get("delay_share", {}).get(f"{name}/{sc}") == 1.0:
            # the same estimate rule as the baseline's at every sample: what differs is the
            # surface each was tuned with, and the loop it makes
            parts.append(f"{ALL_CELLS[i]}: its estimate was the time-delay one at every "
                         f"sample after 2 s, as TDE-SMC's, so the loss is its surface's "
                         f"(its own Lambda, alpha, theta; {figures} in the loop each makes)")
        elif m[0] > m[1] or b[0] > b[1]:
            parts.append(f"{ALL_CELLS[i]}: its estimate of n(k) is worse ({figures})")
        else:
            ins = [inside[f"{n}/{sc}"] for n in (name, baseline)]
            parts.append(f"{ALL_CELLS[i]}: its estimate is no worse ({figures}) but the loop "
                         f"is inside the sector {_list(ins, _pct)} % of the time")
    return ". Where it loses (inside the sector the surface is T (n - n_hat), (34)): " + \
        "; ".join(parts)


def _tde_nn_against_tde(results):
    both, both_s = _all_cells(results, TDE_NN_SMC)
    tde, tde_s = _all_cells(results, TDE_SMC)
    return _comparison("tde_nn_vs_tde", results, TDE_NN_SMC, both, TDE_SMC, tde, ALL_CELLS,
                       "the network learning the time-delay estimate's residual improves on it",
                       TRUE, a_seeds=both_s, b_seeds=tde_s)


def _cold_start(results):
    trained = _means(results["table3"][NN_SMC])
    cold = _means(results["baselines"][NN_SMC_COLD])
    seeds = (_seeds(results["table3"][NN_SMC]),
             _seeds(results["baselines"][NN_SMC_COLD]))
    text, won = _versus("NN-SMC (trained)", trained, NN_SMC_COLD, cold, CELLS, *seeds)
    no_worse = all(v <= 0 for v in _verdicts(trained, cold, *seeds))
    return _finding("warm_start", f"{text} ({TRUE}): IAE trained {_list(trained)} against cold "
                    f"start {_list(cold)} deg*s.", no_worse,
                    {"trained": trained, "cold_start": cold, "cells": list(CELLS)},
                    "the trained NN-SMC is no worse than the cold-started one in any Table III "
                    "cell")


def _chattering(results):
    tv = results["control_total_variation"]
    names = [key[:-len("/no_payload")] for key in tv if key.endswith("/no_payload")]
    values = {name: [tv[f"{name}/no_payload"][j]["mean"] for j in ("q2", "q3")]
              for name in names}
    order = sorted(names, key=lambda n: sum(values[n]))
    return _finding("chattering",
                    "Control total variation (V over the no-payload test run, q2/q3), smoothest "
                    "first: " + "; ".join(f"{n} {_list(values[n])}" for n in order) + ".",
                    None, values)


def _payload_growth(results):
    growth = results["payload_growth"]["ours"]
    paper = results["payload_growth"]["paper"]
    met = all(g <= p for g, p in zip(growth, paper, strict=True))
    stretch = all(g <= PAYLOAD_GROWTH_TARGET for g in growth)
    return _finding("payload_growth",
                    f"With the 2 kg payload the NN-SMC's IAE ({MEASURED}) grows by "
                    f"{_list(growth, _pct)} % (paper {_list(paper, _pct)} %): "
                    f"{'no more' if met else 'more'} than the paper's; the stretch target of "
                    f"{_pct(PAYLOAD_GROWTH_TARGET)} % is {'met' if stretch else 'missed'}.",
                    met, {"ours": growth, "paper": paper, "stretch": PAYLOAD_GROWTH_TARGET,
                          "stretch_met": stretch},
                    "the NN-SMC's IAE grows with the payload no more than in the paper")


def _payload_gain(results):
    g = results["sector"]["g_min_per_scenario"]
    less = _pct(1 - g["payload"] / g["no_payload"])
    return _finding("payload_gain",
                    f"The payload lowers the smallest input gain g_min from "
                    f"{_num(g['no_payload'])} to {_num(g['payload'])} (rad/s^2)/V ({less} % less) "
                    "and makes n(k) depend on u(k), which chi of (33) sees only through "
                    "u_n(k-1).", None, {"g_min": g})


def _table5(results):
    t5 = results["table5_ratio"]
    net = results["network"]
    aekf, ekf = net["aekf_noise_disturbance"], net["ekf_noise_disturbance"]
    cfg, ekf_cfg = net["config"], net["ekf_config"]
    held = all(o <= p for o, p in zip(t5["ours"], t5["paper"], strict=True))
    a5, e5 = results["table5"][AEKF_EMRAN_SMC], results["table5"][EKF_EMRAN_SMC]
    a, e = ([blk[j]["mean"] for j in ("q2", "q3")] for blk in (a5, e5))
    a_s, e_s = ([blk[j].get("values") for j in ("q2", "q3")] for blk in (a5, e5))
    paired = (None, None) if None in a_s + e_s else (a_s, e_s)
    text, _ = _versus(AEKF_EMRAN_SMC, a, EKF_EMRAN_SMC, e, ("q2", "q3"), *paired)
    claim = (f"Table V: {text} ({TRUE}); IAE(AEKF)/IAE(EKF) = {_list(t5['ours'])} ({MEASURED}; "
             f"paper {_list(t5['paper'])}), so the AEKF's advantage is "
             f"{'at least' if held else 'less than'} the paper's. At the end of the disturbance "
             f"run the AEKF's estimates are q = {_num(aekf['process'])} and R = "
             f"{_list(aekf['measurement'])} (it starts at q = {_num(cfg['process_noise0'])} with a "
             f"floor of {_num(cfg['process_noise_floor'])}, and R = "
             f"{_num(cfg['measurement_noise0'])}); the EKF keeps q = "
             f"{_num(ekf_cfg['process_noise0'])} and R = {_num(ekf_cfg['measurement_noise0'])}.")
    return _finding("table5", claim, held,
                    {"ratio": t5, "aekf_end": aekf, "ekf_end": ekf,
                     "aekf_start": {k: cfg[k] for k in ("process_noise0", "process_noise_floor",
                                                        "measurement_noise0")},
                     "ekf_start": {k: ekf_cfg[k] for k in ("process_noise0",
                                                           "measurement_noise0")}},
                    "paper: the AEKF-EMRAN beats the EKF-EMRAN under the disturbance by at least "
                    "the paper's margin")


def _network_size(results):
    net = results["network"]
    paper = results["paper"]["network"]["max_neurons"]
    met = net["max_neurons"] <= NEURON_TARGET
    return _finding("network_size",
                    f"The network holds at most {net['max_neurons']} neurons over the test runs "
                    f"(paper about {paper}; target <= {NEURON_TARGET}: "
                    f"{'met' if met else 'missed'}), {net['final_neurons']} at the end of the "
                    "first no-payload run.", met,
                    {"max_neurons": net["max_neurons"], "final_neurons": net["final_neurons"],
                     "target": NEURON_TARGET, "paper": paper},
                    f"at most {NEURON_TARGET} neurons")


def _residual_mse(results):
    ours = results["network"]["residual_mse"]
    paper = results["paper"]["network"]["residual_mse"]
    ratio = [o / p for o, p in zip(ours, paper, strict=True)]
    return _finding("residual_mse",
                    f"Residual MSE of the network's estimate of n(k), no payload: {_list(ours)} "
                    f"(rad/s)^2, {_list(ratio)} times the paper's {_list(paper)}.", None,
                    {"ours": ours, "paper": paper})


def _whiteness(results):
    white = results["network"]["whiteness"]
    passed = all(white["passed"])
    return _finding("whiteness",
                    f"Whiteness test (38)-(39), S = {white['lags']}, level {white['level']}: "
                    f"statistic {_list(white['statistic'])} against {_num(white['threshold'])}: "
                    f"{'passed' if passed else 'failed'}. n(k) of (25) differences two tachometer "
                    "readings, so its noise is a moving average with lag-1 correlation -1/2 that "
                    "no estimator of n(k) from chi(k) removes.", passed, white,
                    "the residuals pass the whiteness test, as in the paper")


def _table2_sector(results):
    ours, ours_s = _all_cells(results, NN_SMC, AEKF_EMRAN_SMC)
    fixed, fixed_s = _all_cells(results, TABLE2_NAMES[0])
    zero = _means(results["baselines"][TABLE2_NAMES[1]], SCENARIOS)
    share = [results["sector"]["fraction_inside"][f"{TABLE2_NAMES[0]}/{sc}"] for sc in SCENARIOS]
    text, won = _versus("the computed sector", ours, "Table II's", fixed, ALL_CELLS, ours_s,
                        fixed_s)
    rho = results["sector"]["paper_rho_s"]
    return _finding("table2_sector",
                    f"The NN-SMC with Table II's sector (rho_s = {_num(rho)} V) is inside it in "
                    f"{_list(share, _pct)} % of the samples after 2 s (no payload, payload, "
                    f"disturbance) and reaches IAE {_list(fixed)} deg*s with the paper's reaching "
                    f"term, {_list(zero)} with u_n = 0 outside (PAPER-NOTES 2); {text} "
                    f"({TRUE}).", len(won) == len(ALL_CELLS),
                    {"computed": ours, "table2": fixed, "table2_zero_outside": zero,
                     "inside_table2": share},
                    "the sector computed from our arm serves the NN-SMC better than Table II's")


def _sector_inside(results):
    inside = results["sector"]["fraction_inside"]
    computed = {k: v for k, v in inside.items() if not k.startswith(TABLE2_NAMES[0])}
    worst = min(computed, key=computed.get)
    rho = results["sector"]["rho_s_per_scenario"]
    met = computed[worst] >= SECTOR_TARGET
    return _finding("sector_inside",
                    f"With the sector computed from our arm (rho_s = "
                    f"{_list([rho[sc] for sc in SCENARIOS])} V for no payload, payload, "
                    f"disturbance) every sliding-mode run is inside it in at least "
                    f"{_pct(computed[worst])} % of the samples after 2 s (lowest: {worst}); "
                    f"target {_pct(SECTOR_TARGET)} %: {'met' if met else 'missed'}.", met,
                    {"lowest": computed[worst], "lowest_run": worst, "target": SECTOR_TARGET},
                    f"inside the computed sector in at least {_pct(SECTOR_TARGET)} % of the "
                    "samples after 2 s, in every run")


def _smc_mechanism(results):
    m = results["smc_mechanism"]
    pred, sim = m["predicted_deg"], m["simulated_deg"]
    close = all(abs(p - s) <= MECHANISM_TOLERANCE * abs(s) for p, s in zip(pred, sim, strict=True))
    t0, t1 = m["window_s"]
    return _finding("smc_mechanism",
                    "The standard SMC's error with the payload is the law's own: with n_hat = 0, "
                    "s(k+1) = alpha s(k) + T n(k), so a constant n leaves the steady error "
                    "T n / ((1 - alpha)(1 - lambda)) = "
                    f"{_list(m['gain_s'])} s x n. From the measured mean n(k) = "
                    f"{_list(m['n_mean'])} rad/s on the rest at {t0:g}-{t1:g} s it predicts "
                    f"{_list(pred)} deg; the simulation gives {_list(sim)} deg. Driven by the "
                    "measured n(k) over the whole run, the recursion gives IAE "
                    f"{_list(m['recursion_iae'])} against the "
                    f"simulated {_list(m['simulated_iae'])} deg*s.", close, m,
                    f"the prediction is within {_pct(MECHANISM_TOLERANCE)} % of the simulated "
                    "steady error")


def _uncertainty_fraction(results):
    frac = results["sector"]["uncertainty_fraction"]
    paper = results["sector"]["paper_uncertainty_fraction"]
    return _finding("uncertainty_fraction",
                    "The bounded uncertainty (32), rho_f + rho_g sqrt(n) U_M = rho_s g_min, is "
                    f"{_list([frac[sc] for sc in SCENARIOS], '{:.1%}'.format)} of the authority "
                    "g_min U_M on our arm (no payload, payload, disturbance); Table II's rho_s "
                    f"implies {paper:.1%} for the ERICC arm, "
                    f"{_span([frac[sc] / paper for sc in SCENARIOS])} times less.", None,
                    {"ours": frac, "table2": paper})


def _measured_against_true(results):
    names = (NN_SMC, SMC, PID)
    true = {n: _means(results["table3"][n]) for n in names}
    meas = {n: _means(results["iae_measured"]["table3"][n]) for n in names}
    change = {n: [m / t - 1 for m, t in zip(meas[n], true[n], strict=True)] for n in names}
    return _finding("measured_iae",
                    "IAE on the measured positions against the true ones (Table III cells): "
                    + "; ".join(f"{n} {_span(change[n], _signed_pct, ' to ')} %" for n in names)
                    + ". The sensors' noise and quantisation add an error floor no controller "
                    "removes, which weighs most on the smallest errors.", None,
                    {"measured": meas, "true": true, "relative_change": change})


def _signed_pct(v) -> str:
    text = f"{100 * v:+.0f}"
    return "0" if text in ("+0", "-0") else text
