"""``reproduce``: the paper's experiments (section IV) on the simulated arm, in one run.

The protocol, fixed before the results were looked at:

1. **Training (section IV-B).** For each seed, an empty network learns online while the
   controller that uses it drives the arm along the training references (other shapes and
   bounds, :func:`emran.trajectory.training_references`), without payload
   (:data:`emran.study.training.TRAINING_PAYLOADS`). One network learns with the AEKF
   (NN-SMC), one with the plain EKF (EKF-EMRAN SMC), one the time-delay estimate's residual
   (TDE+NN-SMC).
2. **Tests (section IV-C).** Every controller follows the test reference (like Fig. 5) in every
   scenario, with the same plant, reference and sensor-noise seed; the networks start from a copy
   of the trained one and keep learning. ``NN-SMC (cold start)`` starts from an empty network.
3. **Two tables**: steps 1-2 with the paper's settings (Tables I, II, IV as printed, the sector
   computed from our arm), and with every controller tuned by :mod:`emran.experiments.tuning`
   with the same budget (the shipped settings, or ``settings``).
4. **Sweeps.** IAE against the scale of the model errors and against the sensor-noise level
   (paper settings, no-payload scenario, the first seed).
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
from emran.control import PAPER_RHO_S, PAPER_TABLE2
from emran.experiments.findings import findings
from emran.experiments.mechanism import steady_error
from emran.export.deployable import DESIGN_SCENARIO
from emran.metrics import (
    control_total_variation,
    fraction_inside,
    iae,
    residual_mse,
    whiteness_test,
)
from emran.network import EMRAN
from emran.provenance import provenance
from emran.sim import network_of
from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT
from emran.study.names import (
    AEKF_EMRAN_SMC,
    BOUNDARY_LAYER_SMC,
    COMPUTED_TORQUE,
    EKF_EMRAN_SMC,
    NN_SMC,
    NN_SMC_COLD,
    PID,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
)
from emran.study.paper_setup import PaperSetup
from emran.study.run import SETTLE_SAMPLES
from emran.study.scenarios import SCENARIOS, Scenario, scaled_uncertainty, sector_bounds
from emran.study.settings import controller_settings, network_config_of
from emran.study.settings import shipped as shipped_settings
from emran.study.training import TRAINING_PAYLOADS
from emran.workers import end_with_parent

__all__ = ["reproduce", "PAPER"]

WHITENESS_LEVEL = 0.005
WHITENESS_LAGS = 20
PAPER = {
    "table3": {
        NN_SMC: {"no_payload": {"q2": 6.57, "q3": 6.84}, "payload": {"q2": 7.30, "q3": 7.94}},
        SMC: {"no_payload": {"q2": 8.84, "q3": 9.46}, "payload": {"q2": 12.30, "q3": 13.92}},
        PID: {"no_payload": {"q2": 14.92, "q3": 15.99}, "payload": {"q2": 18.57, "q3": 21.45}},
    },
    "table5": {AEKF_EMRAN_SMC: {"q2": 8.22, "q3": 8.95},
               EKF_EMRAN_SMC: {"q2": 9.51, "q3": 10.27}},
    "network": {"max_neurons": 12, "residual_mse": [1.27e-4, 1.52e-4], "whiteness_level": 0.005},
    "table2": {"rho_s": PAPER_RHO_S, "g_min": 10.3385, "lambda": list(PAPER_TABLE2["lambda_"]),
               "alpha": PAPER_TABLE2["alpha"], "theta": list(PAPER_TABLE2["theta"])},
}
TABLE2 = PAPER["table2"]

RESULTS_VERSION = 2
"""results.json's format: 2 made the findings objects and added iae_measured, smc_mechanism."""

TABLE3 = (NN_SMC, SMC, PID)
BASELINES = (TDE_SMC, TDE_NN_SMC, NN_SMC_COLD, EKF_EMRAN_SMC,
             "NN-SMC, Table II rho_s", "NN-SMC, Table II rho_s, u_n = 0 outside")
