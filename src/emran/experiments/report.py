"""What ``emran reproduce`` writes: ``results.json``, the time series as CSV, the figures and
``report.html``, plus the terminal table of our figures beside the paper's."""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from emran.files import save_figure, write_json, write_text
from emran.metrics import sample_autocovariance

__all__ = ["terminal_table", "write_outputs"]

JOINTS = ("q2", "q3")
SCENARIO_TITLES = {"no_payload": "no payload", "payload": "2 kg payload",
                   "disturbance": "time-varying voltage disturbance"}


def _cell(results, table, controller, scenario=None):
    block = results[table][controller]
    return block[scenario] if scenario is not None else block


def _mean_std(cell) -> str:
    return f"{cell['mean']:>9.3f}+-{cell['std']:<5.3f}"


def terminal_table(results: dict) -> str:
    """Tables III and V: our IAE (mean over seeds, deg*s) beside the paper's, and the ratios."""
    paper = results["paper"]
    width = 2 + max(len(name) for name in (*results["table3"], *results["baselines"],
                                       "NN-SMC payload growth"))
    lines = [f"emran reproduce: plant {results['plant']}, seeds {results['seeds']}, "
             f"IAE (40) in deg*s, mean +- std over seeds", ""]
    header = f"{'Table III':<{width}}{'no payload q2':>16}{'q3':>16}{'payload q2':>16}{'q3':>16}"
    lines += [header, "-" * len(header)]
    for ctrl in results["table3"]:
        ours = [_cell(results, "table3", ctrl, sc)[j] for sc in ("no_payload", "payload")
                for j in JOINTS]
        lines.append(f"{ctrl:<{width}}" + "".join(_mean_std(c) for c in ours))
        if ctrl in paper["table3"]:
            ref = [paper["table3"][ctrl][sc][j] for sc in ("no_payload", "payload") for j in JOINTS]
            lines.append(f"{'  paper':<{width}}" + "".join(f"{v:>16.2f}" for v in ref))
    for name, rows in results["ratios"].items():
        lines.append(f"{name:<{width}}" + "".join(
            f"{rows['ours'][i]:>9.3f} ({rows['paper'][i]:.3f})" for i in range(4)))
    lines += ["", f"{'Table V (disturbance)':<{width}}{'q2':>16}{'q3':>16}", "-" * (width + 32)]
    for ctrl, cell in results["table5"].items():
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
    lines += ["", f"{'baselines':<{width}}{'no payload q2':>16}{'q3':>16}{'payload q2':>16}"
              f"{'q3':>16}{'disturb. q2':>16}{'q3':>16}"]
    for ctrl, cells in results["baselines"].items():
        lines.append(f"{ctrl:<{width}}" + "".join(
            f"{cells[sc][j]['mean']:>16.3f}" for sc in ("no_payload", "payload", "disturbance")
            for j in JOINTS))
    net = results["network"]
    white = net["whiteness"]
    lines += ["", f"network: final {net['final_neurons']} neurons (max over the runs "
              f"{net['max_neurons']}), residual MSE {net['residual_mse'][0]:.3g}, "
              f"{net['residual_mse'][1]:.3g} (paper 1.27e-4, 1.52e-4); whiteness at level "
              f"{white['level']}: statistic {white['statistic'][0]:.1f}, "
              f"{white['statistic'][1]:.1f}"
              f" vs {white['threshold']:.1f} -> passed {white['passed']}"]
    lines += ["", "Findings:"] + [f"- {text}" for text in results.get("findings", [])]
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
    nn, smc = "NN-SMC", "SMC"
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
        ctrls = ([nn, "EKF-EMRAN SMC"] if scenario == "disturbance"
                 else [nn, smc, "TDE-SMC", "TDE+NN-SMC", "PID"])
        sel = [(c, runs[(c, scenario, seed)]) for c in ctrls if (c, scenario, seed) in runs]
        title = SCENARIO_TITLES[scenario]
        save(_series_figure(sel, tracking, "error [deg]", f"Fig. {fe}: tracking errors, {title}"),
             f"fig{fe:02d}_errors_{scenario}.png", f"Fig. {fe}: tracking errors, {title}")
        save(_series_figure(sel[:2], lambda r: r.u, "u [V]", f"Fig. {fu}: voltages, {title}"),
             f"fig{fu:02d}_voltages_{scenario}.png", f"Fig. {fu}: control voltages, {title}")

    for scenario, number, pair in (("no_payload", 10, (nn, smc)), ("payload", 11, (nn, smc)),
                                   ("disturbance", 14, (nn, "EKF-EMRAN SMC"))):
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


