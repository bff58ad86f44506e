"""The sweep's report, ``DIR/report.html`` and ``DIR/summary.json``, computed from ``DIR/rows``.

Per cell (robot x scenario) and controller: the distribution of the summed IAE over the
joints (deg*s, true positions) as a box plot and an empirical CDF, its median, 90th percentile
and worst case (with the draw that gave it), and the probability of being the best controller
(the fraction of the cell's draws on which its IAE is the lowest of the controllers run on that
draw; ties share). A run that diverged (left the finite numbers: its row says ``diverged`` and
why) counts as an infinite IAE, and the report counts and lists the diverged runs, the
controllers that diverge most often first (:func:`diverged_runs`). Every sentence of the
findings is computed here from the rows: first the sweep's answer over every cell
(:func:`overall`: which controller is best, how often, how bad its worst case is), then how many
runs diverged (if any), then the cells, those where the paper's controller (NN-SMC) is not the
most often best first.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path

import numpy as np

from emran.files import write_text
from emran.study.names import NN_SMC, PID
from emran.sweep.store import ResultStore

__all__ = ["README_END", "README_START", "diverged_runs", "findings", "overall",
           "readme_section", "summarise", "write_report"]

METRIC = "iae"
PAPER_CONTROLLER = NN_SMC
LISTED_DIVERGED = 100
"""At most this many diverged runs are listed in summary.json and the report (all are
counted): a controller that diverges on every draw of a large sweep would fill the page."""


def _label(row) -> str:
    settings = json.loads(row["settings"])
    return row["controller"] + (f" {settings}" if row["controller"] in (PID,) and
                                settings else "")


def _diverged(frame) -> np.ndarray:
    """Whether each row diverged: its ``diverged`` column, or ``finite`` False in a frame
    without one (rows built by hand)."""
    if "diverged" in frame:
        return frame["diverged"].to_numpy(dtype=bool)
    return ~frame["finite"].to_numpy(dtype=bool)


def _scores(frame):
    values = frame[METRIC].to_numpy(dtype=float)
    return np.where(~_diverged(frame) & np.isfinite(values), values, np.inf)


def diverged_runs(frame) -> list[dict]:
    """Every diverged run of ``frame`` (rows with their ``label``) as {"cell", "controller",
    "draw", "truth", "reason"}: the (cell, controller) pairs that diverge most often first,
    then by cell, controller and draw."""
    mask = _diverged(frame)
    if not mask.any():
        return []
    rows = frame.loc[mask]
    reasons = rows["reason"] if "reason" in rows else [""] * len(rows)
    runs = [{"cell": f"{r['robot']}/{r['scenario']}", "controller": r["label"],
             "draw": int(r["draw"]), "truth": str(r.get("truth", "")),
             "reason": str(reason) or "not recorded"}
            for (_, r), reason in zip(rows.iterrows(), reasons, strict=True)]
    counts: dict = {}
    for run in runs:
        counts[run["cell"], run["controller"]] = counts.get((run["cell"], run["controller"]),
                                                            0) + 1
    return sorted(runs, key=lambda r: (-counts[r["cell"], r["controller"]], r["cell"],
                                       r["controller"], r["draw"]))


def summarise(frame) -> dict:
    """The report's figures from the rows (a DataFrame of :meth:`ResultStore.read`)."""
    frame = frame.assign(label=[_label(r) for _, r in frame.iterrows()])
    frame = frame.assign(score=_scores(frame))
    cells = {}
    for (robot, scenario), cell in frame.groupby(["robot", "scenario"], sort=True):
        wide = cell.pivot_table(index="draw", columns="label", values="score", aggfunc="first")
        complete = wide.dropna()
        best = {label: 0.0 for label in wide.columns}
        if len(complete):
            values = complete.to_numpy()
            lowest = values == values.min(axis=1, keepdims=True)
            share = lowest / lowest.sum(axis=1, keepdims=True)
            best = {label: float(share[:, i].mean()) for i, label in enumerate(complete.columns)}
        controllers = {}
        for label in wide.columns:
            scores = cell.loc[cell["label"] == label]
            values = scores["score"].to_numpy()
            worst = int(np.argmax(values))
            controllers[label] = {
                "runs": int(values.size),
                "diverged": int(np.sum(~np.isfinite(values))),
                "median": float(np.median(values)),
                # the inverted CDF (a sample, no interpolation: diverged runs are inf)
                "p90": float(np.sort(values)[math.ceil(0.9 * values.size) - 1]),
                "worst": float(values[worst]),
                "worst_draw": int(scores["draw"].to_numpy()[worst]),
                "p_best": best[label],
                "wall_s_mean": float(scores["wall_s"].mean()),
            }
        cells[f"{robot}/{scenario}"] = {"robot": robot, "scenario": scenario,
                                        "draws": int(wide.shape[0]),
                                        "paired_draws": int(len(complete)),
                                        "controllers": controllers}
    diverged = diverged_runs(frame)
    return {"metric": "summed IAE over the joints, deg*s (true positions)",
            "runs": int(len(frame)), "cells": cells,
            "diverged": {"runs": len(diverged), "listed": diverged[:LISTED_DIVERGED]},
            "findings": findings(cells, diverged)}


