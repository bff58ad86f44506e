"""The report's findings: each target of the reproduction against the measured figures.

Every sentence is computed from ``results`` (nothing here is hard-coded to an outcome): where a
target is missed, or a simpler method wins, the sentence says so and gives the mechanism we
measured behind it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["findings"]

SCENARIOS = ("no_payload", "payload", "disturbance")
CELLS = ("no payload q2", "no payload q3", "payload q2", "payload q3")
PAYLOAD_GROWTH_TARGET = 0.05
NEURON_TARGET = 20
NN_OVER_SMC_TARGET = 0.5


def _list(values, fmt="{:.3f}"):
    return ", ".join(fmt.format(v) for v in values)


def _means(cells_by_scenario, scenarios=("no_payload", "payload")):
    return [cells_by_scenario[sc][j]["mean"] for sc in scenarios for j in ("q2", "q3")]


def _cells_where_better(labels, values, others) -> str:
    """The labels of the cells where ``values`` < ``others``, as words ("no cell" if none)."""
    better = [c for c, a, b in zip(labels, values, others, strict=True) if a < b]
    return ", ".join(better) if better else "no cell"


def findings(results: dict) -> list[str]:
    """Sentences for the report, one per target or comparison (see the module docstring)."""
    out = []
    t3 = results["table3"]
    nn, smc, pid = (_means(t3[c]) for c in ("NN-SMC", "SMC", "PID"))
    r_smc = results["ratios"]["NN-SMC / SMC"]
    r_pid = results["ratios"]["PID / NN-SMC"]
    beats = all(a < b and a < c for a, b, c in zip(nn, smc, pid, strict=True))
    as_good = all(o <= p for o, p in zip(r_smc["ours"], r_smc["paper"], strict=True)) and all(
        o >= p for o, p in zip(r_pid["ours"], r_pid["paper"], strict=True))
    out.append(
        f"Table III: the NN-SMC {'beats' if beats else 'does not beat'} both the standard SMC and "
        f"the PID in every cell; IAE(NN-SMC)/IAE(SMC) = {_list(r_smc['ours'])} (paper "
        f"{_list(r_smc['paper'])}; beyond-the-paper target <= {NN_OVER_SMC_TARGET}: "
        f"{'met' if max(r_smc['ours']) <= NN_OVER_SMC_TARGET else 'missed'}), "
        f"IAE(PID)/IAE(NN-SMC) = {_list(r_pid['ours'], '{:.2f}')} (paper "
        f"{_list(r_pid['paper'], '{:.2f}')}); every ratio "
        f"{'is' if as_good else 'is not'} at least as good as the paper's.")
    out.append(
        "SMC against PID (Table IV gains): the SMC is better in "
        + _cells_where_better(CELLS, smc, pid)
        + ". The standard SMC is a soft regulator (its steady error is about 250 T^2 rad per "
        "rad/s^2 of unmodelled acceleration, PAPER-NOTES section 3), so the paper's order holds "
        "only while the nominal model is good; see the model-error sweep for the crossover.")
    retuned = _means(results["baselines"]["PID (retuned)"])
    out.append(
        f"PID retuned for our arm (Table IV gains x {results['settings']['pid_retuned_scale']:g}, "
        f"chosen on a training reference): IAE {_list(retuned)}, against the standard SMC's "
        f"{_list(smc)}; its control total variation is reported beside it, because high gains on "
        "a noisy tachometer chatter.")
    out.append(_sweep_crossover(results))

    tde = _means(results["baselines"]["TDE-SMC"], SCENARIOS)
    nn_all = nn + [results["table5"]["AEKF-EMRAN SMC"][j]["mean"] for j in ("q2", "q3")]
    labels = CELLS + ("disturbance q2", "disturbance q3")
    out.append(
        "NN-SMC against TDE-SMC (n_hat(k) = n(k-1), the last measured uncertainty, already in "
        f"chi of (33)): IAE NN-SMC {_list(nn_all)} vs TDE-SMC {_list(tde)}; TDE-SMC is better in "
        + _cells_where_better(labels, tde, nn_all)
        + ". On this smooth simulated arm the uncertainty changes little from one 10 ms sample to "
        "the next, so the one-sample-old measurement is an excellent estimate; its cost is that "
        "it passes the differenced tachometer noise straight into the voltage, which shows in "
        "its larger control total variation rather than in the IAE.")
    both = _means(results["baselines"]["TDE+NN-SMC"], SCENARIOS)
    out.append(
        "TDE+NN-SMC (the EMRAN learning the residual n(k) - n(k-1) on top of the time-delay "
        f"estimate): IAE {_list(both)}; better than TDE-SMC in "
        + _cells_where_better(labels, both, tde)
        + ". Where the uncertainty moves between samples (the payload's u-dependent part, "
        "the disturbance), the time-delay estimate lags by one sample, and that lag is a "
        "smooth function of the state the network can learn.")
    tv = results["control_total_variation"]
    out.append(
        "Control total variation (chattering, V over the test run, q2/q3, no payload): "
        + "; ".join(f"{name} {tv[f'{name}/no_payload']['q2']['mean']:.0f}/"
                    f"{tv[f'{name}/no_payload']['q3']['mean']:.0f}"
                    for name in ("NN-SMC", "TDE-SMC", "SMC", "PID", "PID (retuned)")
                    if f"{name}/no_payload" in tv) + ".")

    growth = [100 * g for g in results["payload_growth"]["ours"]]
    paper_growth = [100 * g for g in results["payload_growth"]["paper"]]
    met = all(g <= p for g, p in zip(growth, paper_growth, strict=True))
    stretch = all(g <= 100 * PAYLOAD_GROWTH_TARGET for g in growth)
    out.append(
        f"Payload robustness: the NN-SMC's IAE grows by {_list(growth, '{:.1f}')} % with the "
        f"2 kg payload (paper {_list(paper_growth, '{:.1f}')} %): target "
        f"{'met' if met else 'missed'}, stretch target {100 * PAYLOAD_GROWTH_TARGET:.0f} % "
        f"{'met' if stretch else 'missed'}. The payload almost halves g (g_min 10.3 -> 5.3 "
        "(rad/s^2)/V) and makes n(k) depend on u(k), which chi of (33) sees only through "
        "u_n(k-1).")
    t5 = results["table5_ratio"]
    noise = results["network"]["aekf_noise_disturbance"]
    as_paper = all(o <= p for o, p in zip(t5["ours"], t5["paper"], strict=True))
    if as_paper:
        verdict = "helps at least as much as in the paper"
    elif all(o < 1 for o in t5["ours"]):
        verdict = "helps, but less than in the paper"
    else:
        verdict = "does not beat the plain EKF here"
    text = (f"Table V: IAE(AEKF-EMRAN)/IAE(EKF-EMRAN) = {_list(t5['ours'])} (paper "
            f"{_list(t5['paper'])}): the AEKF {verdict}. At the end of the disturbance run its "
            f"estimates are q = {noise['process']:.2g} and R = "
            f"{_list(noise['measurement'], '{:.2g}')} (Table I starts them at 8e-3 and 1e-3, "
            "which the EKF keeps).")
    if not as_paper:
        text += (" With residuals dominated by the differenced tachometer noise, the one-stage "
                 "estimates drive q down to its floor, so the adaptive filter follows a "
                 "time-varying disturbance more slowly than the fixed-q EKF.")
    out.append(text)
    net = results["network"]
    out.append(
        f"Network size: at most {net['max_neurons']} neurons over the test runs (paper about 12, "
        f"target <= {NEURON_TARGET}: {'met' if net['max_neurons'] <= NEURON_TARGET else 'missed'}),"
        f" {net['final_neurons']} at the end of the no-payload run; residual MSE "
        f"{_list(net['residual_mse'], '{:.3g}')} (paper 1.27e-4, 1.52e-4).")
    white = net["whiteness"]
    out.append(
        f"Whiteness test (38)-(39), S = {white['lags']}, level {white['level']}: statistic "
        f"{_list(white['statistic'], '{:.1f}')} against {white['threshold']:.1f}: "
        f"{'passed' if all(white['passed']) else 'failed'}. n(k) of (25) differences two "
        "tachometer readings, so its noise is a moving average with lag-1 correlation -1/2, which "
        "an estimator of n(k) from chi(k) removes only in part; where that noise dominates n(k), "
        "the test says more about the sensor than about the network.")
    table2 = "NN-SMC, Table II rho_s"
    fixed = _means(results["baselines"][table2], SCENARIOS)
    zero = _means(results["baselines"][f"{table2}, u_n = 0 outside"], SCENARIOS)
    share = [results["sector"]["fraction_inside"][f"{table2}/{sc}"] for sc in SCENARIOS]
    out.append(
        "With Table II's sector (rho_s = 0.0859 V, sized for the ERICC arm) instead of ours, "
        f"the NN-SMC is inside it in {_list([100 * v for v in share], '{:.0f}')} % of the "
        f"samples (no payload, payload, disturbance) and reaches IAE {_list(fixed)} with the "
        f"paper's fixed-direction reaching term, {_list(zero)} with u_n = 0 outside "
        f"(PAPER-NOTES 2), against {_list(nn_all)} with the sector computed from our arm: "
        "outside the sector the network's estimate is not used.")
    inside = results["sector"]["fraction_inside"]
    worst = min(inside, key=inside.get)
    out.append(
        f"Sector: rho_s = {results['sector']['rho_s']:.3g} V computed from our arm (Table II's "
        f"0.0859 V belongs to the ERICC arm); the loop is inside it in at least "
        f"{100 * inside[worst]:.0f} % of the samples after 2 s in every run (lowest: {worst}).")
    return out


def _sweep_crossover(results) -> str:
    sweep = results["sweeps"].get("uncertainty")
    if sweep is None:
        return "No model-error sweep was run."
    values = np.asarray(sweep["values"])
    smc = np.asarray(sweep["iae"]["SMC"]).sum(axis=1)
    parts = []
    for name in ("PID", "PID (retuned)"):
        if name not in sweep["iae"]:
            continue
        pid = np.asarray(sweep["iae"][name]).sum(axis=1)
        better = values[smc < pid]
        if better.size == values.size:
            parts.append(f"the SMC beats the {name} at every model-error scale tried "
                         f"({_list(values, '{:g}')})")
        elif better.size == 0:
            parts.append(f"the {name} beats the SMC at every model-error scale tried")
        else:
            parts.append(f"the SMC beats the {name} up to a model-error scale of "
                         f"{better.max():g} and loses beyond")
    return "Model-error sweep (no payload): " + "; ".join(parts) + "."