# --------------------------------------------------------------------------- html

def _html_table(header, rows):
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _fmt(cell):
    return f"{cell['mean']:.3f} ± {cell['std']:.3f}"  # escaped with the rest of the cell


def _report_html(results, figures) -> str:
    paper = results["paper"]
    rows3 = []
    for ctrl, cells in {**results["table3"], **results["baselines"]}.items():
        row = [ctrl] + [_fmt(cells[sc][j]) for sc in ("no_payload", "payload") for j in JOINTS]
        rows3.append(row)
        if ctrl in paper["table3"]:
            rows3.append([f"{ctrl} (paper)"] + [f"{paper['table3'][ctrl][sc][j]:.2f}"
                                                for sc in ("no_payload", "payload")
                                                for j in JOINTS])
    for name, r in results["ratios"].items():
        rows3.append([name] + [f"{o:.3f} (paper {p:.3f})" for o, p in zip(r["ours"], r["paper"],
                                                                          strict=True)])
    rows5 = [[c] + [_fmt(cell[j]) for j in JOINTS] for c, cell in results["table5"].items()]
    rows5 += [[f"{c} (paper)"] + [f"{v[j]:.2f}" for j in JOINTS]
              for c, v in paper["table5"].items()]
    t5 = results["table5_ratio"]
    rows5.append(["AEKF/EKF"] + [f"{o:.3f} (paper {p:.3f})" for o, p in zip(t5["ours"], t5["paper"],
                                                                           strict=True)])
    rows5 += [[c] + [_fmt(cells["disturbance"][j]) for j in JOINTS]
              for c, cells in results["baselines"].items()]
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>emran reproduce</title>",
        "<style>body{font-family:sans-serif;max-width:1000px;margin:auto}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #999;padding:3px 8px;"
        "text-align:right}td:first-child{text-align:left}img{max-width:100%}</style></head><body>",
        "<h1>emran reproduce</h1>",
        f"<p>Plant: {html.escape(results['plant'])}; seeds {results['seeds']}; emran "
        f"{html.escape(results['versions']['emran'])}, numpy {results['versions']['numpy']}, "
        f"numba {results['versions']['numba']}. IAE (40) in deg&middot;s over the "
        f"{results['duration']:.0f} s test run, mean &plusmn; std over seeds; the paper's values "
        "come from the real ERICC arm, so compare ratios, not absolutes (PAPER-NOTES 11).</p>",
        "<h2>Table III: tracking, no payload and 2 kg payload</h2>",
        _html_table(["controller", "no payload q2", "q3", "payload q2", "q3"], rows3),
        "<h2>Table V: time-varying voltage disturbance</h2>",
        _html_table(["controller", "q2", "q3"], rows5),
        "<h2>Findings</h2><ul>" + "".join(f"<li>{html.escape(f)}</li>"
                                         for f in results.get("findings", [])) + "</ul>",
        "<h2>Settings</h2><pre>" + html.escape(json.dumps(results["settings"], indent=1))
        + "</pre>",
    ]
    for name, caption in figures:
        parts.append(f"<figure><img src='{name}' alt='{html.escape(caption)}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_outputs(results: dict, runs: dict, out: Path) -> None:
    """Write results.json, the CSV time series, the figures and report.html into ``out``."""
    out = Path(out)
    figures = _figures(results, runs, out)
    results = {**results, "figures": [name for name, _ in figures]}
    write_json(out / "results.json", results, indent=1, allow_nan=False)
    series = out / "timeseries"
    series.mkdir()
    seed = results["seeds"][0]
    for (ctrl, scenario, s), res in runs.items():
        if s == seed and ctrl != "training":
            res.to_csv(series / f"{ctrl.replace(' ', '_')}_{scenario}_seed{s}.csv")
    write_text(out / "report.html", _report_html(results, figures))
