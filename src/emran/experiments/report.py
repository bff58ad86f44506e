"""What ``emran reproduce`` writes: ``results.json``, the time series as CSV, the figures,
``report.html`` and ``results.md``, plus the terminal table of our figures beside the paper's.

Everything but the figures and time series is built from ``results`` alone, so ``emran report``
(:func:`rebuild`) remakes the findings, ``report.html`` and ``results.md`` from a saved
``results.json`` without rerunning anything."""

from __future__ import annotations

import html
import json
import shutil
from pathlib import Path

import numpy as np

from emran.experiments.findings import MEASURED, findings
from emran.experiments.results_file import load_results
from emran.experiments.verdict import (
    FIGURE,
    verdict_figure,
    verdict_markdown,
    verdict_sentences,
    verdict_table,
)
from emran.export.deployable import write_deployable
from emran.files import (
    file_stem,
    inside,
    replace_section,
    save_figure,
    staged,
    write_json,
    write_text,
)
from emran.metrics import sample_autocovariance
from emran.study.names import AEKF_EMRAN_SMC, EKF_EMRAN_SMC, NN_SMC, PID, SMC, TDE_NN_SMC, TDE_SMC

__all__ = ["document", "html_table", "markdown_report", "readme_section", "rebuild",
           "terminal_table", "update_readme", "write_outputs", "write_report"]

JOINTS = ("q2", "q3")
SCENARIO_TITLES = {"no_payload": "no payload", "payload": "2 kg payload",
                   "disturbance": "time-varying voltage disturbance"}


def _cell(results, table, controller, scenario=None):
    block = results[table][controller]
    return block[scenario] if scenario is not None else block


def _mean_std(cell) -> str:  # the terminal's fixed-width cell
    return f"{cell['mean']:>9.3f}+-{cell['std']:<5.3f}"


def _whiteness_line(white) -> str:
    """The whiteness test (38)-(39) per joint in words: "passed" or "failed", never a list of
    booleans."""
    verdicts = ", ".join(f"{joint} {'passed' if ok else 'failed'}"
                         for joint, ok in zip(JOINTS, white["passed"], strict=True))
    stats = ", ".join(f"{v:.1f}" for v in white["statistic"])
    return (f"whiteness (38)-(39), {white['lags']} lags at level {white['level']}: statistic "
            f"{stats} against {white['threshold']:.1f}: {verdicts}")