"""Beyond the paper's tables, with the paper's settings: the strongest simple baseline (TDE),
the network on its residual, a cold start, and the NN-SMC with Table II's sector instead of ours
(with the paper's reaching term, or u_n = 0 outside the sector, PAPER-NOTES 2)."""
TUNED_BASELINES = (TDE_SMC, TDE_NN_SMC, NN_SMC_COLD, EKF_EMRAN_SMC,
                   BOUNDARY_LAYER_SMC, COMPUTED_TORQUE)
"""The equal-budget table: every controller the tuner tunes, and the cold start."""
PASSES = {"paper": BASELINES, "tuned": TUNED_BASELINES}
"""The two tables: the paper's settings (Tables I, II, IV as printed, our arm's computed
sector) and every controller tuned with the same budget (:mod:`emran.experiments.tuning`)."""
SETTINGS_OF = {NN_SMC_COLD: NN_SMC, "NN-SMC, Table II rho_s": NN_SMC,
               "NN-SMC, Table II rho_s, u_n = 0 outside": NN_SMC}
"""The controllers that run with another controller's settings."""
NETWORKS = {"AEKF": NN_SMC, "EKF": EKF_EMRAN_SMC, "TDE+AEKF": TDE_NN_SMC}
"""The networks trained per seed and the controller whose settings each takes: the NN-SMC's,
the EKF-EMRAN's, and the TDE+NN-SMC's (the AEKF-EMRAN learning the residual n(k) - n(k-1) on
top of the time-delay estimate)."""
SWEEP_CONTROLLERS = (NN_SMC, TDE_SMC, SMC, PID)
SWEEP_LABELS = {"uncertainty": "model-error scale", "noise": "sensor-noise level"}
class _Reproduction(PaperSetup):
    """The paper setup with the reproduction's own controllers (the trained networks)."""

    def controller(self, name: str, scenario: str, networks: dict, seed: int):
        """Controller ``name`` for ``scenario`` with this setup's settings; ``networks`` maps
        "AEKF"/"EKF"/"TDE+AEKF" to the saved trained network, which each run loads afresh (so
        every test starts from the same state)."""
        settings = self.settings[SETTINGS_OF.get(name, name)]
        options = {}
        if name.startswith("NN-SMC, Table II rho_s"):
            options = {"rho_s": PAPER_RHO_S,
                       "outside": "zero" if name.endswith("u_n = 0 outside") else "paper"}
        estimators = {
            NN_SMC: lambda: EMRAN.load(networks["AEKF"]),
            "NN-SMC, Table II rho_s": lambda: EMRAN.load(networks["AEKF"]),
            "NN-SMC, Table II rho_s, u_n = 0 outside": lambda: EMRAN.load(networks["AEKF"]),
            EKF_EMRAN_SMC: lambda: EMRAN.load(networks["EKF"]),
            NN_SMC_COLD: lambda: ctl.new_network(
                True, seed, network_config_of(settings, True)),
            TDE_NN_SMC: lambda: EMRAN.load(networks["TDE+AEKF"]),
        }
        estimator = None
        if name in estimators:
            estimator = ctl.estimate_of(SETTINGS_OF.get(name, name), settings,
                                        estimators[name]())
        return registry.get(SETTINGS_OF.get(name, name)).build(
            self.model, self.bounds[scenario], DT, settings, estimator, **options)


def _stats(values) -> dict:
    arr = np.asarray(values, dtype=float)
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0,
            "values": [float(v) for v in arr]}


def _joint_cells(iaes) -> dict:
    """{q2: stats, q3: stats} from a list of (2,) IAE values over seeds."""
    arr = np.asarray(iaes)
    return {"q2": _stats(arr[:, 0]), "q3": _stats(arr[:, 1])}


# ---------------------------------------------------------------- tasks run in worker processes

_EXPS: dict = {}


def _init_worker(exps: dict) -> None:
    global _EXPS
    _EXPS = exps


