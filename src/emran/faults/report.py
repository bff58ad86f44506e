"""What ``emran faults`` writes: ``faults.json`` and ``faults.html``, both whole, and the text
tables; the findings are computed from the measured table, unfavourable results first."""

from __future__ import annotations

import html
from pathlib import Path

from emran.files import write_json, write_text

__all__ = ["README_END", "README_START", "findings", "markdown_tables", "readme_section",
           "survival_table", "write_faults"]

NO_EFFECT = 0.01
"""A fault that changes no controller's IAE by more than 1 % is reported as without effect."""
COLUMNS = ("controller", "IAE during", "clean", "IAE after", "clean", "return [s]",
           "non-finite u", "max |u| [V]", "neurons", "survived")


def _failure(cell: dict) -> str:
    """Why a cell did not survive, in words."""
    if cell["non_finite_u"]:
        return f"{cell['non_finite_u']} non-finite voltages"
    if cell["max_abs_u"] is None or cell["max_abs_u"] > cell["voltage_limit"]:
        return "voltages beyond U_M"
    if not cell["in_workspace"]:
        return "the arm left its workspace"
    return "the error did not return to its pre-fault band"


def _ratio(cell: dict) -> float:
    """IAE during and after the fault over the fault-free run's on the same samples."""
    faulted = cell["iae_during"] + (cell["iae_after"] or 0.0)
    clean = cell["iae_during_clean"] + (cell["iae_after_clean"] or 0.0)
    return faulted / clean if clean > 0.0 else (1.0 if faulted == 0.0 else float("inf"))


def _degradation(kind: str, row: dict, names) -> str:
    ratios = {name: _ratio(row[name]) for name in names}
    if all(abs(r - 1.0) < NO_EFFECT for r in ratios.values()):
        return (f"{kind}: no effect (every controller's IAE within {100 * NO_EFFECT:.0f} % of its "
                f"fault-free run's).")
    worst, best = max(ratios, key=ratios.get), min(ratios, key=ratios.get)
    return (f"{kind}: IAE during and after the fault is {ratios[worst]:.2f} x the fault-free "
            f"run's for {worst} (the most affected), {ratios[best]:.2f} x for {best} (the "
            f"least).")


def findings(results: dict) -> list[str]:
    """Sentences computed from ``results["table"]``: first the controllers ranked by how many
    faults they survive (fewest first), then per fault the most and least affected, who did not
    survive and why, and the slowest return among the survivors."""
    table, names = results["table"], results["controllers"]
    kinds = list(table)
    survived = {name: [kind for kind in kinds if table[kind][name]["survived"]]
                for name in names}
    lines = []
    for name in sorted(names, key=lambda n: (len(survived[n]), n)):
        lost = [kind for kind in kinds if kind not in survived[name]]
        tail = f"; not: {', '.join(lost)}" if lost else ""
        lines.append(f"{name} survives {len(survived[name])} of {len(kinds)} faults{tail}.")
    total_bad = sum(cell["non_finite_u"] for row in table.values() for cell in row.values())
    worst_u = max((cell["max_abs_u"] or 0.0) for row in table.values() for cell in row.values())
    limit = results["settings"]["voltage_limit"]
    lines.append(f"Non-finite voltages over every run: {total_bad}; the largest |u| was "
                 f"{worst_u:.2f} V against U_M = {limit:.2f} V.")
    for kind in kinds:
        row = table[kind]
        lines.append(_degradation(kind, row, names))
        lost = [f"{name} ({_failure(row[name])})" for name in names if not row[name]["survived"]]
        if lost:
            lines.append(f"{kind}: not survived by {', '.join(lost)}.")
        times = {name: row[name]["recovery_s"] for name in names if row[name]["survived"]}
        if times and len(set(times.values())) == 1:
            lines.append(f"{kind}: every survivor returned to its band in "
                         f"{next(iter(times.values())):.2f} s.")
        elif times:
            slowest = max(times, key=times.get)
            fastest = min(times, key=times.get)
            lines.append(f"{kind}: of the survivors {slowest} took longest to return to its band "
                         f"({times[slowest]:.2f} s), {fastest} the shortest "
                         f"({times[fastest]:.2f} s).")
    return lines


def _fmt(value, digits=2) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if isinstance(value, int):
        return str(value)
    return f"{value:.{digits}f}"


def _row(name: str, cell: dict) -> list[str]:
    return [name, _fmt(cell["iae_during"], 3), _fmt(cell["iae_during_clean"], 3),
            _fmt(cell["iae_after"], 3), _fmt(cell["iae_after_clean"], 3),
            "never" if cell["recovery_s"] is None else _fmt(cell["recovery_s"]),
            _fmt(cell["non_finite_u"]), _fmt(cell["max_abs_u"]), _fmt(cell["neurons"]),
            _fmt(cell["survived"])]


