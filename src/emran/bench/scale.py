"""Scale: the same data times 1e-3, 1 and 1e3 (issue 25, part 2; PAPER-NOTES 29).

Inputs and targets are multiplied by the same factor; the score is the normalised test MSE
(the MSE over the test targets' variance, so a learner that does not care about units scores
the same at every factor). Learners: ``EMRANConfig.online()`` alone, and behind
:class:`~emran.network.Standardized` (its warm-up statistics); on the SARCOS file in recorded
order, ``EMRANConfig.trajectory()`` behind ``Standardized`` with the training rows' ranges
declared, one net per joint (what a user who knows their arm's ranges writes). The target: the
scores at the three factors within 10 % of each other.
"""

from __future__ import annotations

import math

import numpy as np

from emran.bench import datasets
from emran.bench._timing import Section, markdown_table
from emran.bench.robot_data import Nets, held_out, normalised_mse
from emran.network import EMRAN, EMRANConfig, Standardized

__all__ = ["FACTORS", "TOLERANCE", "run", "spread"]

FACTORS = (1e-3, 1.0, 1e3)
TOLERANCE = 0.10  # issue 25: the same normalised accuracy within 10 % at every factor


def spread(scores) -> float:
    """max / min - 1 of a row's scores (inf if any failed): 0 is scale-free."""
    if not all(math.isfinite(s) and s > 0 for s in scores):
        return math.inf
    return max(scores) / min(scores) - 1.0


def _spread_cell(s):
    if not math.isfinite(s):
        return "failed"
    return f"{100 * s:.1f} %" if s < 1.0 else f"max {s + 1:.3g}x min"


def _problems(quick):
    """(name, X, Y, X_test, Y_test, order) of each problem; order names a stream's order
    where the name does not."""
    out = []
    sizes = dict(hermite=(500, 300), sysid=(1000, 300)) if quick else \
        dict(hermite=(2000, 1000), sysid=(5000, 1000))
    for p in (datasets.hermite_problem(*sizes["hermite"]),
              datasets.system_identification_problem(*sizes["sysid"])):
        out.append((p.name, p.X, p.Y.reshape(len(p.Y), -1), p.X_test,
                    p.Y_test.reshape(len(p.Y_test), -1), None))
    try:
        p = datasets.abalone(None, 3000, seed=0)
        out.append((p.name, p.X, p.Y.reshape(len(p.Y), -1), p.X_test,
                    p.Y_test.reshape(len(p.Y_test), -1), None))
    except FileNotFoundError:
        pass
    try:
        X, Y = datasets.sarcos()
    except FileNotFoundError:
        X = None
    if X is not None:
        rows = 1500 if quick else X.shape[0]
        s = held_out("SARCOS (real 7-joint arm)", X[:rows], Y[:rows])  # as in "Robot data"
        out.append((s.name, s.X, s.Y, s.X_test, s.Y_test, "recorded order"))
    return out


def _learners(X, Y):
    """(label, make(factor)) of every learner run on a problem of training rows X, Y."""
    m, n = X.shape[1], Y.shape[1]

    def online(_):
        return EMRAN(m, n, EMRANConfig.online(), seed=0)

    def standardised(_):
        return Standardized(EMRAN(m, n, EMRANConfig.online(), seed=0))

    out = [("online()", online), ("Standardized(online())", standardised)]
    if n > 1:  # the robot stream: the trajectory preset, one net per joint, ranges declared
        def trajectory(factor):
            x_range = factor * np.stack([X.min(axis=0), X.max(axis=0)])
            return Nets([Standardized(
                EMRAN(m, 1, EMRANConfig.trajectory(), seed=j), x_range=x_range,
                y_range=factor * np.stack([Y[:, j : j + 1].min(axis=0),
                                           Y[:, j : j + 1].max(axis=0)])) for j in range(n)])
        out.append(("Standardized(trajectory()), declared ranges, per joint", trajectory))
    return out


def run(quick=False, peers=True, progress=None):
    """Every learner of every problem at every factor of :data:`FACTORS`."""
    rows, data, verdict = [], {}, []
    for name, X, Y, X_test, Y_test, order in _problems(quick):
        for label, make in _learners(X, Y):
            scores = []
            for c in FACTORS:
                if progress is not None:
                    progress(0, 1, f"{name}: {label} x{c:g}")
                model = make(c)
                try:
                    model.learn_many(c * X, c * Y)
                    scores.append(normalised_mse(model.predict_many(c * X_test), c * Y_test))
                except (ValueError, ArithmeticError, np.linalg.LinAlgError):
                    scores.append(math.inf)
            s = spread(scores)
            data.setdefault(name, {})[label] = {"order": order, "nmse": dict(zip(
                (f"{c:g}" for c in FACTORS), scores, strict=True)), "spread": s}
            rows.append([name if order is None else f"{name}, {order}", label,
                         *(f"{v:.3g}" for v in scores), _spread_cell(s),
                         "yes" if s <= TOLERANCE else "no"])
    wrapped = [(p, label, v) for p, by in data.items() for label, v in by.items()
               if label.startswith("Standardized")]
    alone = [(p, v) for p, by in data.items() for label, v in by.items() if label == "online()"]
    met = sum(v["spread"] <= TOLERANCE for _, _, v in wrapped)
    verdict.append(
        f"- Behind `Standardized`, **{met} of {len(wrapped)}** rows give the same normalised "
        f"test MSE within {100 * TOLERANCE:.0f} % at x1e-3, x1 and x1e3 (target: every one): "
        f"**{'met' if met == len(wrapped) else 'missed'}**.")
    worst = max(alone, key=lambda pv: pv[1]["spread"], default=None)
    if worst is not None:
        s = worst[1]["spread"]
        verdict.append(
            f"- `online()` alone is not scale-free: its widest spread is on {worst[0]} ("
            f"{'a failed or diverged factor' if not math.isfinite(s) else _spread_cell(s)}); "
            "its thresholds and R(0) assume data of about unit scale (PAPER-NOTES 29).")
    text = [
        "Normalised test MSE (MSE over the test targets' variance) with inputs and targets "
        "multiplied by the same factor; one pass over the training rows (SARCOS: its rows in "
        "recorded order, every fifth held out, as in \"Robot data\"). `Standardized` uses its "
        "warm-up statistics, or the declared ranges (the training rows' min and max, times "
        "the factor).", "",
        markdown_table(["problem", "learner", *(f"x {c:g}" for c in FACTORS), "spread",
                        f"within {100 * TOLERANCE:.0f} %"], rows), "", *verdict]
    return Section("Scale", "\n".join(text), data)
