"""``reproduce``: the paper's experiments (section IV) on the simulated arm, in one run.

The protocol, fixed before the results were looked at:

1. **Training (section IV-B).** For each seed, an empty network learns online while the NN-SMC
   itself controls the arm along the training references (other shapes and bounds,
   :func:`emran.trajectory.training_references`), with payloads of 1, 2 and 0 kg, the last
   reference without payload (:data:`TRAINING_PAYLOADS`). One network learns with the AEKF, one
   with the plain EKF, each with the settings of :func:`emran.study.controllers.
   network_config`, chosen on training references by :mod:`emran.experiments.tuning`.
2. **Tests (section IV-C).** Every controller follows the test reference (like Fig. 5) in every
   scenario, with the same plant, reference and sensor-noise seed; the networks start from a copy
   of the trained one and keep learning. ``NN-SMC (cold start)`` starts from an empty network.
3. **Sweeps.** IAE of every controller against the scale of the model errors and against the
   sensor-noise level (no-payload scenario, the first seed).
"""

from __future__ import annotations

import copy
import json
import os
import platform
import tempfile
import time
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

import numpy as np

import emran
from emran.control import PAPER_RHO_S, DelayResidualEstimator
from emran.experiments.findings import findings
from emran.experiments.mechanism import steady_error
from emran.metrics import (
    control_total_variation,
    fraction_inside,
    iae,
    residual_mse,
    whiteness_test,
)
from emran.network import EMRAN
from emran.study import controllers as ctl
from emran.study.closed_loop import DT
from emran.study.controllers import PID_TUNING_SEED, shared_controller
from emran.study.paper_setup import PaperSetup
from emran.study.run import SETTLE_SAMPLES
from emran.study.scenarios import SCENARIOS, Scenario, scaled_uncertainty, sector_bounds
from emran.study.training import TRAINING_PAYLOADS
from emran.trajectory import training_references

__all__ = ["reproduce", "PAPER"]

WHITENESS_LEVEL = 0.005
WHITENESS_LAGS = 20

PAPER = {
    "table3": {
        "NN-SMC": {"no_payload": {"q2": 6.57, "q3": 6.84}, "payload": {"q2": 7.30, "q3": 7.94}},
        "SMC": {"no_payload": {"q2": 8.84, "q3": 9.46}, "payload": {"q2": 12.30, "q3": 13.92}},
        "PID": {"no_payload": {"q2": 14.92, "q3": 15.99}, "payload": {"q2": 18.57, "q3": 21.45}},
    },
    "table5": {"AEKF-EMRAN SMC": {"q2": 8.22, "q3": 8.95},
               "EKF-EMRAN SMC": {"q2": 9.51, "q3": 10.27}},
    "network": {"max_neurons": 12, "residual_mse": [1.27e-4, 1.52e-4], "whiteness_level": 0.005},
    "table2": {"rho_s": PAPER_RHO_S, "g_min": 10.3385, "lambda": [0.92, 0.91], "alpha": 0.95,
               "theta": [0.1624, 0.5019]},
}
TABLE2 = PAPER["table2"]

RESULTS_VERSION = 2
"""results.json's format: 2 made the findings objects and added iae_measured, smc_mechanism."""

TABLE3 = ("NN-SMC", "SMC", "PID")
BASELINES = ("TDE-SMC", "TDE+NN-SMC", "PID (retuned)", "NN-SMC (cold start)", "EKF-EMRAN SMC",
             "NN-SMC, Table II rho_s", "NN-SMC, Table II rho_s, u_n = 0 outside")
"""Beyond the paper's tables: the strongest simple baseline (TDE), the network on its residual,
the PID retuned, a cold start, and the NN-SMC with Table II's sector instead of ours (with the
paper's reaching term, or u_n = 0 outside the sector, PAPER-NOTES 2)."""
NETWORKS = ("AEKF", "EKF", "TDE+AEKF")
"""The networks trained per seed: the NN-SMC's, the EKF-EMRAN's, and the TDE+NN-SMC's (the
AEKF-EMRAN learning the residual n(k) - n(k-1) on top of the time-delay estimate)."""
SWEEP_CONTROLLERS = ("NN-SMC", "TDE-SMC", "SMC", "PID", "PID (retuned)")
SWEEP_LABELS = {"uncertainty": "model-error scale", "noise": "sensor-noise level"}