def terminal_table(results: dict) -> str:
    """Tables III and V and the baselines, our IAE (mean +- std over seeds, deg*s) beside the
    paper's, and the ratios, every figure of one measure: the IAE on the measured positions, as
    the paper measured it (``iae_measured``), from which ``ratios`` are computed too."""
    paper, measured = results["paper"], results["iae_measured"]
    width = 2 + max(len(name) for name in (*measured["table3"], *measured["baselines"],
                                           "NN-SMC payload growth"))
    lines = [f"emran reproduce: plant {results['plant']}, seeds {results['seeds']}; IAE (40) in "
             f"deg*s, {MEASURED}, mean +- std over seeds; (paper) beside each ratio", ""]
    header = f"{'Table III':<{width}}{'no payload q2':>16}{'q3':>16}{'payload q2':>16}{'q3':>16}"
    lines += [header, "-" * len(header)]
    for ctrl in measured["table3"]:
        ours = [_cell(measured, "table3", ctrl, sc)[j] for sc in ("no_payload", "payload")
                for j in JOINTS]
        lines.append(f"{ctrl:<{width}}" + "".join(_mean_std(c) for c in ours))
        if ctrl in paper["table3"]:
            ref = [paper["table3"][ctrl][sc][j] for sc in ("no_payload", "payload") for j in JOINTS]
            lines.append(f"{'  paper':<{width}}" + "".join(f"{v:>16.2f}" for v in ref))
    for name, rows in results["ratios"].items():
        lines.append(f"{name:<{width}}" + "".join(
            f"{rows['ours'][i]:>9.3f} ({rows['paper'][i]:.3f})" for i in range(4)))
    lines += ["", f"{'Table V (disturbance)':<{width}}{'q2':>16}{'q3':>16}", "-" * (width + 32)]
    for ctrl, cell in measured["table5"].items():
        lines.append(f"{ctrl:<{width}}" + "".join(_mean_std(cell[j]) for j in JOINTS))
        if ctrl in paper["table5"]:
            lines.append(f"{'  paper':<{width}}" + "".join(f"{paper['table5'][ctrl][j]:>16.2f}"
                                                      for j in JOINTS))
    growth = results["payload_growth"]
    lines.append(f"{'NN-SMC payload growth':<{width}}" + "".join(
        f"{100 * growth['ours'][i]:>8.1f} % ({100 * growth['paper'][i]:.1f} %)" for i in range(2)))
    t5 = results["table5_ratio"]
    lines.append(f"{'AEKF/EKF':<{width}}" + "".join(f"{t5['ours'][i]:>9.3f} ({t5['paper'][i]:.3f})"
                                               for i in range(2)))
    scenarios = ("no_payload", "payload", "disturbance")
    columns = f"{'no payload q2':>16}{'q3':>16}{'payload q2':>16}{'q3':>16}{'disturb. q2':>16}" \
              f"{'q3':>16}"
    lines += ["", f"{'baselines':<{width}}{columns}"]
    for ctrl, cells in measured["baselines"].items():
        lines.append(f"{ctrl:<{width}}" + "".join(
            f"{cells[sc][j]['mean']:>16.3f}" for sc in scenarios for j in JOINTS))
    net = results["network"]
    lines += ["", f"network: final {net['final_neurons']} neurons (max over the runs "
              f"{net['max_neurons']}), residual MSE {net['residual_mse'][0]:.3g}, "
              f"{net['residual_mse'][1]:.3g} (paper 1.27e-4, 1.52e-4); "
              + _whiteness_line(net["whiteness"])]
    tuned = results.get("tuned")
    if tuned is not None:
        lines += ["", f"{'equal-budget tuned':<{width}}{columns}"]
        for ctrl, by_sc in _controllers(tuned["iae_measured"]).items():
            lines.append(f"{ctrl:<{width}}" + "".join(
                f"{by_sc[sc][j]['mean']:>16.3f}" if sc in by_sc else f"{'':>16}"
                for sc in scenarios for j in JOINTS))
    lines += ["", "Findings (the unfavourable first: does not hold, missed):"] + [
        f"- [{_verdict(f)}] {f['claim']}" for f in results["findings"]]
    return "\n".join(lines)


# --------------------------------------------------------------------------- figures

