"""``reproduce``: the paper's experiments (section IV) on the simulated arm, in one run.

The protocol, fixed before the results were looked at:

1. **Training (section IV-B).** For each seed, an empty network learns online while the NN-SMC
   itself controls the arm along the training references (other shapes and bounds,
   :func:`emran.trajectory.training_references`), the payload cycling through 0, 1 and 2 kg. One
   network learns with the AEKF, one with the plain EKF.
2. **Tests (section IV-C).** Every controller follows the test reference (like Fig. 5) in every
   scenario, with the same plant, reference and sensor-noise seed; the networks start from a copy
   of the trained one and keep learning. ``NN-SMC (cold start)`` starts from an empty network.
3. **Sweeps.** IAE of every controller against the scale of the model errors and against the
   sensor-noise level (no-payload scenario, the first seed).
"""

from __future__ import annotations

import platform
import tempfile
import time
from pathlib import Path

import numpy as np

import emran
from emran.experiments import controllers as ctl
from emran.experiments.scenarios import SCENARIOS, paper_scenarios, sector_bounds
from emran.metrics import (
    control_total_variation,
    fraction_inside,
    iae,
    residual_mse,
    whiteness_test,
)
from emran.robots import AnalyticPlant, ArmParameters, MujocoPlant, NominalModel
from emran.sim import simulate
from emran.trajectory import paper_reference, training_references

__all__ = ["reproduce", "PAPER", "make_plant"]

DT = 0.01
"""The paper's sampling time (section IV-A), s."""
SETTLE_SAMPLES = 200
"""The sector statistics skip the first 2 s (issue 4)."""
WHITENESS_LEVEL = 0.005
WHITENESS_LAGS = 20
TRAINING_PAYLOADS = (0.0, 1.0, 2.0)

PAPER = {
    "table3": {
        "NN-SMC": {"no_payload": {"q2": 6.57, "q3": 6.84}, "payload": {"q2": 7.30, "q3": 7.94}},
        "SMC": {"no_payload": {"q2": 8.84, "q3": 9.46}, "payload": {"q2": 12.30, "q3": 13.92}},
        "PID": {"no_payload": {"q2": 14.92, "q3": 15.99}, "payload": {"q2": 18.57, "q3": 21.45}},
    },
    "table5": {"AEKF-EMRAN SMC": {"q2": 8.22, "q3": 8.95},
               "EKF-EMRAN SMC": {"q2": 9.51, "q3": 10.27}},
    "network": {"max_neurons": 12, "residual_mse": [1.27e-4, 1.52e-4], "whiteness_level": 0.005},
}

TABLE3 = ("NN-SMC", "SMC", "PID")
BASELINES = ("TDE-SMC", "PID (retuned)", "NN-SMC (cold start)", "EKF-EMRAN SMC")
SWEEP_CONTROLLERS = ("NN-SMC", "TDE-SMC", "SMC", "PID")


def make_plant(kind: str, params, uncertainty, seed: int):
    """The simulated arm: ``"analytic"`` (numba RK4) or ``"mujoco"`` (the independent twin)."""
    cls = {"analytic": AnalyticPlant, "mujoco": MujocoPlant}[kind]
    return cls(params, uncertainty, dt=DT, seed=seed)


