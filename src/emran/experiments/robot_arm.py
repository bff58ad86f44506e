"""The paper's experiments on any n-joint Robot (``emran reproduce --robot NAME``): every
controller of :data:`emran.study.robot_setup.CONTROLLERS` in the three scenarios over seeds, on
the fixed parts of :class:`emran.study.robot_setup.RobotSetup`, and the report and findings
computed from the results.
"""

from __future__ import annotations

import platform
import time

import numpy as np

import emran
from emran.files import null_non_finite, write_json, write_text
from emran.metrics import iae
from emran.study.closed_loop import DT
from emran.study.names import NN_SMC, SMC, TDE_NN_SMC, TDE_SMC
from emran.study.robot_setup import CONTROLLERS, SCENARIOS, RobotSetup

__all__ = ["reproduce_robot", "robot_findings", "robot_report", "write_robot_outputs"]


def robot_findings(results):
    """Sentences computed from the results, unfavourable cells first: where the network pays off
    against the time-delay estimate (NN-SMC and TDE+NN-SMC against TDE-SMC) and where cancelling
    an estimate pays off against none (NN-SMC against SMC), then the best and worst controller of
    each scenario (mean IAE over joints) and the best per joint."""
    mean = {sc: {name: float(np.mean(cell["mean"])) for name, cell in results["iae"][sc].items()}
            for sc in SCENARIOS}
    unfavourable, favourable = [], []
    pairs = ((NN_SMC, TDE_SMC, "the network against the one-sample delay estimate"),
             (TDE_NN_SMC, TDE_SMC, "the network on the delay estimate's residual"),
             (NN_SMC, SMC, "an estimate in the sector against none"))
    for ours, rival, what in pairs:
        if ours not in mean[SCENARIOS[0]]:
            continue
        for sc in SCENARIOS:
            ratio = mean[sc][ours] / mean[sc][rival]
            text = (f"{sc}: {ours} / {rival} = {ratio:.3f} ({mean[sc][ours]:.3g} against "
                    f"{mean[sc][rival]:.3g} deg*s): {what} "
                    + ("pays off" if ratio < 1.0 else "does not pay off"))
            (favourable if ratio < 1.0 else unfavourable).append(text)
    lines = [f"- {t}" for t in unfavourable + favourable]
    for sc in SCENARIOS:
        ranked = sorted(mean[sc], key=mean[sc].get)
        lines.append(f"- {sc}: best {ranked[0]} ({mean[sc][ranked[0]]:.3g} deg*s), then "
                     f"{ranked[1]} ({mean[sc][ranked[1]]:.3g}); worst {ranked[-1]} "
                     f"({mean[sc][ranked[-1]]:.3g} deg*s)")
        cells = results["iae"][sc]
        best = [min(cells, key=lambda name, j=j: cells[name]["mean"][j])
                for j in range(len(results["joints"]))]
        lines.append("  - best per joint: " + ", ".join(
            f"{joint} {name}" for joint, name in zip(results["joints"], best, strict=True)))
    return lines


def _stats(values):
    arr = np.asarray(values, dtype=float)
    return {"mean": arr.mean(axis=0).tolist(),
            "std": (arr.std(axis=0, ddof=1) if len(arr) > 1 else np.zeros(arr.shape[1])).tolist()}


def reproduce_robot(robot, quick=False, n_seeds=None, controllers=CONTROLLERS, progress=None):
    """Run the scenarios x controllers x seeds on ``robot``; returns the JSON-ready results.

    Each seed trains its networks first (training references of that seed), then every controller
    follows the test reference in every scenario with the sensor noise of that seed.
    """
    started = time.perf_counter()
    exp = RobotSetup(robot, quick)
    n_seeds = (1 if quick else 3) if n_seeds is None else n_seeds
    if isinstance(n_seeds, bool) or not isinstance(n_seeds, int) or n_seeds < 1:
        raise ValueError(f"n_seeds must be an integer >= 1, got {n_seeds!r}")
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown:
        raise ValueError(f"controllers must be among {CONTROLLERS}, unknown: {unknown}")
    seeds = list(range(n_seeds))
    cells = {sc: {name: [] for name in controllers} for sc in SCENARIOS}
    neurons = {sc: [] for sc in SCENARIOS}
    total = n_seeds * (2 + len(SCENARIOS) * len(controllers))
    done = 0

    def tick(label):
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, label)

    for seed in seeds:
        networks = {"AEKF": exp.train(seed)}
        tick(f"seed {seed}: training the AEKF-EMRAN")
        networks["TDE+AEKF"] = exp.train(seed, residual=True)
        tick(f"seed {seed}: training the TDE+AEKF-EMRAN")
        for sc in SCENARIOS:
            for name in controllers:
                res = exp.run(exp.controller(name, sc, networks, seed), sc, seed)
                error = res.tracking_error
                value = iae(error, DT) if np.all(np.isfinite(error)) else np.full(exp.n, np.nan)
                cells[sc][name].append(np.atleast_1d(value))
                if name == NN_SMC:
                    neurons[sc].append(int(res.n_neurons.max()))
                tick(f"seed {seed}: {name}, {sc}")
    robot_ = exp.robot
    results = {
        "robot": robot_.name, "joints": list(robot_.joints), "actuation": robot_.kind,
        "source": robot_.source, "quick": quick, "seeds": seeds,
        "controllers": list(controllers),
        "payload_kg": exp.scenarios["payload"].payload_mass,
        "sectors": {sc: {"rho_s": b.rho_s, "g_min": b.g_min, "rho_f": b.rho_f, "rho_g": b.rho_g}
                    for sc, b in exp.bounds.items()},
        "iae": {sc: {name: _stats(v) for name, v in cells[sc].items()} for sc in SCENARIOS},
        "nn_smc_max_neurons": neurons,
        "versions": {"emran": emran.__version__, "numpy": np.__version__,
                     "python": platform.python_version()},
        "elapsed_s": time.perf_counter() - started,
    }
    if NN_SMC in controllers and TDE_SMC in controllers and SMC in controllers:
        results["findings"] = robot_findings(results)
    return results


def robot_report(results):
    """The markdown report: one table per scenario (IAE per joint, deg*s), then the findings."""
    joints = results["joints"]
    lines = [f"# emran reproduce --robot {results['robot']}", "",
             f"{len(joints)} joints, {results['actuation']} actuation; {results['source']}.",
             f"Seeds {results['seeds']}{' (quick)' if results['quick'] else ''}; payload "
             f"{results['payload_kg']:g} kg at the flange. IAE (40) in deg*s, mean over seeds.",
             ""]
    for sc in SCENARIOS:
        lines += [f"## {sc}", "", "| controller | " + " | ".join(joints) + " | mean |",
                  "|---|" + "---|" * (len(joints) + 1)]
        for name, cell in results["iae"][sc].items():
            values = cell["mean"]
            lines.append(f"| {name} | " + " | ".join(f"{v:.3g}" for v in values)
                         + f" | {np.mean(values):.3g} |")
        lines.append("")
    if "findings" in results:
        lines += ["## Findings", ""] + results["findings"] + [""]
    return "\n".join(lines)


def write_robot_outputs(results, folder):
    """``results.json`` (non-finite figures as null) and ``report.md`` into ``folder``, each
    written whole; returns the report's text."""
    from pathlib import Path

    folder = Path(folder)
    report = robot_report(results)
    write_json(folder / "results.json", null_non_finite(results), indent=1, allow_nan=False)
    write_text(folder / "report.md", report)
    return report