def _init_pool_worker(exps: dict) -> None:
    _init_worker(exps)
    end_with_parent()


def _train_task(key: str, kind: str, seed: int, folder: str):
    net, neurons = _EXPS[key].train_with(NETWORKS[kind], seed)
    path = Path(folder) / f"{key}-seed{seed}-{kind.replace('+', '-')}.npz"
    net.save(path)
    return str(path), neurons


def _test_task(key: str, name: str, scenario: str, seed: int, networks: dict, keep: bool):
    exp = _EXPS[key]
    controller = exp.controller(name, scenario, networks, seed)
    res = exp.run(controller, scenario, seed)
    net = network_of(controller)  # the EMRAN itself, also behind the time-delay prior
    noise = ({"process": float(net.process_noise),
              "measurement": [float(v) for v in net.measurement_noise]}
             if isinstance(net, EMRAN) else None)
    mechanism = None
    if name == SMC:
        lambdas, alpha = np.diag(controller.Lambda), controller.alpha
        mechanism = {**steady_error(res, lambdas, alpha, DT, SETTLE_SAMPLES),
                     "lambdas": [float(v) for v in lambdas], "alpha": float(alpha)}
    network = None
    if name == NN_SMC:
        network = {"max_neurons": int(res.n_neurons.max()),
                   "final_neurons": int(res.n_neurons[-1])}
        if scenario == "no_payload":
            residuals = res.residuals[SETTLE_SAMPLES:]
            white = [whiteness_test(residuals[:, j], lags=WHITENESS_LAGS, level=WHITENESS_LEVEL)
                     for j in range(2)]
            network.update(
                residual_mse=[float(v) for v in residual_mse(residuals)],
                whiteness={"level": WHITENESS_LEVEL, "lags": WHITENESS_LAGS,
                           "statistic": [float(w.statistic) for w in white],
                           "threshold": float(white[0].threshold),
                           "passed": [bool(w.passed) for w in white]})
    sliding = name in ctl.SLIDING_MODE or name.startswith("NN-SMC, Table II")
    # inside the sector sigma(k+1) = T (n(k) - n_hat(k)) by (34): the estimate's error is
    # what a sliding mode controller's tracking error is made of
    estimate_mse = estimate_bias = None
    if sliding:
        residuals = res.residuals[SETTLE_SAMPLES:]
        # a step that fell back (a fault) has no estimate to compare
        residuals = residuals[np.isfinite(residuals).all(axis=1)]
        estimate_mse = [float(v) for v in residual_mse(residuals)]
        # the surface sums what the estimate misses, so a steady bias weighs beyond its square
        estimate_bias = [float(v) for v in np.abs(residuals.mean(axis=0))]
    # the share of the samples whose estimate was the time-delay one, n_hat(k) = n(k-1) (a
    # guarded network under the time-delay prior falls back to it, PAPER-NOTES 25)
    delay_share = (float(np.mean(np.all(res.n_hat[SETTLE_SAMPLES:] == res.n[SETTLE_SAMPLES:],
                                        axis=1))) if sliding else None)
    return {"iae": iae(res.tracking_error, DT),
            "iae_measured": iae(res.q_measured - res.q_ref, DT),
            "variation": control_total_variation(res.u),
            "inside": fraction_inside(res.inside, start=SETTLE_SAMPLES) if sliding else None,
            "noise": noise, "mechanism": mechanism, "network": network,
            "estimate_mse": estimate_mse, "estimate_bias": estimate_bias,
            "delay_share": delay_share,
            "result": res if keep else None}


def _sweep_task(key: str, sweep: str, value: float, seed: int, networks: dict):
    base = _EXPS[key].scenarios["no_payload"].uncertainty
    unc = scaled_uncertainty(base, scale=value if sweep == "uncertainty" else 1.0,
                             noise=value if sweep == "noise" else 1.0)
    exp = copy.copy(_EXPS[key])
    exp.scenarios = {**exp.scenarios, "sweep": Scenario("sweep", sweep, unc)}
    exp.bounds = {**exp.bounds, "sweep": sector_bounds(exp.model, unc, DT)}
    out = {}
    for name in SWEEP_CONTROLLERS:
        res = exp.run(exp.controller(name, "sweep", networks, seed), "sweep", seed)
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


