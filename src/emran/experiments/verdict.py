"""The answer of a reproduction, first: does a learned estimate of n(k) beat the one-line
time-delay estimate n_hat(k) = n(k-1), by how much, and was the network used at all?

Computed from ``results.json`` alone (``emran report`` rebuilds it): per controller of the
equal-budget pass and per scenario, the IAE relative to TDE-SMC's with its 95 % interval
(:func:`emran.metrics.ratio_interval`, paired over the seeds), the best marked; three sentences;
one figure. The README, ``results.md`` and ``report.html`` open with it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from emran.metrics import ratio_interval
from emran.study.names import AEKF_EMRAN_SMC, EKF_EMRAN_SMC, NN_SMC, TDE_SMC

__all__ = ["BASELINE", "FIGURE", "SCENARIO_NAMES", "relative_table", "verdict_figure",
           "verdict_markdown", "verdict_sentences", "verdict_table"]

BASELINE = TDE_SMC
"""The controller every other is measured against: the sliding mode law with n_hat = n(k-1)."""
SCENARIO_NAMES = {"no_payload": "no payload", "payload": "2 kg payload",
                  "disturbance": "disturbance"}
FIGURE = ("fig01_verdict.png", "Figure 1. IAE relative to TDE-SMC (equal-budget tuning, true "
          "positions, both joints, 95 % interval over the seeds); left of 1 is better.")
MEASURE = "IAE (40) on the true positions, both joints summed"


def _cells(tables: dict) -> dict:
    """{controller: {scenario: (S, 2) per-seed IAE}} of one pass, the NN-SMC's disturbance run
    and the EKF-EMRAN SMC included (Table V)."""
    out: dict = {}
    for block in ("table3", "baselines"):
        for name, cells in tables[block].items():
            out.setdefault(name, {}).update(cells)
    out[NN_SMC]["disturbance"] = tables["table5"][AEKF_EMRAN_SMC]
    out.setdefault(EKF_EMRAN_SMC, {})["disturbance"] = tables["table5"][EKF_EMRAN_SMC]
    return {name: {sc: np.column_stack([cells[sc][j]["values"] for j in ("q2", "q3")])
                   for sc in SCENARIO_NAMES if sc in cells}
            for name, cells in out.items()}


def relative_table(tables: dict) -> dict:
    """{controller: {scenario: (ratio, low, high)}}: summed IAE over TDE-SMC's, its 95 %
    interval, for every controller of one pass (``results`` or ``results["tuned"]``) but the
    baseline; rows ordered worst first (by the largest ratio over the scenarios)."""
    cells = _cells(tables)
    base = cells[BASELINE]
    table = {name: {sc: ratio_interval(values[sc].sum(axis=1), base[sc].sum(axis=1))
                    for sc in SCENARIO_NAMES if sc in values}
             for name, values in cells.items() if name != BASELINE}
    return dict(sorted(table.items(), key=lambda kv: -max(r[0] for r in kv[1].values())))


def _best(table: dict) -> dict:
    """{scenario: (controller, ratio)} of lowest ratio, TDE-SMC itself (ratio 1) included."""
    best = {}
    for sc in SCENARIO_NAMES:
        rows = [(name, cells[sc][0]) for name, cells in table.items() if sc in cells]
        best[sc] = min([(BASELINE, 1.0), *rows], key=lambda r: r[1])
    return best


def _share(delay_share: dict, name: str) -> str:
    return ", ".join(f"{100 * delay_share[f'{name}/{sc}']:.0f}" for sc in SCENARIO_NAMES
                     if f"{name}/{sc}" in delay_share)


def verdict_sentences(results: dict) -> list[str]:
    """At most three sentences, every figure computed from ``results``: whether any controller
    tuned with the same budget beats TDE-SMC beyond its interval, whether the NN-SMC's network
    was used, and what the paper's settings give."""
    tuned = results.get("tuned", results)
    table = relative_table(tuned)
    wins = {sc: [(name, cells[sc]) for name, cells in table.items()
                 if sc in cells and cells[sc][2] < 1.0] for sc in SCENARIO_NAMES}
    won = [sc for sc in SCENARIO_NAMES if wins[sc]]
    if not won:
        first = ("Tuned with the same budget, no controller beats TDE-SMC, the one-line "
                 "time-delay estimate n_hat(k) = n(k-1), beyond its 95 % interval in any "
                 "scenario: the fixed estimate does as well as the network.")
    else:
        parts = []
        for sc in won:
            name, (ratio, low, high) = min(wins[sc], key=lambda w: w[1][0])
            parts.append(f"{name} in the {SCENARIO_NAMES[sc]} scenario ({ratio:.2f} x TDE-SMC's "
                         f"IAE, 95 % interval {low:.2f}-{high:.2f})")
        lost = [SCENARIO_NAMES[sc] for sc in SCENARIO_NAMES if sc not in won]
        tail = f"; in the {', '.join(lost)} scenario{'s' if len(lost) > 1 else ''} none does" \
            if lost else ""
        first = ("Tuned with the same budget, a controller beats TDE-SMC (n_hat(k) = n(k-1)) "
                 f"beyond its 95 % interval in {len(won)} of {len(SCENARIO_NAMES)} scenarios: "
                 + "; ".join(parts) + tail + ".")
    sentences = [first]
    share = tuned.get("delay_share", {})
    if "NN-SMC/no_payload" in share:
        used = []
        for sc in won:
            name = min(wins[sc], key=lambda w: w[1][0])[0]
            if f"{name}/{sc}" in share and name != NN_SMC:
                used.append(f"the {name}'s in {100 * (1 - share[f'{name}/{sc}']):.0f} % of the "
                            f"{SCENARIO_NAMES[sc]} samples")
        where = f"; where a network wins it was used: {', '.join(used)}" if used else ""
        sentences.append(f"The equal-budget NN-SMC's estimate was the time-delay prior, its "
                         f"network not used, in {_share(share, 'NN-SMC')} % of the samples "
                         f"({', '.join(SCENARIO_NAMES.values())}){where}.")
    if "tuned" in results:
        paper = relative_table(results)[NN_SMC]
        worse = [sc for sc, r in paper.items() if r[1] > 1.0]
        sentences.append(
            "With the paper's settings the NN-SMC's IAE is "
            + ", ".join(f"{paper[sc][0]:.2f}" for sc in SCENARIO_NAMES)
            + f" x TDE-SMC's ({', '.join(SCENARIO_NAMES.values())}), worse beyond the interval "
            f"in {len(worse)} of {len(paper)}.")
    return sentences[:3]