class _Experiment:
    """The fixed parts of one reproduction: arm, nominal model, references, scenarios, sectors."""

    def __init__(self, plant_kind: str, quick: bool):
        self.plant_kind = plant_kind
        self.params = ArmParameters.ericc_like()
        self.model = NominalModel(self.params)
        self.reference = paper_reference(DT)
        self.scenarios = paper_scenarios(self.params)
        self.bounds = {name: sector_bounds(self.model, sc.uncertainty, DT)
                       for name, sc in self.scenarios.items()}
        self.n_training = 2 if quick else 4
        self.training_duration = 30.0 if quick else 60.0

    def run(self, controller, scenario: str, seed: int, reference=None, payload=None):
        uncertainty = self.scenarios[scenario].uncertainty
        if payload is not None:
            uncertainty = uncertainty.replace(payload_mass=payload)
        plant = make_plant(self.plant_kind, self.params, uncertainty, seed)
        return simulate(plant, controller, self.reference if reference is None else reference)

    def controller(self, name: str, scenario: str, networks: dict, seed: int, pid_scale: float):
        bounds = self.bounds[scenario]
        if name in ("NN-SMC", "EKF-EMRAN SMC"):
            net = _copy_network(networks["AEKF" if name == "NN-SMC" else "EKF"])
            return ctl.sliding_mode(self.model, bounds, DT, estimator=net)
        if name == "NN-SMC (cold start)":
            return ctl.sliding_mode(self.model, bounds, DT, estimator=ctl.new_network(True, seed))
        if name == "SMC":
            return ctl.sliding_mode(self.model, bounds, DT)
        if name == "TDE-SMC":
            return ctl.time_delay(self.model, bounds, DT)
        if name == "PID":
            return ctl.pid(DT, self.params.voltage_limit)
        if name == "PID (retuned)":
            return ctl.pid(DT, self.params.voltage_limit, pid_scale)
        raise ValueError(f"controller: unknown name {name!r}")

    def train(self, adaptive: bool, seed: int):
        """Online training of a fresh network on the training references (step 1 above)."""
        net = ctl.new_network(adaptive, seed)
        refs = training_references(seed, n=self.n_training, dt=DT, duration=self.training_duration)
        neurons = []
        for i, ref in enumerate(refs):
            payload = TRAINING_PAYLOADS[i % len(TRAINING_PAYLOADS)]
            controller = ctl.sliding_mode(self.model, self.bounds["payload"], DT, estimator=net)
            result = self.run(controller, "no_payload", seed, reference=ref, payload=payload)
            neurons.append(result.n_neurons)
        return net, np.concatenate(neurons)


def _stats(values) -> dict:
    arr = np.asarray(values, dtype=float)
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0}


def _joint_cells(iaes) -> dict:
    """{q2: stats, q3: stats} from a list of (2,) IAE values over seeds."""
    arr = np.asarray(iaes)
    return {"q2": _stats(arr[:, 0]), "q3": _stats(arr[:, 1])}


def _total_steps(n_seeds, n_training, n_sweep_points):
    per_seed = 2 * n_training + len(SCENARIOS) * (len(TABLE3) + len(BASELINES))
    return n_seeds * per_seed + 2 * n_sweep_points * len(SWEEP_CONTROLLERS)