def _figure_png(fig, path: Path) -> Path:
    save_figure(fig, path, dpi=90, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def _joint_axes(title):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    fig.suptitle(title)
    return fig, axes


def _series_figure(runs, quantity, ylabel, title):
    fig, axes = _joint_axes(title)
    for label, res in runs:
        values = quantity(res)
        for j, ax in enumerate(axes):
            ax.plot(res.time, values[:, j], label=label, lw=0.8)
    for j, ax in enumerate(axes):
        ax.set_ylabel(f"joint {j + 2}: {ylabel}")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return fig


def _sigma_figure(runs, rho_s, title):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(runs), 1, sharex=True, figsize=(8, 2.6 * len(runs)))
    fig.suptitle(title)
    for ax, (label, res) in zip(np.atleast_1d(axes), runs, strict=True):
        ax.semilogy(res.time, res.sigma_tilde, lw=0.8, label=label)
        ax.axhline(rho_s, color="r", ls="--", label=r"$\rho_s$")
        ax.set_ylabel(r"$\|\tilde\sigma\|$ [V]")
        ax.legend(loc="upper right", fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    return fig


def _figures(results, runs, out: Path) -> list[tuple[str, str]]:
    """Counterparts of the paper's Figs. 2-14 and the sweeps; returns (file name, caption) pairs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made = []

    def save(fig, name, caption):
        _figure_png(fig, out / name)
        made.append((name, caption))

    def tracking(res):
        return np.degrees(res.tracking_error)

    seed = results["seeds"][0]
    nn, smc = NN_SMC, SMC
    test = runs[(nn, "no_payload", seed)]

    fig, ax = plt.subplots(figsize=(8, 3))
    train = runs.get(("training", "neurons", seed))
    if train is not None:
        ax.step(train.time, train.n_neurons, where="post", label="training trajectories")
    ax.step(test.time + (train.time[-1] if train is not None else 0.0), test.n_neurons,
            where="post", label="test run (no payload)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("hidden neurons")
    ax.legend()
    save(fig, "fig02_neurons.png", "Fig. 2: hidden neurons over time (growth and pruning), "
         "online training then the no-payload test run")

    res = test.residuals
    fig, axes = _joint_axes("Fig. 3: residuals e(k) = n(k) - n_hat(k), no-payload test run")
    for j, ax in enumerate(axes):
        ax.plot(test.time[1:1 + len(res)], res[:, j], lw=0.6)
        ax.set_ylabel(f"e{j + 2} [rad/s]")
    axes[-1].set_xlabel("time [s]")
    save(fig, "fig03_residuals.png", "Fig. 3: residuals of the network's estimate of n(k)")

    fig, axes = _joint_axes("Fig. 4: sample autocovariance of the residuals (38)")
    lags = results["network"]["whiteness"]["lags"]
    for j, ax in enumerate(axes):
        cov = sample_autocovariance(res[:, j], lags)
        ax.stem(np.arange(lags + 1), cov / cov[0])
        band = 2.58 / np.sqrt(len(res))
        ax.axhline(band, color="r", ls="--")
        ax.axhline(-band, color="r", ls="--")
        ax.set_ylabel(f"R_e{j + 2}(tau)/R(0)")
    axes[-1].set_xlabel("lag tau [samples]")
    save(fig, "fig04_whiteness.png", "Fig. 4: normalised sample autocovariance of the residuals, "
         "with the 99 % band of a white sequence")

    fig = _series_figure([("reference", test)], lambda r: np.degrees(r.q_ref), "q_d [deg]",
                         "Fig. 5: reference trajectories (35 deg/s, 10 deg/s^2)")
    save(fig, "fig05_reference.png", "Fig. 5: the reference trajectories")

    for scenario, (fe, fu) in {"no_payload": (6, 7), "payload": (8, 9),
                               "disturbance": (12, 13)}.items():
        ctrls = ([nn, EKF_EMRAN_SMC] if scenario == "disturbance"
                 else [nn, smc, TDE_SMC, TDE_NN_SMC, PID])
        sel = [(c, runs[(c, scenario, seed)]) for c in ctrls if (c, scenario, seed) in runs]
        title = SCENARIO_TITLES[scenario]
        save(_series_figure(sel, tracking, "error [deg]", f"Fig. {fe}: tracking errors, {title}"),
             f"fig{fe:02d}_errors_{scenario}.png", f"Fig. {fe}: tracking errors, {title}")
        save(_series_figure(sel[:2], lambda r: r.u, "u [V]", f"Fig. {fu}: voltages, {title}"),
             f"fig{fu:02d}_voltages_{scenario}.png", f"Fig. {fu}: control voltages, {title}")

    for scenario, number, pair in (("no_payload", 10, (nn, smc)), ("payload", 11, (nn, smc)),
                                   ("disturbance", 14, (nn, EKF_EMRAN_SMC))):
        sel = [(c, runs[(c, scenario, seed)]) for c in pair if (c, scenario, seed) in runs]
        rho_s = results["sector"]["rho_s_per_scenario"][scenario]
        save(_sigma_figure(sel, rho_s, f"Fig. {number}: ||sigma~|| (32), "
                           f"{SCENARIO_TITLES[scenario]}"),
             f"fig{number:02d}_sigma_{scenario}.png",
             f"Fig. {number}: norm of the sliding surface against the sector rho_s, "
             f"{SCENARIO_TITLES[scenario]}")

    for sweep_name, sweep in results.get("sweeps", {}).items():
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
        for ctrl, values in sweep["iae"].items():
            arr = np.asarray(values)
            for j, ax in enumerate(axes):
                ax.plot(sweep["values"], arr[:, j], marker="o", label=ctrl)
        for j, ax in enumerate(axes):
            ax.set_xlabel(sweep["label"])
            ax.set_ylabel(f"IAE joint {j + 2} [deg s]")
            ax.set_yscale("log")
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Sweep: {sweep['label']} ({sweep['scenario']} scenario)")
        save(fig, f"sweep_{sweep_name}.png", f"IAE of every controller against {sweep['label']}")
    return made


# --------------------------------------------------------------------------- the document

TABLE3_SCENARIOS = ("no_payload", "payload")
CELL_HEADER = ["no payload q2", "q3", "payload q2", "q3"]
ALL_HEADER = [*CELL_HEADER, "disturbance q2", "q3"]


def _verdict(finding) -> str:
    """The report's one word for a finding: a claim of the paper holds or does not hold, a
    target is met or missed, anything else is reported (the terminal and the report alike)."""
    if finding["holds"] is None:
        return "reported"
    if (finding["expectation"] or "").startswith("paper:") or not finding["expectation"]:
        return "holds" if finding["holds"] else "does not hold"
    return "met" if finding["holds"] else "missed"


def _fmt(cell) -> str:
    return f"{cell['mean']:.3f} ± {cell['std']:.3f}"


def _controllers(tables) -> dict:
    """Every controller's cells, {name: {scenario: {joint: stats}}} (Table V's AEKF-EMRAN SMC
    is the NN-SMC's disturbance run, the EKF-EMRAN SMC's only scenario is the disturbance)."""
    out = {name: dict(cells) for name, cells in tables["table3"].items()}
    out[NN_SMC]["disturbance"] = tables["table5"][AEKF_EMRAN_SMC]
    out.update({name: dict(cells) for name, cells in tables["baselines"].items()})
    out[EKF_EMRAN_SMC] = {"disturbance": tables["table5"][EKF_EMRAN_SMC]}
    return out


def _best_per_cell(tables) -> list[list[str]]:
    """Per scenario x joint: the controller of lowest mean IAE, and its IAE."""
    ctrls = _controllers(tables)
    rows = []
    for sc in ("no_payload", "payload", "disturbance"):
        for j in JOINTS:
            have = {n: c[sc][j]["mean"] for n, c in ctrls.items() if sc in c}
            best = min(have, key=have.get)
            rows.append([f"{SCENARIO_TITLES[sc]} {j}", best, f"{have[best]:.3f}"])
    return rows


def _table3_rows(results, tables):
    paper = results["paper"]["table3"]
    rows = []
    for ctrl, cells in {**tables["table3"], **tables["baselines"]}.items():
        rows.append([ctrl] + [_fmt(cells[sc][j]) for sc in TABLE3_SCENARIOS for j in JOINTS])
        if ctrl in paper:
            rows.append([f"{ctrl} (paper)"] + [f"{paper[ctrl][sc][j]:.2f}"
                                               for sc in TABLE3_SCENARIOS for j in JOINTS])
    return rows


def _ratio_rows(ratios):
    return [[name] + [f"{o:.3f} (paper {p:.3f})" for o, p in zip(r["ours"], r["paper"],
                                                                   strict=True)]
            for name, r in ratios.items()]


def _table5_rows(results, tables):
    rows = [[c] + [_fmt(cell[j]) for j in JOINTS] for c, cell in tables["table5"].items()]
    rows += [[f"{c} (paper)"] + [f"{v[j]:.2f}" for j in JOINTS]
             for c, v in results["paper"]["table5"].items()]
    rows += [[c] + [_fmt(cells["disturbance"][j]) for j in JOINTS]
             for c, cells in tables["baselines"].items()]
    return rows


def _flatten(value, prefix="") -> list[list[str]]:
    """Nested settings as (key path, value) rows, long texts kept whole (the page wraps them)."""
    if isinstance(value, dict):
        rows = []
        for key, item in value.items():
            rows += _flatten(item, f"{prefix}.{key}" if prefix else str(key))
        return rows
    if isinstance(value, list) and any(isinstance(v, dict | list) for v in value):
        rows = []
        for i, item in enumerate(value):
            rows += _flatten(item, f"{prefix}[{i}]")
        return rows
    return [[prefix, json.dumps(value) if not isinstance(value, str) else value]]


def _pass_tables(results, title) -> list[tuple]:
    """Tables III and V of one pass (paper settings, or equal-budget tuned)."""
    measured = results["iae_measured"]
    return [
        ("h2", f"Table III, {title}, IAE on the measured positions (as the paper measured it)"),
        ("table", ["controller", *CELL_HEADER],
         _table3_rows(results, measured) + _ratio_rows(results["ratios"])),
        ("h2", f"Table III, {title}, IAE on the true positions"),
        ("table", ["controller", *CELL_HEADER],
         _table3_rows(results, results) + _ratio_rows(results["true_position_ratios"]["ratios"])),
        ("h2", f"Table V, {title}: time-varying voltage disturbance"),
        ("table", ["controller (measured positions)", "q2", "q3"],
         _table5_rows(results, measured)
         + [["AEKF/EKF"] + [f"{o:.3f} (paper {p:.3f})" for o, p in
                            zip(results["table5_ratio"]["ours"], results["table5_ratio"]["paper"],
                                strict=True)]]),
        ("table", ["controller (true positions)", "q2", "q3"], _table5_rows(results, results)),
    ]


def document(results: dict) -> list[tuple]:
    """The report as a list of blocks, rendered to HTML and Markdown alike:
    ("h2", text), ("p", text), ("ul", items), ("table", header, rows)."""
    found = results["findings"]
    paper_claims = [f for f in found if (f["expectation"] or "").startswith("paper:")]
    targets = [f for f in found if f["expectation"] and f not in paper_claims]
    tuned = results.get("tuned")
    passes = [("paper settings", results)] + ([("equal-budget tuned", tuned)] if tuned else [])
    mech = results["smc_mechanism"]
    sector = results["sector"]
    scen = ("no_payload", "payload", "disturbance")
    best = []
    for title, res in passes:
        best += [[f"{title}: {m[0]}", *m[1:], *t[1:]]
                 for m, t in zip(_best_per_cell(res["iae_measured"]), _best_per_cell(res),
                                 strict=True)]
    caption, header, rows = verdict_table(results)
    blocks = [
        ("h2", "The answer"),
        ("p", " ".join(verdict_sentences(results))),
        ("img", *FIGURE),
        ("p", caption),
        ("table", header, rows),
        ("h2", "Summary"),
        ("p", f"Plant {results['plant']}, seeds {results['seeds']}, IAE (40) in deg*s over the "
              f"{results['duration']:.0f} s test reference, mean ± std over seeds. The paper's "
              "figures come from the real ERICC arm, ours from a simulated ERICC-like arm: compare "
              "ratios, not absolutes (PAPER-NOTES 11). Comparisons with the paper use the IAE on "
              "the measured positions, as the paper measured it (PAPER-NOTES 4)."),
        ("h3", "The paper's claims"),
        ("ul", [f"{_verdict(f).upper()}: {f['expectation'][len('paper: '):]}. {f['claim']}"
                for f in paper_claims]),
        ("h3", "Best controller per cell"),
        ("table", ["cell", "best (measured positions)", "IAE", "best (true positions)", "IAE"],
         best),
        ("h3", "Targets"),
        ("ul", [f"{_verdict(f).upper()}: {f['expectation']}. {f['claim']}" for f in targets]),
    ]
    for title, res in passes:
        blocks += _pass_tables(res, title)
    blocks += [
        ("h2", "Why the standard SMC's payload error is what it is"),
        ("p", "With n_hat = 0 the law leaves s(k+1) = alpha s(k) + T n(k) and "
              "pi(k+1) = Lambda pi(k) + s(k): a constant n gives the steady error "
              "T n / ((1 - alpha)(1 - lambda)) (PAPER-NOTES 4). Predicted from the mean n(k) the "
              f"payload runs measured on the rest at {mech['window_s'][0]:g}-"
              f"{mech['window_s'][1]:g} s, mean over seeds:"),
        ("table", ["joint", "T/((1-alpha)(1-lambda)) [s]", "mean n(k) [rad/s]",
                   "predicted error [deg]", "simulated error [deg]",
                   "recursion IAE [deg*s]", "simulated IAE [deg*s]"],
         [[j] + [f"{mech[k][i]:.4g}" for k in ("gain_s", "n_mean", "predicted_deg",
                                               "simulated_deg", "recursion_iae",
                                               "simulated_iae")]
          for i, j in enumerate(JOINTS)]),
        ("p", "The bounded uncertainty of (32), rho_f + rho_g sqrt(n) U_M = rho_s g_min, as a "
              "share of the authority g_min U_M:"),
        ("table", ["arm", "rho_s [V]", "g_min [(rad/s^2)/V]", "share of g_min U_M"],
         [[f"ours, {SCENARIO_TITLES[sc]}", f"{sector['rho_s_per_scenario'][sc]:.4g}",
           f"{sector['g_min_per_scenario'][sc]:.4g}",
           f"{sector['uncertainty_fraction'][sc]:.2%}"] for sc in scen]
         + [["Table II (ERICC arm)", f"{results['paper']['table2']['rho_s']:.4g}",
             f"{results['paper']['table2']['g_min']:.4g}",
             f"{sector['paper_uncertainty_fraction']:.2%}"]]),
    ]
    if "tuning" in results:
        tuning = results["tuning"]
        blocks += [("h2", "Tuning (equal budget)"),
                   ("p", f"{tuning['command']} (seed {tuning['seed']}, "
                         f"{tuning['trials_per_controller']} trials per controller, "
                         f"{tuning['elapsed_s']:.0f} s): Optuna's TPE sampler on training "
                         "references, objective J = sum over scenario x joint of "
                         "IAE / IAE(TDE-SMC, Table II) (6 = TDE-SMC's level)."),
                   ("table", ["controller", "trials", "best objective J"],
                    [[name, str(t["trials"]), f"{t['best_objective']:.4g}"]
                     for name, t in tuning["controllers"].items()])]
    blocks += [
        ("h2", "Findings (the unfavourable first: does not hold, missed)"),
        ("ul", [f"[{_verdict(f)}] {f['claim']}" for f in found]),
        ("h2", "Settings"),
        ("table", ["setting (paper settings)", "value"], _flatten(results["settings"])),
        *([("table", ["setting (equal-budget tuned)", "value"],
            _flatten(tuned["settings"]["controllers"]))] if tuned else []),
        ("table", ["version", "value"], _flatten(results["versions"])),
    ]
    return blocks


# --------------------------------------------------------------------------- rendering

STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 1em}"
         "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #999;"
         "padding:3px 8px;text-align:right;vertical-align:top}td:first-child,th:first-child"
         "{text-align:left}td{overflow-wrap:break-word;max-width:700px}img{max-width:100%}"
         # a wide table scrolls in its own box instead of widening the page (phone-wide windows)
         ".scroll{overflow-x:auto}")


def _html_cell(text) -> str:
    """A table cell: escaped, a Markdown ``**bold**`` cell (the best of a column) in <b>."""
    text = str(text)
    if len(text) > 4 and text.startswith("**") and text.endswith("**"):
        return f"<td><b>{html.escape(text[2:-2])}</b></td>"
    return f"<td>{html.escape(text)}</td>"


def html_table(header, rows) -> str:
    """A table as HTML in its own scrolling box; a ``**bold**`` cell is set in <b>."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(_html_cell(c) for c in row) + "</tr>" for row in rows)
    return f"<div class='scroll'><table><tr>{head}</tr>{body}</table></div>"