def _fmt(value: float) -> str:
    return "diverged" if not math.isfinite(value) else f"{value:.3g}"


def overall(cells: dict) -> str:
    """The sweep's answer in one sentence: the controller most often best over every paired
    draw of every cell (each draw weighs the same), how often, in how many cells it is the
    most often best, and its worst case against the smallest worst case of any controller."""
    weights = {c: 0.0 for cell in cells.values() for c in cell["controllers"]}
    draws = sum(cell["paired_draws"] for cell in cells.values())
    for cell in cells.values():
        for label, stats in cell["controllers"].items():
            weights[label] += stats["p_best"] * cell["paired_draws"]
    top = max(weights, key=weights.get)
    wins = sum(1 for cell in cells.values()
               if _most_often_best(cell["controllers"]) == top)
    worst = max(cell["controllers"][top]["worst"] for cell in cells.values()
                if top in cell["controllers"])
    safest = {label: max(cell["controllers"][label]["worst"] for cell in cells.values()
                         if label in cell["controllers"]) for label in weights}
    robust = min(safest, key=safest.get)
    text = (f"Over all {len(cells)} cells, {top} is the best controller on "
            f"{100 * weights[top] / max(draws, 1):.1f} % of {draws} paired draws and the most "
            f"often best in {wins} of {len(cells)} cells; its worst case is {_fmt(worst)} "
            f"deg*s")
    if robust == top:
        return text + ", the smallest worst case of all controllers."
    return (text + f", while the smallest worst case over the cells is {robust}'s "
            f"({_fmt(safest[robust])}).")


def _most_often_best(ctrl: dict) -> str:
    return max(ctrl, key=lambda c: (ctrl[c]["p_best"], -ctrl[c]["median"]))


def _diverged_sentence(cells: dict, diverged: list[dict]) -> str:
    """How many runs diverged, and where most often (the first three pairs of
    :func:`diverged_runs`, each with its first draw's reason)."""
    runs = sum(c["runs"] for cell in cells.values() for c in cell["controllers"].values())
    first: dict = {}
    for run in diverged:
        first.setdefault((run["cell"], run["controller"]), []).append(run)
    parts = [f"{controller} in {cell} on {len(found)} of "
             f"{cells[cell]['controllers'][controller]['runs']} draws (draw {found[0]['draw']}: "
             f"{found[0]['reason']})"
             for (cell, controller), found in list(first.items())[:3]]
    more = len(first) - len(parts)
    return (f"{len(diverged)} of {runs} runs diverged and count as an infinite IAE: "
            + "; ".join(parts) + (f"; and {more} more controller-cell pairs" if more else "")
            + ".")