def reproduce(plant: str = "analytic", n_seeds: int | None = None, quick: bool = False,
              progress=None):
    """Run the paper's experiments; returns ``(results, runs)``.

    ``results`` is the JSON-ready summary (the schema of ``results.json``); ``runs`` maps
    (controller, scenario, seed) to its :class:`emran.sim.SimulationResult` (the first seed's
    runs and every NN-SMC run), plus ("training", "neurons", seed) for Fig. 2.
    """
    if plant not in ("analytic", "mujoco"):
        raise ValueError(f"plant: expected 'analytic' or 'mujoco', got {plant!r}")
    n_seeds = (2 if quick else 5) if n_seeds is None else n_seeds
    if n_seeds < 1:
        raise ValueError(f"n_seeds: expected >= 1, got {n_seeds}")
    seeds = list(range(n_seeds))
    started = time.perf_counter()
    exp = _Experiment(plant, quick)
    scales = (0.0, 1.0, 3.0) if quick else (0.0, 0.5, 1.0, 2.0, 4.0)
    noises = (0.0, 1.0, 4.0) if quick else (0.0, 0.5, 1.0, 2.0, 4.0)
    total = _total_steps(n_seeds, exp.n_training, len(scales))
    done = 0

    def tick(label):
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, label)

    # PID retuning on a training reference (no payload, seed 0), before any test run.
    tuning_ref = training_references(10_000, n=1, dt=DT, duration=30.0)[0]

    def pid_iae(controller):
        res = exp.run(controller, "no_payload", 0, reference=tuning_ref)
        return iae(res.tracking_error, DT) if np.all(np.isfinite(res.q)) else None

    pid_scale, pid_tried = ctl.retune_pid(pid_iae, DT, exp.params.voltage_limit)

    iaes: dict = {}
    variation: dict = {}
    inside: dict = {}
    runs: dict = {}
    networks_summary = []
    for seed in seeds:
        networks = {}
        for kind, adaptive in (("AEKF", True), ("EKF", False)):
            networks[kind], neurons = exp.train(adaptive, seed)
            for _ in range(exp.n_training):
                tick(f"seed {seed}: training the {kind}-EMRAN")
            if kind == "AEKF":
                runs[("training", "neurons", seed)] = _NeuronTrace(neurons)
        for scenario in SCENARIOS:
            for name in TABLE3 + BASELINES:
                controller = exp.controller(name, scenario, networks, seed, pid_scale)
                res = exp.run(controller, scenario, seed)
                key = (name, scenario)
                iaes.setdefault(key, []).append(iae(res.tracking_error, DT))
                variation.setdefault(key, []).append(control_total_variation(res.u))
                if name != "PID" and not name.startswith("PID"):
                    inside.setdefault(key, []).append(
                        fraction_inside(res.inside, start=SETTLE_SAMPLES))
                if seed == seeds[0] or name == "NN-SMC":
                    runs[(name, scenario, seed)] = res
                if name == "NN-SMC":
                    networks_summary.append((scenario, seed, res))
                tick(f"seed {seed}: {name}, {scenario}")

    sweeps = _sweeps(exp, scales, noises, seeds[0], pid_scale, tick)

    results = _summarise(exp, seeds, iaes, variation, inside, networks_summary, sweeps,
                         pid_scale, pid_tried, quick)
    results["elapsed_s"] = time.perf_counter() - started
    return results, runs