def _report_html(results, figures) -> str:
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>emran reproduce</title>",
             f"<style>{STYLE}</style></head><body>", "<h1>emran reproduce</h1>"]
    for block in document(results):
        kind = block[0]
        if kind in ("h2", "h3", "p"):
            parts.append(f"<{kind}>{html.escape(block[1])}</{kind}>")
        elif kind == "ul":
            parts.append("<ul>" + "".join(f"<li>{html.escape(i)}</li>" for i in block[1])
                         + "</ul>")
        elif kind == "img":
            parts.append(f"<figure><img src='{block[1]}' alt='{html.escape(block[2])}'>"
                         f"<figcaption>{html.escape(block[2])}</figcaption></figure>")
        else:
            parts.append(html_table(block[1], block[2]))
    if figures:
        parts.append("<h2>Figures</h2>")
    for name, caption in figures:
        parts.append(f"<figure><img src='{name}' alt='{html.escape(caption)}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _md_cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown_report(results: dict) -> str:
    """``results.md``: the report's summary, tables and findings in Markdown."""
    lines = ["# emran reproduce", ""]
    for block in document(results):
        kind = block[0]
        if kind == "h2":
            lines += [f"## {block[1]}", ""]
        elif kind == "h3":
            lines += [f"### {block[1]}", ""]
        elif kind == "p":
            lines += [block[1], ""]
        elif kind == "ul":
            lines += [f"- {item}" for item in block[1]] + [""]
        elif kind == "img":
            lines += [f"![{block[2]}]({block[1]})", ""]
        else:
            lines.append("| " + " | ".join(_md_cell(h) for h in block[1]) + " |")
            lines.append("|" + "---|" * len(block[1]))
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in block[2]]
            lines.append("")
    return "\n".join(lines)