def verdict_table(results: dict) -> tuple[str, list[str], list[list[str]]]:
    """(caption, header, rows): the equal-budget controllers' IAE relative to TDE-SMC's with
    95 % intervals, worst first, the best of each scenario in bold (Markdown's ``**``)."""
    tuned = results.get("tuned", results)
    table = relative_table(tuned)
    best = _best(table)
    rows = []
    for name, cells in table.items():
        row = [name]
        for sc in SCENARIO_NAMES:
            if sc not in cells:
                row.append("")
                continue
            ratio, low, high = cells[sc]
            text = f"{ratio:.2f} [{low:.2f}, {high:.2f}]"
            row.append(f"**{text}**" if best[sc][0] == name else text)
        rows.append(row)
    rows.append([BASELINE, *(("**1**" if best[sc][0] == BASELINE else "1")
                             for sc in SCENARIO_NAMES)])
    caption = (f"IAE relative to TDE-SMC's, equal-budget tuning ({MEASURE}, "
               f"{len(results['seeds'])} seeds, 95 % interval; best of each scenario in bold, "
               "worst controller first).")
    return caption, ["controller", *SCENARIO_NAMES.values()], rows


def verdict_markdown(results: dict, figure: str | None = None) -> str:
    """The verdict as Markdown: the sentences, the figure (at the path ``figure``, if given),
    then :func:`verdict_table`."""
    caption, header, rows = verdict_table(results)
    lines = [line for sentence in verdict_sentences(results) for line in (sentence, "")]
    if figure is not None:
        lines += [f"![{FIGURE[1]}]({figure})", ""]
    lines += [caption, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def verdict_figure(results: dict, path: Path) -> Path:
    """Figure 1: per scenario, every equal-budget controller's IAE relative to TDE-SMC's with
    its 95 % interval, on a log scale that shows every controller."""
    import matplotlib
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    from emran.files import save_figure

    table = relative_table(results.get("tuned", results))
    names = list(table)[::-1]  # worst at the top
    bounds = [v for cells in table.values() for r in cells.values() for v in (r[1], r[2])]
    x_low, x_high = min(min(bounds), 1.0) / 1.3, max(max(bounds), 1.0) * 1.3
    ticks = [t for t in (0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100) if x_low <= t <= x_high]
    fig, axes = plt.subplots(1, len(SCENARIO_NAMES), sharey=True,
                             figsize=(9.0, 0.35 * len(names) + 1.4))
    for ax, (sc, title) in zip(axes, SCENARIO_NAMES.items(), strict=True):
        for i, name in enumerate(names):
            if sc in table[name]:
                ratio, low, high = table[name][sc]
                ax.errorbar([ratio], [i], xerr=[[ratio - low], [high - ratio]], fmt="o",
                            color="C3" if low > 1.0 else ("C2" if high < 1.0 else "C0"),
                            capsize=3)
        ax.axvline(1.0, color="0.4", lw=1, ls="--")
        ax.set_xscale("log")
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.set_xlim(x_low, x_high)  # after the ticks, which would widen it to their range
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title(title, fontsize=10)
        ax.grid(True, axis="x", which="both", alpha=0.3)
    axes[0].set_yticks(range(len(names)), names)
    axes[len(axes) // 2].set_xlabel("IAE / IAE of TDE-SMC")
    fig.tight_layout()
    save_figure(fig, path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path