def findings(cells: dict, diverged: list[dict] = ()) -> list[str]:
    """The overall sentence (:func:`overall`), then how many runs diverged (``diverged``: the
    list of :func:`diverged_runs`, when it is not empty), then one sentence per cell: the most
    often best controller, how often, its median and worst case, the smallest worst case, and
    where the paper's NN-SMC stands; cells where the NN-SMC is not the most often best
    first."""
    out = []
    for name, cell in cells.items():
        ctrl = cell["controllers"]
        top = _most_often_best(ctrl)
        stats = ctrl[top]
        text = (f"{name}: {top} is the best controller on {100 * stats['p_best']:.1f} % of "
                f"{cell['paired_draws']} draws (median {_fmt(stats['median'])}, worst "
                f"{_fmt(stats['worst'])} deg*s on draw {stats['worst_draw']})")
        robust = min(ctrl, key=lambda c: ctrl[c]["worst"])
        if robust != top:
            text += (f"; the smallest worst case is {robust}'s "
                     f"({_fmt(ctrl[robust]['worst'])})")
        paper_wins = top == PAPER_CONTROLLER
        if PAPER_CONTROLLER in ctrl and not paper_wins:
            nn = ctrl[PAPER_CONTROLLER]
            text += (f"; the NN-SMC is best on {100 * nn['p_best']:.1f} % (median "
                     f"{_fmt(nn['median'])}, worst {_fmt(nn['worst'])})")
        worst_ctrl = max(ctrl, key=lambda c: ctrl[c]["median"])
        text += f"; the weakest by median is {worst_ctrl} ({_fmt(ctrl[worst_ctrl]['median'])})."
        out.append((paper_wins, text))
    cell_texts = [text for _, text in sorted(out, key=lambda item: item[0])]
    return (([overall(cells)] if cells else [])
            + ([_diverged_sentence(cells, list(diverged))] if diverged else []) + cell_texts)