class _Reproduction(PaperSetup):
    """The paper setup with the reproduction's own controllers (the trained networks)."""

    def controller(self, name: str, scenario: str, networks: dict, seed: int, pid_scale: float):
        """Controller ``name`` for ``scenario``; ``networks`` maps "AEKF"/"EKF"/"TDE+AEKF" to the
        saved trained network, which each run loads afresh (so every test starts from the same
        state)."""
        bounds = self.bounds[scenario]
        if name.startswith("NN-SMC, Table II rho_s"):
            outside = "zero" if name.endswith("u_n = 0 outside") else "paper"
            return ctl.sliding_mode(self.model, bounds, DT, rho_s=PAPER_RHO_S, outside=outside,
                                    estimator=EMRAN.load(networks["AEKF"]))
        estimators = {
            "NN-SMC": lambda: EMRAN.load(networks["AEKF"]),
            "EKF-EMRAN SMC": lambda: EMRAN.load(networks["EKF"]),
            "NN-SMC (cold start)": lambda: ctl.new_network(True, seed),
            "TDE+NN-SMC": lambda: DelayResidualEstimator(EMRAN.load(networks["TDE+AEKF"]),
                                                         ctl.N_OUTPUTS),
        }
        estimator = estimators[name]() if name in estimators else None
        return shared_controller(name, self.model, bounds, self.params.voltage_limit,
                                 estimator, pid_scale)


def _stats(values) -> dict:
    arr = np.asarray(values, dtype=float)
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0}


def _joint_cells(iaes) -> dict:
    """{q2: stats, q3: stats} from a list of (2,) IAE values over seeds."""
    arr = np.asarray(iaes)
    return {"q2": _stats(arr[:, 0]), "q3": _stats(arr[:, 1])}


# ---------------------------------------------------------------- tasks run in worker processes

_EXP: _Reproduction | None = None


def _init_worker(exp: _Reproduction) -> None:
    global _EXP
    _EXP = exp


def _train_task(kind: str, seed: int, folder: str):
    net, neurons = _EXP.train(kind != "EKF", seed, residual=kind == "TDE+AEKF")
    path = Path(folder) / f"seed{seed}-{kind.replace('+', '-')}.npz"
    net.save(path)
    return str(path), neurons


def _pid_task(scale: float):
    """IAE of the PID with Table IV's gains times ``scale`` on the tuning reference."""
    tuning_ref = training_references(PID_TUNING_SEED, n=1, dt=DT, duration=30.0)[0]
    res = _EXP.run(ctl.pid(DT, _EXP.params.voltage_limit, scale), "no_payload", 0,
                   reference=tuning_ref)
    return iae(res.tracking_error, DT) if np.all(np.isfinite(res.q)) else None


def _test_task(name: str, scenario: str, seed: int, networks: dict, pid_scale: float,
               keep: bool):
    controller = _EXP.controller(name, scenario, networks, seed, pid_scale)
    res = _EXP.run(controller, scenario, seed)
    sliding = not name.startswith("PID")
    net = getattr(controller, "estimator", None)
    noise = ({"process": float(net.process_noise),
              "measurement": [float(v) for v in net.measurement_noise]}
             if isinstance(net, EMRAN) else None)
    mechanism = (steady_error(res, np.diag(controller.Lambda), controller.alpha, DT,
                              SETTLE_SAMPLES) if name == "SMC" else None)
    return {"iae": iae(res.tracking_error, DT),
            "iae_measured": iae(res.q_measured - res.q_ref, DT),
            "variation": control_total_variation(res.u),
            "inside": fraction_inside(res.inside, start=SETTLE_SAMPLES) if sliding else None,
            "noise": noise, "mechanism": mechanism, "result": res if keep else None}


def _sweep_task(sweep: str, value: float, seed: int, networks: dict, pid_scale: float):
    base = _EXP.scenarios["no_payload"].uncertainty
    unc = scaled_uncertainty(base, scale=value if sweep == "uncertainty" else 1.0,
                             noise=value if sweep == "noise" else 1.0)
    exp = copy.copy(_EXP)
    exp.scenarios = {**_EXP.scenarios, "sweep": Scenario("sweep", sweep, unc)}
    exp.bounds = {**_EXP.bounds, "sweep": sector_bounds(_EXP.model, unc, DT)}
    out = {}
    for name in SWEEP_CONTROLLERS:
        res = exp.run(exp.controller(name, "sweep", networks, seed, pid_scale), "sweep", seed)
        out[name] = [float(v) for v in iae(res.tracking_error, DT)]
    return out