def _copy_network(net):
    """An independent copy of a trained network, through its saved format (load + continue is
    bit-identical to never saved)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "network.npz"
        net.save(path)
        return type(net).load(path)


class _NeuronTrace:
    """The neuron count over the training runs, shaped like a result for Fig. 2."""

    def __init__(self, neurons):
        self.n_neurons = neurons
        self.time = np.arange(len(neurons)) * DT


def _sweeps(exp, scales, noises, seed, pid_scale, tick) -> dict:
    """IAE of :data:`SWEEP_CONTROLLERS` against the model-error scale and the sensor noise."""
    from emran.experiments.scenarios import Scenario, scaled_uncertainty

    base = exp.scenarios["no_payload"]
    trained, _ = exp.train(True, seed)
    out = {}
    for sweep, values, label in (("uncertainty", scales, "model-error scale"),
                                 ("noise", noises, "sensor-noise level")):
        table = {name: [] for name in SWEEP_CONTROLLERS}
        for value in values:
            unc = scaled_uncertainty(base.uncertainty, scale=value if sweep == "uncertainty" else 1,
                                     noise=value if sweep == "noise" else 1)
            exp.scenarios["sweep"] = Scenario("sweep", label, unc)
            exp.bounds["sweep"] = sector_bounds(exp.model, unc, DT)
            for name in SWEEP_CONTROLLERS:
                controller = exp.controller(name, "sweep", {"AEKF": trained}, seed, pid_scale)
                res = exp.run(controller, "sweep", seed)
                table[name].append([float(v) for v in iae(res.tracking_error, DT)])
                tick(f"sweep {label} = {value}: {name}")
        out[sweep] = {"label": label, "scenario": "no_payload", "values": list(values),
                      "iae": table}
    exp.scenarios.pop("sweep", None)
    exp.bounds.pop("sweep", None)
    return out


def _summarise(exp, seeds, iaes, variation, inside, networks_summary, sweeps, pid_scale,
               pid_tried, quick) -> dict:
    table3 = {name: {sc: _joint_cells(iaes[(name, sc)]) for sc in ("no_payload", "payload")}
              for name in TABLE3}
    baselines = {name: {sc: _joint_cells(iaes[(name, sc)]) for sc in SCENARIOS}
                 for name in BASELINES if name != "EKF-EMRAN SMC"}
    table5 = {"AEKF-EMRAN SMC": _joint_cells(iaes[("NN-SMC", "disturbance")]),
              "EKF-EMRAN SMC": _joint_cells(iaes[("EKF-EMRAN SMC", "disturbance")])}

    def ours(name):
        return [table3[name][sc][j]["mean"] for sc in ("no_payload", "payload")
                for j in ("q2", "q3")]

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
    payload_growth = {"ours": [x - 1 for x in per_cell(ours("NN-SMC")[2:], ours("NN-SMC")[:2])],
                      "paper": [x - 1 for x in per_cell(paper("NN-SMC")[2:],
                                                        paper("NN-SMC")[:2])]}
    t5 = [table5["AEKF-EMRAN SMC"][j]["mean"] / table5["EKF-EMRAN SMC"][j]["mean"]
          for j in ("q2", "q3")]
    p5 = [PAPER["table5"]["AEKF-EMRAN SMC"][j] / PAPER["table5"]["EKF-EMRAN SMC"][j]
          for j in ("q2", "q3")]

    first = [res for sc, s, res in networks_summary if sc == "no_payload" and s == seeds[0]][0]
    residuals = first.residuals[SETTLE_SAMPLES:]
    white = [whiteness_test(residuals[:, j], lags=WHITENESS_LAGS, level=WHITENESS_LEVEL)
             for j in range(2)]
    network = {
        "max_neurons": int(max(res.n_neurons.max() for _, _, res in networks_summary)),
        "final_neurons": int(first.n_neurons[-1]),
        "residual_mse": [float(v) for v in residual_mse(residuals)],
        "whiteness": {"level": WHITENESS_LEVEL, "lags": WHITENESS_LAGS,
                      "statistic": [float(w.statistic) for w in white],
                      "threshold": float(white[0].threshold),
                      "passed": [bool(w.passed) for w in white]},
        "config": network_config_json(),
    }
    sector = {
        "rho_s": float(exp.bounds["no_payload"].rho_s),
        "rho_s_per_scenario": {sc: float(b.rho_s) for sc, b in exp.bounds.items()},
        "paper_rho_s": 0.0859,
        "fraction_inside": {f"{name}/{sc}": float(np.mean(v)) for (name, sc), v in inside.items()},
    }
    return {
        "version": 1,
        "plant": exp.plant_kind,
        "seeds": seeds,
        "quick": quick,
        "duration": exp.reference.n_samples * DT,
        "units": {"iae": "deg*s", "control_total_variation": "V", "residual_mse": "(rad/s)^2",
                  "rho_s": "V"},
        "table3": table3,
        "table5": table5,
        "baselines": baselines,
        "ratios": ratios,
        "payload_growth": payload_growth,
        "table5_ratio": {"ours": t5, "paper": p5},
        "control_total_variation": {f"{name}/{sc}": _joint_cells(v)
                                    for (name, sc), v in variation.items()},
        "sector": sector,
        "network": network,
        "sweeps": sweeps,
        "paper": {"table3": PAPER["table3"], "table5": PAPER["table5"],
                  "network": PAPER["network"]},
        "settings": {
            "dt": DT, "arm": "ArmParameters.ericc_like()",
            "scenarios": {name: repr(sc.uncertainty) for name, sc in exp.scenarios.items()},
            "sector_bounds": {name: repr(b) for name, b in exp.bounds.items()},
            "training": {"references": exp.n_training, "duration_s": exp.training_duration,
                         "payloads_kg": list(TRAINING_PAYLOADS)},
            "pid_retuned_scale": pid_scale,
            "pid_retuning_iae": {str(k): v for k, v in pid_tried.items()},
        },
        "versions": {"emran": emran.__version__, "numpy": np.__version__,
                     "numba": _version("numba"), "mujoco": _version("mujoco"),
                     "python": platform.python_version()},
    }


def network_config_json():
    import json

    return json.loads(ctl.network_config(True).to_json())


def _version(module):
    try:
        return __import__(module).__version__
    except ImportError:
        return None