def markdown_tables(results: dict) -> str:
    """One Markdown table per fault (IAE in deg s, summed over the joints; "clean": the same
    controller's fault-free run over the same samples)."""
    parts = []
    for kind, row in results["table"].items():
        spec = results["faults"][kind]
        parts.append(f"### {kind}: {spec['what']} ({spec['start_s']:.2f}-{spec['stop_s']:.2f} s)")
        parts.append("")
        # a "|" inside a cell ("max |u|") must be escaped, or the row has more cells
        parts.append("| " + " | ".join(c.replace("|", "\\|") for c in COLUMNS) + " |")
        parts.append("|" + "---|" * len(COLUMNS))
        for name in results["controllers"]:
            parts.append("| " + " | ".join(_row(name, row[name])) + " |")
        parts.append("")
    return "\n".join(parts)


def survival_table(results: dict) -> str:
    """Markdown: a row per controller, a column per fault; a cell is the IAE during and after
    the fault over the fault-free run's (x), or "lost" where it did not survive (the findings
    say why)."""
    kinds, table = list(results["table"]), results["table"]
    lines = ["| controller | " + " | ".join(kinds) + " |", "|---|" + "---|" * len(kinds)]
    for name in results["controllers"]:
        cells = [f"{_ratio(table[kind][name]):.2f} x" if table[kind][name]["survived"]
                 else "**lost**" for kind in kinds]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


README_START = "<!-- faults:start (generated by `emran faults --readme`; do not edit) -->"
README_END = "<!-- faults:end -->"


def readme_section(results: dict, source: str = "docs/results/faults/faults.json") -> str:
    """The README's faults section, every figure from ``results`` (the committed run)."""
    s = results["settings"]
    ranking = [line for line in results["findings"] if " survives " in line
               or " not survived by " in line or line.startswith("Non-finite")]
    return "\n".join([
        README_START, "",
        f"From the committed run `{source}` (`emran faults"
        f"{' --quick' if results['quick'] else ''}`, the {results['robot']} arm, "
        f"{s['duration_s']} s runs, each fault at "
        f"{s['fault_start_s']} s; `{source.rsplit('/', 1)[0]}/faults.html` has a table per "
        "fault). IAE during and after each fault over the same controller's fault-free run:", "",
        survival_table(results), "", *(f"- {line}" for line in ranking), "", README_END])


def _html(results: dict) -> str:
    esc = html.escape
    s = results["settings"]
    parts = ["<!doctype html><html><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             "<title>emran faults</title>",
             "<style>body{font-family:sans-serif;max-width:70em;margin:auto;padding:0 1em}"
             "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;"
             "text-align:right}td:first-child{text-align:left}.no{background:#fdd}"
             ".scroll{overflow-x:auto}</style>",
             "</head><body>", f"<h1>Faults survived: {esc(results['robot'])} arm"
             f"{' (quick)' if results['quick'] else ''}</h1>", "<h2>Summary</h2><ul>"]
    parts += [f"<li>{esc(line)}</li>" for line in results["findings"]]
    parts.append("</ul>")
    parts.append(f"<p>Each fault starts at {s['fault_start_s']} s of a {s['duration_s']} s run; "
                 f"IAE in deg s summed over the joints, during the fault and over "
                 f"{s['horizon_after_s']} s after it, beside the same controller's fault-free "
                 f"run (clean). Return: s until the error stays for {s['stay_in_band_s']} s in "
                 f"its pre-fault band. Plant seed {s['plant_seed']}, training seed "
                 f"{s['training_seed']}.</p>")
    for kind, row in results["table"].items():
        spec = results["faults"][kind]
        parts.append(f"<h2>{esc(kind)}</h2><p>{esc(spec['what'])} "
                     f"({spec['start_s']:.2f}-{spec['stop_s']:.2f} s)</p>"
                     "<div class='scroll'><table><tr>"
                     + "".join(f"<th>{esc(c)}</th>" for c in COLUMNS) + "</tr>")
        for name in results["controllers"]:
            cls = "" if row[name]["survived"] else " class='no'"
            parts.append(f"<tr{cls}>" + "".join(f"<td>{esc(v)}</td>" for v in
                                                _row(name, row[name])) + "</tr>")
        parts.append("</table></div>")
    parts.append(f"<p>versions: {esc(str(results['versions']))}; "
                 f"{results['elapsed_s']:.0f} s.</p></body></html>")
    return "\n".join(parts)


def write_faults(results: dict, out: str | Path) -> dict:
    """Add the findings, then write ``faults.json`` and ``faults.html`` into ``out`` (created if
    needed), each whole; returns the results with their findings."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = {**results, "findings": findings(results)}
    write_json(out / "faults.json", results, indent=1, allow_nan=False)
    write_text(out / "faults.html", _html(results))
    return results