def _pool(exps, workers):
    if workers <= 1:
        _init_worker(exps)
        return _SerialPool()
    return ProcessPoolExecutor(max_workers=workers, initializer=_init_pool_worker,
                               initargs=(exps,))


def reproduce(plant: str = "analytic", n_seeds: int | None = None, quick: bool = False,
              progress=None, workers: int | None = None, settings=None):
    """Run the paper's experiments; returns ``(results, runs, deployable)``.

    Two passes over the same runs: the paper's settings (``results`` itself) and the
    equal-budget tuned ``settings`` (a settings document of :mod:`emran.study.settings`,
    default the shipped one; ``results["tuned"]``). ``results`` is the JSON-ready summary (the
    schema of ``results.json``); ``runs`` maps (controller, scenario, seed) to its
    :class:`emran.sim.SimulationResult` (the paper settings' first seed's runs and every NN-SMC
    run), plus ("training", "neurons", seed) for Fig. 2; ``deployable`` maps each pass and
    controller to ``(controller, bounds)`` as trained on the first seed, designed for the
    scenario of :data:`~emran.export.deployable.DESIGN_SCENARIO` (what ``emran export --from``
    deploys, :func:`~emran.export.deployable.write_deployable`). The runs are spread over
    ``workers`` processes (default: one per core, at most 2); every run is seeded, so the
    figures do not depend on the number of workers.
    """
    if plant not in ("analytic", "mujoco"):
        raise ValueError(f"plant: expected 'analytic' or 'mujoco', got {plant!r}")
    n_seeds = (2 if quick else 5) if n_seeds is None else n_seeds
    if isinstance(n_seeds, bool) or not isinstance(n_seeds, int) or n_seeds < 1:
        raise ValueError(f"n_seeds: expected an integer >= 1, got {n_seeds!r}")
    document = shipped_settings() if settings is None else settings
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    seeds = list(range(n_seeds))
    started = time.perf_counter()
    exps = {"paper": _Reproduction(plant, quick),
            "tuned": _Reproduction(plant, quick, controller_settings(document))}
    sweep_values = {"uncertainty": (0.0, 1.0, 3.0) if quick else (0.0, 0.5, 1.0, 2.0, 4.0),
                    "noise": (0.0, 1.0, 4.0) if quick else (0.0, 0.5, 1.0, 2.0, 4.0)}
    names = {key: TABLE3 + baselines for key, baselines in PASSES.items()}
    total = (sum(n_seeds * (len(NETWORKS) + len(SCENARIOS) * len(n)) for n in names.values())
             + sum(len(v) - (1.0 in v) for v in sweep_values.values()))
    done = 0

    def collect(future, label):
        nonlocal done
        value = future.result()
        done += 1
        if progress is not None:
            progress(done, total, label)
        return value

    with tempfile.TemporaryDirectory() as folder, _pool(exps, workers) as pool:
        # step 1: training, before any test run
        trained = {(key, s, kind): pool.submit(_train_task, key, kind, s, folder)
                   for key in exps for s in seeds for kind in NETWORKS}
        networks, runs = {}, {}
        for (key, s, kind), f in trained.items():
            path, neurons = collect(f, f"{key} settings, seed {s}: training the {kind}-EMRAN")
            networks.setdefault((key, s), {})[kind] = path
            if kind == "AEKF" and key == "paper":
                runs[("training", "neurons", s)] = _NeuronTrace(neurons)
        # what `emran export --from` deploys: the first seed's controllers as trained
        deployable = {key: {name: (exp.controller(name, DESIGN_SCENARIO,
                                                  networks[(key, seeds[0])], seeds[0]),
                                   exp.bounds[DESIGN_SCENARIO])
                            for name in names[key]}
                      for key, exp in exps.items()}
        # steps 2 and 3: tests and sweeps
        tests = {(key, name, sc, s): pool.submit(
                     _test_task, key, name, sc, s, networks[(key, s)],
                     key == "paper" and (s == seeds[0] or name == NN_SMC))
                 for key in exps for s in seeds for sc in SCENARIOS for name in names[key]}
        # the sweeps' unscaled point is the first seed's no-payload test run itself
        sweep_futures = {(sw, v): pool.submit(_sweep_task, "paper", sw, v, seeds[0],
                                              networks[("paper", seeds[0])])
                         for sw, values in sweep_values.items() for v in values if v != 1.0}
        outcomes = {key: collect(f, f"{key[0]} settings, seed {key[3]}: {key[1]}, {key[2]}")
                    for key, f in tests.items()}
        sweep_out = {key: collect(f, f"sweep {key[0]} = {key[1]}")
                     for key, f in sweep_futures.items()}
    by_pass = {key: {k[1:]: v for k, v in outcomes.items() if k[0] == key} for key in exps}
    for sw in sweep_values:
        sweep_out[(sw, 1.0)] = {name: [float(v) for v in
                                       by_pass["paper"][(name, "no_payload", seeds[0])]["iae"]]
                                for name in SWEEP_CONTROLLERS}

    for key, out in by_pass["paper"].items():
        if out["result"] is not None:
            runs[key] = out["result"]
    sweeps = {sw: {"label": SWEEP_LABELS[sw], "scenario": "no_payload", "values": list(values),
                   "iae": {name: [sweep_out[(sw, v)][name] for v in values]
                           for name in SWEEP_CONTROLLERS}}
              for sw, values in sweep_values.items()}
    results = _summarise(exps["paper"], seeds, by_pass["paper"], BASELINES, quick)
    results["sweeps"] = sweeps
    results["tuned"] = _summarise(exps["tuned"], seeds, by_pass["tuned"], TUNED_BASELINES,
                                  quick)
    results["tuning"] = {"command": document.get("command"), "seed": document.get("seed"),
                         "trials_per_controller": document.get("trials"),
                         "elapsed_s": document.get("elapsed_s"),
                         "controllers": {name: {"trials": len(entry["trials"]),
                                                "best_objective": entry["best_objective"]}
                                         for name, entry in document["controllers"].items()}}
    results["findings"] = findings(results)
    results["provenance"] = provenance(document)
    results["elapsed_s"] = time.perf_counter() - started
    results["workers"] = workers
    return results, runs, deployable