def _figure(cell, frame):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(cell["controllers"])
    fig, (box, cdf) = plt.subplots(1, 2, figsize=(11, 4))
    data = []
    for label in labels:
        values = frame.loc[frame["label"] == label, "score"].to_numpy()
        data.append(values[np.isfinite(values)])
    box.boxplot(data, showfliers=True, whis=(0, 100))
    box.set_xticks(range(1, len(labels) + 1), labels, rotation=25, ha="right")
    box.set_yscale("log")
    box.set_ylabel("IAE, summed over joints [deg s]")
    box.set_title("distribution over the draws (whiskers: min and max)")
    for label, values in zip(labels, data, strict=True):
        xs = np.sort(values)
        cdf.step(xs, np.arange(1, xs.size + 1) / max(xs.size, 1), where="post", label=label)
    cdf.set_xscale("log")
    cdf.set_xlabel("IAE, summed over joints [deg s]")
    cdf.set_ylabel("fraction of draws <= IAE")
    cdf.set_title("empirical CDF")
    cdf.legend(fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode()


def _html(summary: dict, frame, manifest: dict) -> str:
    esc = html.escape
    parts = ["<!doctype html><html><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             "<title>emran sweep</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 1em}"
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;"
             "text-align:right}th:first-child,td:first-child{text-align:left}"
             ".scroll{overflow-x:auto}img{max-width:100%}</style></head>"
             "<body><h1>Monte Carlo sweep</h1>",
             f"<p>{summary['runs']} runs; metric: {esc(summary['metric'])}. Spec: "
             f"{manifest.get('draws')} draws per cell, seed "
             f"{manifest.get('spec', {}).get('seed')}, versions: "
             f"{esc(', '.join(sorted(set(_versions(frame)))))}.</p>",
             "<h2>Findings</h2><ul>"]
    parts += [f"<li>{esc(text)}</li>" for text in summary["findings"]]
    parts.append("</ul>")
    diverged = summary["diverged"]
    if diverged["runs"]:
        listed = diverged["listed"]
        parts.append(f"<h2>Diverged runs</h2><p>{diverged['runs']} runs diverged (they count "
                     "as an infinite IAE)" + (f"; the first {len(listed)} of them"
                                              if len(listed) < diverged["runs"] else "")
                     + ", the controllers that diverge most often first.</p>"
                     "<div class='scroll'><table><tr><th>cell</th><th>controller</th>"
                     "<th>draw</th><th>truth</th><th>reason</th></tr>")
        parts += [f"<tr><td>{esc(r['cell'])}</td><td>{esc(r['controller'])}</td>"
                  f"<td>{r['draw']}</td><td>{esc(r['truth'])}</td><td>{esc(r['reason'])}</td>"
                  "</tr>" for r in listed]
        parts.append("</table></div>")
    for name, cell in summary["cells"].items():
        parts.append(f"<h2>{esc(name)}</h2><p>{cell['draws']} draws, {cell['paired_draws']} "
                     "with every controller.</p><div class='scroll'><table><tr>"
                     "<th>controller</th><th>runs</th>"
                     "<th>diverged</th><th>P(best)</th><th>median</th><th>90 %</th>"
                     "<th>worst</th><th>worst draw</th><th>s per run</th></tr>")
        order = sorted(cell["controllers"], key=lambda c: -cell["controllers"][c]["median"])
        for label in order:
            c = cell["controllers"][label]
            parts.append(f"<tr><td>{esc(label)}</td><td>{c['runs']}</td><td>{c['diverged']}"
                         f"</td><td>{c['p_best']:.3f}</td><td>{_fmt(c['median'])}</td>"
                         f"<td>{_fmt(c['p90'])}</td><td>{_fmt(c['worst'])}</td>"
                         f"<td>{c['worst_draw']}</td><td>{c['wall_s_mean']:.3f}</td></tr>")
        parts.append("</table></div>")
        cell_rows = frame[(frame["robot"] == cell["robot"])
                          & (frame["scenario"] == cell["scenario"])]
        parts.append(f"<img alt='IAE of {esc(name)}' src='data:image/png;base64,"
                     f"{_figure(cell, cell_rows)}'>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _versions(frame):
    for column in ("emran_version", "numpy_version", "numba_version", "python_version"):
        for value in frame[column].unique():
            yield f"{column.removesuffix('_version')} {value}"


def write_report(folder) -> Path:
    """Write ``report.html`` and ``summary.json`` into the sweep folder from its rows;
    returns the report's path."""
    store = ResultStore(folder)
    if not (store.folder / "sweep.json").exists():
        raise ValueError(f"dir: {store.folder} is not a sweep's folder (no sweep.json)")
    frame = store.read()
    if frame.empty:
        raise ValueError(f"dir: {store.folder} holds no rows yet")
    # the rows were made by the code and settings the manifest records
    summary = {**summarise(frame), "provenance": store.manifest().get("provenance")}
    labelled = frame.assign(label=[_label(r) for _, r in frame.iterrows()],
                            score=_scores(frame))
    text = _html(summary, labelled, store.manifest())
    write_text(store.folder / "summary.json", json.dumps(summary, indent=1))
    report = write_text(store.folder / "report.html", text)
    return report


README_START = "<!-- sweep:start (generated by `emran sweep-report --readme`; do not edit) -->"
README_END = "<!-- sweep:end -->"


def readme_section(summary: dict, source: str = "docs/results/sweep-2link/summary.json") -> str:
    """The README's sweep section from a sweep's ``summary.json``: per cell and controller the
    probability of being best, the median, 90 % and worst summed IAE; then the findings."""
    made = summary.get("provenance") or {}
    lines = [README_START, "",
             f"From the committed sweep `{source}` ({summary['runs']} runs; "
             f"`{source.rsplit('/', 1)[0]}/report.html` has the distributions), made by emran "
             f"{made.get('emran', '(version not recorded)')} at commit "
             f"{(made.get('commit') or 'not recorded')[:12]} with the settings of sha256 "
             f"{(made.get('settings_sha256') or 'not recorded')[:12]}. "
             f"Metric: {summary['metric']}.", ""]
    for name, cell in summary["cells"].items():
        lines += [f"{name}, {cell['draws']} draws:", "",
                  "| controller | P(best) | median | 90 % | worst | diverged |",
                  "|---|---|---|---|---|---|"]
        ctrl = cell["controllers"]
        for label in sorted(ctrl, key=lambda c: (-ctrl[c]["p_best"], ctrl[c]["median"])):
            c = ctrl[label]
            lines.append(f"| {label} | {c['p_best']:.3f} | {_fmt(c['median'])} | "
                         f"{_fmt(c['p90'])} | {_fmt(c['worst'])} | {c['diverged']} |")
        lines.append("")
    lines += [f"- {text}" for text in summary["findings"]] + ["", README_END]
    return "\n".join(lines)