def write_report(results: dict, out: Path, figures=()) -> None:
    """Write ``report.html`` and ``results.md`` of ``results`` into ``out``; ``figures`` are
    (file name, caption) pairs of images already in ``out``."""
    out = Path(out)
    verdict_figure(results, out / FIGURE[0])
    write_text(out / "report.html", _report_html(results, list(figures)))
    write_text(out / "results.md", markdown_report(results))


def write_outputs(results: dict, runs: dict, out: Path, deployable: dict | None = None) -> None:
    """Write results.json, the CSV time series, the figures, report.html and results.md, and
    the ``deployable`` controllers (:func:`~emran.export.deployable.write_deployable`)."""
    out = Path(out)
    figures = _figures(results, runs, out)
    results = {**results, "figures": [list(f) for f in figures]}
    write_json(out / "results.json", results, indent=1, allow_nan=False)
    series = out / "timeseries"
    series.mkdir()
    seed = results["seeds"][0]
    for (ctrl, scenario, s), res in runs.items():
        if s == seed and ctrl != "training":
            res.to_csv(series / f"{file_stem(ctrl)}_{scenario}_seed{s}.csv")
    if deployable is not None:
        write_deployable(out, deployable)
    write_report(results, out, figures)


def rebuild(results_json: Path, out: Path) -> dict:
    """``emran report``: the findings, ``report.html`` and ``results.md`` (and ``results.json``
    with the recomputed findings) from a saved ``results.json``, without rerunning anything.
    The figures the file lists are copied along when they sit beside it.

    The file is checked first (:func:`~emran.experiments.results_file.load_results`: its size,
    its schema); a figure it names must lie in its folder (no ``..``, absolute path or link
    that leads out). Every file is written into a hidden folder inside ``out`` and moved into
    place at the end, so a call that fails (ValueError, OSError) writes nothing into ``out``.
    """
    results_json, out = Path(results_json), Path(out)
    results = load_results(results_json)
    figures = []
    for i, entry in enumerate(results.get("figures", [])):
        name, caption = (entry, entry) if isinstance(entry, str) else entry
        source = inside(results_json.parent, name, f"results_json: figures[{i}]")
        if source.is_file():
            figures.append((name, caption, source))
    results["findings"] = findings(results)
    with staged(out) as staging:
        for name, _, source in figures:
            # a plain file name (the schema's), so the copy lands in the staging folder
            shutil.copyfile(source, inside(staging, name, f"results_json: figures: {name}"))
        write_json(staging / "results.json", results, indent=1, allow_nan=False)
        write_report(results, staging, [(name, caption) for name, caption, _ in figures])
    return results


# --------------------------------------------------------------------------- the README's section

README_START = "<!-- results:start (generated by `emran report --readme`; do not edit) -->"
README_END = "<!-- results:end -->"


def readme_section(results: dict, source: str = "docs/results/results.json") -> str:
    """The README's answer: the verdict of ``results`` (the committed run), its figure and its
    table (:mod:`emran.experiments.verdict`), and where every other table is."""
    folder = source.rsplit("/", 1)[0]
    made = results.get("provenance") or {}
    lines = [README_START, "",
             f"From the committed run `{source}` (`emran reproduce`, plant {results['plant']}, "
             f"seeds {results['seeds']}, settings sha256 "
             f"{(made.get('settings_sha256') or 'not recorded')[:12]}). The paper's Tables III "
             f"and V beside ours, their orderings and every finding: `{folder}/results.md`.", "",
             verdict_markdown(results, f"{folder}/{FIGURE[0]}"), "", README_END]
    return "\n".join(lines)


def update_readme(readme: Path, results: dict) -> None:
    """Replace the README's section between :data:`README_START` and :data:`README_END` with
    :func:`readme_section` of ``results``."""
    replace_section(readme, README_START, README_END, readme_section(results))