class _NeuronTrace:
    """The neuron count over the training runs, shaped like a result for Fig. 2."""

    def __init__(self, neurons):
        self.n_neurons = neurons
        self.time = np.arange(len(neurons)) * DT


def _summarise(exp, seeds, outcomes, baselines, quick) -> dict:
    """One pass's summary (the schema of ``results.json``) from its test ``outcomes``."""
    def tables(measure):
        def cells(name, scenario):
            return _joint_cells([outcomes[(name, scenario, s)][measure] for s in seeds])

        return {
            "table3": {name: {sc: cells(name, sc) for sc in ("no_payload", "payload")}
                       for name in TABLE3},
            "table5": {AEKF_EMRAN_SMC: cells(NN_SMC, "disturbance"),
                       EKF_EMRAN_SMC: cells(EKF_EMRAN_SMC, "disturbance")},
            "baselines": {name: {sc: cells(name, sc) for sc in SCENARIOS}
                          for name in baselines if name != EKF_EMRAN_SMC},
        }

    true_tables, measured = tables("iae"), tables("iae_measured")
    names = TABLE3 + baselines
    variation = {f"{name}/{sc}": _joint_cells([outcomes[(name, sc, s)]["variation"]
                                               for s in seeds])
                 for name in names for sc in SCENARIOS}
    inside, delay_share = ({f"{name}/{sc}": float(np.mean([outcomes[(name, sc, s)][key]
                                                           for s in seeds]))
                            for name in names for sc in SCENARIOS
                            if outcomes[(name, sc, seeds[0])][key] is not None}
                           for key in ("inside", "delay_share"))
    estimate = {key: {f"{name}/{sc}": _joint_cells([outcomes[(name, sc, s)][key]
                                                    for s in seeds])
                      for name in names for sc in SCENARIOS
                      if outcomes[(name, sc, seeds[0])][key] is not None}
                for key in ("estimate_mse", "estimate_bias")}
    ratios, payload_growth, table5_ratio = _paper_ratios(measured)
    true_ratios, true_growth, true_t5 = _paper_ratios(true_tables)
    mechanism = [outcomes[(SMC, "payload", s)]["mechanism"] for s in seeds]
    smc_mechanism = {key: (mechanism[0][key] if key in ("window_s", "lambdas", "alpha") else
                           [float(v) for v in np.mean([m[key] for m in mechanism], axis=0)])
                     for key in mechanism[0]}
    smc_mechanism.update(scenario="payload", dt=DT)

    nn = [outcomes[(NN_SMC, sc, s)]["network"] for s in seeds for sc in SCENARIOS]
    first = outcomes[(NN_SMC, "no_payload", seeds[0])]["network"]
    network = {
        "max_neurons": max(n["max_neurons"] for n in nn),
        "final_neurons": first["final_neurons"],
        "residual_mse": first["residual_mse"],
        "whiteness": first["whiteness"],
        "config": _config_json(exp.settings[NN_SMC], True),
        "ekf_config": _config_json(exp.settings[EKF_EMRAN_SMC], False),
        "aekf_noise_disturbance": outcomes[(NN_SMC, "disturbance", seeds[0])]["noise"],
        "ekf_noise_disturbance": outcomes[(EKF_EMRAN_SMC, "disturbance", seeds[0])]["noise"],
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
        **estimate,
        "delay_share": delay_share,
        "sector": sector,
        "network": network,
        "paper": {"table3": PAPER["table3"], "table5": PAPER["table5"],
                  "network": PAPER["network"], "table2": PAPER["table2"]},
        "settings": {
            "dt": DT, "arm": "ArmParameters.ericc_like()",
            "scenarios": {name: repr(sc.uncertainty) for name, sc in exp.scenarios.items()},
            "sector_bounds": {name: repr(b) for name, b in exp.bounds.items()},
            "training": {"references": exp.n_training, "duration_s": exp.training_duration,
                         "payloads_kg": list(TRAINING_PAYLOADS)},
            "controllers": exp.settings,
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

    ratios = {"NN-SMC / SMC": {"ours": per_cell(ours(NN_SMC), ours(SMC)),
                               "paper": per_cell(paper(NN_SMC), paper(SMC))},
              "PID / NN-SMC": {"ours": per_cell(ours(PID), ours(NN_SMC)),
                               "paper": per_cell(paper(PID), paper(NN_SMC))}}
    # growth of the NN-SMC's IAE from no payload to payload, per joint
    growth = {side: [x - 1 for x in per_cell(values[2:], values[:2])]
              for side, values in (("ours", ours(NN_SMC)), ("paper", paper(NN_SMC)))}
    table5 = {"ours": [t5[AEKF_EMRAN_SMC][j]["mean"] / t5[EKF_EMRAN_SMC][j]["mean"]
                       for j in ("q2", "q3")],
              "paper": [PAPER["table5"][AEKF_EMRAN_SMC][j] / PAPER["table5"][EKF_EMRAN_SMC][j]
                        for j in ("q2", "q3")]}
    return ratios, growth, table5


def _config_json(settings: dict, adaptive: bool) -> dict:
    return json.loads(network_config_of(settings, adaptive).to_json())


def _version(module):
    try:
        return __import__(module).__version__
    except ImportError:
        return None