class _SerialPool:
    """The executor interface, run in this process (``workers=1``)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args):
        future = Future()
        future.set_result(fn(*args))
        return future


def _pool(exp, workers):
    if workers <= 1:
        _init_worker(exp)
        return _SerialPool()
    return ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(exp,))


def reproduce(plant: str = "analytic", n_seeds: int | None = None, quick: bool = False,
              progress=None, workers: int | None = None):
    """Run the paper's experiments; returns ``(results, runs)``.

    ``results`` is the JSON-ready summary (the schema of ``results.json``); ``runs`` maps
    (controller, scenario, seed) to its :class:`emran.sim.SimulationResult` (the first seed's
    runs and every NN-SMC run), plus ("training", "neurons", seed) for Fig. 2. The runs are
    spread over ``workers`` processes (default: one per core, at most 2); every run is seeded,
    so the figures do not depend on the number of workers.
    """
    if plant not in ("analytic", "mujoco"):
        raise ValueError(f"plant: expected 'analytic' or 'mujoco', got {plant!r}")
    n_seeds = (2 if quick else 5) if n_seeds is None else n_seeds
    if isinstance(n_seeds, bool) or not isinstance(n_seeds, int) or n_seeds < 1:
        raise ValueError(f"n_seeds: expected an integer >= 1, got {n_seeds!r}")
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    seeds = list(range(n_seeds))
    started = time.perf_counter()
    exp = _Reproduction(plant, quick)
    sweep_values = {"uncertainty": (0.0, 1.0, 3.0) if quick else (0.0, 0.5, 1.0, 2.0, 4.0),
                    "noise": (0.0, 1.0, 4.0) if quick else (0.0, 0.5, 1.0, 2.0, 4.0)}
    names = TABLE3 + BASELINES
    total = (n_seeds * (len(NETWORKS) + len(SCENARIOS) * len(names)) + len(ctl.PID_GAIN_SCALES)
             + sum(len(v) - (1.0 in v) for v in sweep_values.values()))
    done = 0

    def collect(future, label):
        nonlocal done
        value = future.result()
        done += 1
        if progress is not None:
            progress(done, total, label)
        return value

    with tempfile.TemporaryDirectory() as folder, _pool(exp, workers) as pool:
        # step 1: training, and the PID retuning on a training reference, before any test run
        trained = {(s, kind): pool.submit(_train_task, kind, s, folder)
                   for s in seeds for kind in NETWORKS}
        pid_runs = {scale: pool.submit(_pid_task, scale) for scale in ctl.PID_GAIN_SCALES}
        pid_tried = {scale: collect(f, f"PID retuning, gains x {scale}")
                     for scale, f in pid_runs.items()}
        pid_scale = ctl.best_pid_scale(pid_tried)
        networks, runs = {}, {}
        for (s, kind), f in trained.items():
            path, neurons = collect(f, f"seed {s}: training the {kind}-EMRAN")
            networks.setdefault(s, {})[kind] = path
            if kind == "AEKF":
                runs[("training", "neurons", s)] = _NeuronTrace(neurons)
        # steps 2 and 3: tests and sweeps
        tests = {(name, sc, s): pool.submit(_test_task, name, sc, s, networks[s], pid_scale,
                                            s == seeds[0] or name == "NN-SMC")
                 for s in seeds for sc in SCENARIOS for name in names}
        # the sweeps' unscaled point is the first seed's no-payload test run itself
        sweep_futures = {(sw, v): pool.submit(_sweep_task, sw, v, seeds[0], networks[seeds[0]],
                                              pid_scale)
                         for sw, values in sweep_values.items() for v in values if v != 1.0}
        outcomes = {key: collect(f, f"seed {key[2]}: {key[0]}, {key[1]}")
                    for key, f in tests.items()}
        sweep_out = {key: collect(f, f"sweep {key[0]} = {key[1]}")
                     for key, f in sweep_futures.items()}
    for sw in sweep_values:
        sweep_out[(sw, 1.0)] = {name: [float(v) for v in
                                       outcomes[(name, "no_payload", seeds[0])]["iae"]]
                                for name in SWEEP_CONTROLLERS}

    for key, out in outcomes.items():
        if out["result"] is not None:
            runs[key] = out["result"]
    sweeps = {sw: {"label": SWEEP_LABELS[sw], "scenario": "no_payload", "values": list(values),
                   "iae": {name: [sweep_out[(sw, v)][name] for v in values]
                           for name in SWEEP_CONTROLLERS}}
              for sw, values in sweep_values.items()}
    results = _summarise(exp, seeds, outcomes, runs, sweeps, pid_scale, pid_tried, quick)
    results["findings"] = findings(results)
    results["elapsed_s"] = time.perf_counter() - started
    results["workers"] = workers
    return results, runs


class _NeuronTrace:
    """The neuron count over the training runs, shaped like a result for Fig. 2."""

    def __init__(self, neurons):
        self.n_neurons = neurons
        self.time = np.arange(len(neurons)) * DT


def _summarise(exp, seeds, outcomes, runs, sweeps, pid_scale, pid_tried, quick) -> dict:
    def tables(measure):
        def cells(name, scenario):
            return _joint_cells([outcomes[(name, scenario, s)][measure] for s in seeds])

        return {
            "table3": {name: {sc: cells(name, sc) for sc in ("no_payload", "payload")}
                       for name in TABLE3},
            "table5": {"AEKF-EMRAN SMC": cells("NN-SMC", "disturbance"),
                       "EKF-EMRAN SMC": cells("EKF-EMRAN SMC", "disturbance")},
            "baselines": {name: {sc: cells(name, sc) for sc in SCENARIOS}
                          for name in BASELINES if name != "EKF-EMRAN SMC"},
        }

    true_tables, measured = tables("iae"), tables("iae_measured")
    names = sorted({key[0] for key in outcomes}, key=(TABLE3 + BASELINES).index)
    variation = {f"{name}/{sc}": _joint_cells([outcomes[(name, sc, s)]["variation"]
                                               for s in seeds])
                 for name in names for sc in SCENARIOS}
    inside = {f"{name}/{sc}": float(np.mean([outcomes[(name, sc, s)]["inside"] for s in seeds]))
              for name in names for sc in SCENARIOS if not name.startswith("PID")}
    ratios, payload_growth, table5_ratio = _paper_ratios(measured)
    true_ratios, true_growth, true_t5 = _paper_ratios(true_tables)
    mechanism = [outcomes[("SMC", "payload", s)]["mechanism"] for s in seeds]
    smc_mechanism = {key: (mechanism[0][key] if key == "window_s" else
                           [float(v) for v in np.mean([m[key] for m in mechanism], axis=0)])
                     for key in mechanism[0]}
    smc_mechanism.update(scenario="payload", lambdas=list(TABLE2["lambda"]),
                         alpha=TABLE2["alpha"], dt=DT)

    nn_runs = [res for (name, _, _), res in runs.items() if name == "NN-SMC"]
    first = runs[("NN-SMC", "no_payload", seeds[0])]
    residuals = first.residuals[SETTLE_SAMPLES:]
    white = [whiteness_test(residuals[:, j], lags=WHITENESS_LAGS, level=WHITENESS_LEVEL)
             for j in range(2)]
    network = {
        "max_neurons": int(max(res.n_neurons.max() for res in nn_runs)),
        "final_neurons": int(first.n_neurons[-1]),
        "residual_mse": [float(v) for v in residual_mse(residuals)],
        "whiteness": {"level": WHITENESS_LEVEL, "lags": WHITENESS_LAGS,
                      "statistic": [float(w.statistic) for w in white],
                      "threshold": float(white[0].threshold),
                      "passed": [bool(w.passed) for w in white]},
        "config": network_config_json(),
        "ekf_config": network_config_json(adaptive=False),
        "aekf_noise_disturbance": outcomes[("NN-SMC", "disturbance", seeds[0])]["noise"],
        "ekf_noise_disturbance": outcomes[("EKF-EMRAN SMC", "disturbance", seeds[0])]["noise"],
    }
    sector = {
        "rho_s": float(exp.bounds["no_payload"].rho_s),
        "rho_s_per_scenario": {sc: float(b.rho_s) for sc, b in exp.bounds.items()},
        "paper_rho_s": PAPER_RHO_S,
        "g_min_per_scenario": {sc: float(b.g_min) for sc, b in exp.bounds.items()},
        "voltage_limit": float(exp.params.voltage_limit),
        # (32) rho_f + rho_g sqrt(n) U_M = rho_s g_min: the bounded uncertainty as a share of
        # the authority g_min U_M is rho_s / U_M, for our arm and for Table II's (same U_M)
        "uncertainty_fraction": {sc: float(b.rho_s / exp.params.voltage_limit)
                                 for sc, b in exp.bounds.items()},
        "paper_uncertainty_fraction": PAPER_RHO_S / exp.params.voltage_limit,
        "fraction_inside": inside,
    }
    return {
        "version": RESULTS_VERSION,
        "plant": exp.plant_kind,
        "seeds": seeds,
        "quick": quick,
        "duration": exp.reference.n_samples * DT,
        "units": {"iae": "deg*s", "control_total_variation": "V", "residual_mse": "(rad/s)^2",
                  "rho_s": "V"},
        **true_tables,
        "iae_measured": measured,
        "ratios": ratios,
        "payload_growth": payload_growth,
        "table5_ratio": table5_ratio,
        "true_position_ratios": {"ratios": true_ratios, "payload_growth": true_growth,
                                 "table5_ratio": true_t5},
        "smc_mechanism": smc_mechanism,
        "control_total_variation": variation,
        "sector": sector,
        "network": network,
        "sweeps": sweeps,
        "paper": {"table3": PAPER["table3"], "table5": PAPER["table5"],
                  "network": PAPER["network"], "table2": PAPER["table2"]},
        "settings": {
            "dt": DT, "arm": "ArmParameters.ericc_like()",
            "scenarios": {name: repr(sc.uncertainty) for name, sc in exp.scenarios.items()},
            "sector_bounds": {name: repr(b) for name, b in exp.bounds.items()},
            "training": {"references": exp.n_training, "duration_s": exp.training_duration,
                         "payloads_kg": list(TRAINING_PAYLOADS)},
            "pid_retuned_scale": pid_scale,
            "pid_retuning_iae": {str(k): None if v is None else [float(x) for x in v]
                                 for k, v in pid_tried.items()},
        },
        "versions": {"emran": emran.__version__, "numpy": np.__version__,
                     "numba": _version("numba"), "mujoco": _version("mujoco"),
                     "python": platform.python_version()},
    }


def _paper_ratios(tables: dict):
    """The ratios the paper's claims rest on, from ``tables`` (table3, table5 of one IAE
    measure): NN-SMC/SMC and PID/NN-SMC per Table III cell, the NN-SMC's payload growth per
    joint and AEKF/EKF per joint, each {"ours", "paper"}."""
    t3, t5 = tables["table3"], tables["table5"]

    def ours(name):
        return [t3[name][sc][j]["mean"] for sc in ("no_payload", "payload") for j in ("q2", "q3")]

    def paper(name):
        return [PAPER["table3"][name][sc][j] for sc in ("no_payload", "payload")
                for j in ("q2", "q3")]

    def per_cell(a, b):
        return [x / y for x, y in zip(a, b, strict=True)]

    ratios = {"NN-SMC / SMC": {"ours": per_cell(ours("NN-SMC"), ours("SMC")),
                               "paper": per_cell(paper("NN-SMC"), paper("SMC"))},
              "PID / NN-SMC": {"ours": per_cell(ours("PID"), ours("NN-SMC")),
                               "paper": per_cell(paper("PID"), paper("NN-SMC"))}}
    # growth of the NN-SMC's IAE from no payload to payload, per joint
    growth = {side: [x - 1 for x in per_cell(values[2:], values[:2])]
              for side, values in (("ours", ours("NN-SMC")), ("paper", paper("NN-SMC")))}
    table5 = {"ours": [t5["AEKF-EMRAN SMC"][j]["mean"] / t5["EKF-EMRAN SMC"][j]["mean"]
                       for j in ("q2", "q3")],
              "paper": [PAPER["table5"]["AEKF-EMRAN SMC"][j] / PAPER["table5"]["EKF-EMRAN SMC"][j]
                        for j in ("q2", "q3")]}
    return ratios, growth, table5


def network_config_json(adaptive: bool = True):
    return json.loads(ctl.network_config(adaptive).to_json())


def _version(module):
    try:
        return __import__(module).__version__
    except ImportError:
        return None
