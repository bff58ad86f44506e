"""Benchmark section 4: the controllers a user would pick instead of ours, and when the network
is worth it over the time-delay estimate.

Everything runs on the arm, reference and scenarios of ``emran reproduce``
(:func:`emran.study.scenarios.paper_scenarios`, :func:`~emran.study.scenarios.
sector_bounds`, the builders of :mod:`emran.study.controllers`). The protocol was fixed
before any result was looked at:

- **Tuning** of the two controllers new to the comparison, on one *training* reference
  (``training_references(10_000, n=1)``, the one ``emran reproduce`` retunes the PID on; no
  payload, sensor seed 0), never on the test reference; the criterion is the summed IAE of the
  two joints, a loop that leaves the workspace or goes non-finite is discarded:
  computed-torque PD, critically damped, over the bandwidths :data:`CT_BANDWIDTHS`;
  boundary-layer SMC with the gain K of the uncertainty bound of (32) (the sector's
  rho_f + rho_g sqrt(n) U_M, :meth:`BoundaryLayerSMC.from_bounds`), over the surface slopes
  :data:`BL_SLOPES` x the in-layer gains K / phi :data:`BL_LAYER_GAINS`. (The first run of
  these grids, without omega = 80, Lambda_c = 40 and K / phi = 160, put both optima on the
  grids' upper edge, so each grid was extended by one point; the criterion was not changed.)
  The criterion ignores chattering: the tables report the control total variation beside the
  IAE so that a low IAE bought with a noisy voltage shows. PID: Table IV, and
  (full mode only) Table IV's gains times the factor of ``PID_GAIN_SCALES`` chosen by
  :func:`emran.study.controllers.best_pid_scale` on the same tuning reference.
- **The networks** (NN-SMC's EMRAN, and the ablation's residual EMRAN) are trained online as in
  ``emran reproduce`` step 1: the controller that uses them drives the arm along
  ``training_references(seed)`` with that protocol's payloads (``training_payloads``), the
  network settings of ``network_config``; every test run starts from a copy of the trained
  network and keeps learning.
- **Tests** on the paper's test reference, every scenario, same plant and sensor seeds for
  every controller.
- **Sweeps** (sensor seed 0, the NN-SMC, TDE-SMC and the ablation TDE+NN-SMC, every point with
  its own sector from ``sector_bounds`` and networks trained as above on the nominal training
  set): the tachometer and potentiometer noise and quantisation times
  :data:`NOISE_LEVELS` (1 = the real hardware of ``Uncertainty.realistic``); the reference's
  speed and acceleration bounds times s and s^2 for s in :data:`SPEED_SCALES` (the same moves,
  faster, so the uncertainty, a function of the state, changes faster; the sector's workspace
  speed and acceleration scale with them); the disturbance scenario's frequencies times
  :data:`DISTURBANCE_SPEEDUPS` (an uncertainty that changes faster in time).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from emran.bench._timing import Section, Timing, markdown_table, measure
from emran.files import save_figure
from emran.metrics import control_total_variation, iae
from emran.robots import ArmParameters, NominalModel
from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT, make_plant, run_closed_loop
from emran.study.controllers import PID_TUNING_SEED
from emran.study.names import (
    BOUNDARY_LAYER_SMC,
    COMPUTED_TORQUE,
    NN_SMC,
    PID,
    PID_RETUNED,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
)
from emran.study.paper_arm import paper_controller
from emran.study.scenarios import (
    ACCELERATION_MARGIN,
    SPEED_MARGIN,
    paper_scenarios,
    scaled_uncertainty,
    sector_bounds,
)
from emran.study.training import TRAINING_PAYLOADS, trained_estimator
from emran.trajectory import (
    PAPER_MAX_ACCELERATION,
    PAPER_MAX_VELOCITY,
    WORKSPACE,
    generate,
    paper_reference,
    training_references,
)

__all__ = ["Arm", "pretrained_estimator", "run"]

CT_BANDWIDTHS = (2.5, 5.0, 10.0, 20.0, 40.0, 80.0)
"""omega (rad/s) tried for the computed-torque PD, Kp = omega^2, Kd = 2 omega."""
BL_SLOPES = (2.5, 5.0, 10.0, 20.0, 40.0)
"""Lambda_c (1/s) tried for the boundary-layer SMC."""
BL_LAYER_GAINS = (10.0, 20.0, 40.0, 80.0, 160.0)
"""K / phi (1/s) tried for the boundary-layer SMC: its linear gain on s inside the layer."""
NOISE_LEVELS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)
SPEED_SCALES = (0.5, 1.0, 1.5, 2.0)
DISTURBANCE_SPEEDUPS = (1.0, 4.0, 16.0)
QUICK_DURATION = 2.0
"""Seconds of the test reference in quick mode (the structure is tested, not the figures)."""
REPLAY_STEPS = 2000
"""Samples of a recorded run fed to a fresh controller to time it alone (full mode)."""
SWEPT = (NN_SMC, TDE_SMC, TDE_NN_SMC)
GRIDDED = (COMPUTED_TORQUE, BOUNDARY_LAYER_SMC)
"""The controllers tuned here, on the grids above."""
TABLE = (NN_SMC, TDE_SMC, TDE_NN_SMC, SMC, COMPUTED_TORQUE, BOUNDARY_LAYER_SMC,
         PID, PID_RETUNED)


@dataclass
class Arm:
    """The fixed parts of the benchmark runs: the arm, its nominal model, the scenarios."""

    params: ArmParameters
    model: NominalModel
    scenarios: dict
    reference: object
    plant_kind: str = "analytic"
    coarse_bounds: bool = False
    """Compute the sectors on a 4 x 4 position and 2 x 2 speed grid instead of
    ``sector_bounds``' 15 x 15 and 5 x 5 (quick mode: each full computation takes seconds)."""
    _bounds: dict = field(default_factory=dict, repr=False)

    @classmethod
    def paper(cls, duration: float = 60.0, plant_kind: str = "analytic",
              coarse_bounds: bool = False) -> Arm:
        params = ArmParameters.ericc_like()
        return cls(params, NominalModel(params), paper_scenarios(params),
                   paper_reference(DT, duration=duration), plant_kind, coarse_bounds)

    def with_plant(self, plant_kind: str) -> Arm:
        """The same arm (and computed sectors) simulated by another plant."""
        return replace(self, plant_kind=plant_kind, _bounds=self._bounds)

    def plant(self, uncertainty, seed: int):
        return make_plant(self.plant_kind, self.params, uncertainty, seed)

    def bounds(self, uncertainty, speed_scale: float = 1.0):
        """The sector of (32) for ``uncertainty``; for a faster reference, over a workspace
        whose speeds and accelerations scale as the reference's bounds do. Computed once per
        (uncertainty, speed_scale)."""
        key = (uncertainty, speed_scale)
        if key not in self._bounds:
            if speed_scale == 1.0 and not self.coarse_bounds:
                self._bounds[key] = sector_bounds(self.model, uncertainty, DT)
            else:
                grid = {"n_grid": 4, "n_speed_grid": 2} if self.coarse_bounds else {}
                qd_max = np.full(2, SPEED_MARGIN * PAPER_MAX_VELOCITY * speed_scale)
                qdd_max = np.full(2, ACCELERATION_MARGIN * PAPER_MAX_ACCELERATION
                                  * speed_scale ** 2)
                self._bounds[key] = self.model.bounds(WORKSPACE[:, 0], WORKSPACE[:, 1], qd_max,
                                                      uncertainty, dt=DT, qdd_max=qdd_max,
                                                      **grid)
        return self._bounds[key]

    def run(self, controller, uncertainty, seed: int, reference=None):
        return run_closed_loop(controller, self.plant_kind, self.params, uncertainty, seed,
                               self.reference if reference is None else reference)


def faster_reference(reference, speed_scale: float):
    """The same target sequence with the speed bound times s and the acceleration bound times
    s^2 (each move's profile compressed in time by s).

    >>> ref = paper_reference(DT, duration=20.0)
    >>> fast = faster_reference(ref, 2.0)
    >>> bool(np.abs(fast.qd).max() > 1.5 * np.abs(ref.qd).max())
    True
    >>> bool(np.array_equal(fast.targets, ref.targets))
    True
    """
    return generate(reference.targets, DT, PAPER_MAX_VELOCITY * speed_scale,
                    PAPER_MAX_ACCELERATION * speed_scale ** 2, initial_position=reference.q[0])


def pretrained_estimator(arm: Arm, residual: bool = False, seed: int = 0, n_references: int = 4,
                         duration: float = 60.0, uncertainty=None):
    """An EMRAN (or TDE + EMRAN residual) trained online as in ``emran reproduce``
    (:func:`emran.study.training.train_online`) while it controls the arm along
    ``training_references(seed)``, the truth ``uncertainty`` (default: no payload) with the
    protocol's payloads, in the sector of the heaviest (from :meth:`Arm.bounds`)."""
    base = arm.scenarios["no_payload"].uncertainty if uncertainty is None else uncertainty
    bounds = arm.bounds(base.replace(payload_mass=max(TRAINING_PAYLOADS)))
    return trained_estimator(arm.model, bounds, lambda controller, ref, payload: arm.run(
        controller, base.replace(payload_mass=payload), seed, ref), seed, residual,
        n_references, duration)


def tuned_settings(name: str, chosen) -> dict:
    """The registered settings (:mod:`emran.study.registry`) of grid point ``chosen`` of
    :func:`tune`: a bandwidth omega for the computed torque (critically damped, Kp = omega^2,
    Kd = 2 omega), a (Lambda_c, K / phi) pair for the boundary-layer SMC.

    >>> tuned_settings(COMPUTED_TORQUE, 5.0)
    {'kp': 25.0, 'kd': 10.0}
    """
    if name == COMPUTED_TORQUE:
        return {"kp": chosen * chosen, "kd": 2.0 * chosen}
    slope, layer_gain = chosen
    return {"lambda_c": slope, "layer_gain": layer_gain}


def _tuned(name: str, arm: Arm, bounds, chosen):
    """Controller ``name`` at grid point ``chosen``, built as the registry builds it."""
    return registry.get(name).build(arm.model, bounds, DT, tuned_settings(name, chosen))


def build(name: str, arm: Arm, bounds, trained: dict, tuned: dict):
    """A fresh controller ``name`` for a scenario with sector ``bounds``: the computed torque
    and boundary-layer SMC at their ``tuned`` grid points, the others by
    :func:`emran.study.paper_arm.paper_controller` with a copy of the ``trained`` network
    (``"NN"``, ``"residual"``)."""
    if name in GRIDDED:
        return _tuned(name, arm, bounds, tuned[name])
    network = {NN_SMC: "NN", TDE_NN_SMC: "residual"}.get(name)
    estimator = None if network is None else copy.deepcopy(trained[network])
    return paper_controller(name, arm.model, bounds, arm.params.voltage_limit, estimator,
                             tuned.get(PID_RETUNED))


def _summed_iae(result) -> float:
    if not np.all(np.isfinite(result.q)):
        return math.inf
    inside = np.all((result.q >= WORKSPACE[:, 0] - 0.2) & (result.q <= WORKSPACE[:, 1] + 0.2))
    return float(np.sum(iae(result.tracking_error, DT))) if inside else math.inf


def tune(arm: Arm, quick: bool, tick) -> tuple[dict, dict]:
    """The documented grid searches on the tuning reference; returns (chosen, every score)."""
    duration = QUICK_DURATION if quick else 30.0
    # the training reference ``emran reproduce`` retunes its PID on
    ref = training_references(PID_TUNING_SEED, n=1, dt=DT, duration=duration)[0]
    unc = arm.scenarios["no_payload"].uncertainty
    bounds = arm.bounds(unc)
    bandwidths = (5.0, 20.0) if quick else CT_BANDWIDTHS
    grid = ((5.0, 20.0), (10.0, 40.0)) if quick else [(a, b) for a in BL_SLOPES
                                                      for b in BL_LAYER_GAINS]
    scores = {COMPUTED_TORQUE: {}, BOUNDARY_LAYER_SMC: {}}
    for name, points in ((COMPUTED_TORQUE, bandwidths), (BOUNDARY_LAYER_SMC, grid)):
        for point in points:
            scores[name][point] = _summed_iae(arm.run(_tuned(name, arm, bounds, point), unc, 0,
                                                      ref))
            tick()
    chosen = {name: min(tried, key=tried.get) for name, tried in scores.items()}
    if not quick:
        tried = {}
        for scale in ctl.PID_GAIN_SCALES:
            result = arm.run(ctl.pid(DT, arm.params.voltage_limit, scale), unc, 0, ref)
            tried[scale] = (iae(result.tracking_error, DT).tolist()
                            if math.isfinite(_summed_iae(result)) else None)
            tick()
        chosen[PID_RETUNED], scores[PID_RETUNED] = ctl.best_pid_scale(tried), tried
    return chosen, scores


def _train(arm, quick, uncertainty=None):
    n, duration = (1, QUICK_DURATION) if quick else (4, 60.0)
    return {"NN": pretrained_estimator(arm, False, 0, n, duration, uncertainty),
            "residual": pretrained_estimator(arm, True, 0, n, duration, uncertainty)}


def measure_fresh(make, work, repeats: int) -> Timing:
    """:func:`measure` of ``work(item)`` with a new ``make()`` item for every call, all built
    before timing starts (no warm-up call: it would need an item too, and the cold call is one).

    >>> made = []
    >>> timing = measure_fresh(lambda: made.append(0) or [], lambda item: item.append(1), 3)
    >>> len(made), timing.repeats
    (4, 3)
    """
    items = iter([make() for _ in range(repeats + 1)])
    return measure(lambda: work(next(items)), repeats=repeats, warmup=0)


def rows(values) -> list[np.ndarray]:
    """The rows of a recorded (N, n) series as N separate arrays, as a plant hands them out
    (feeding views of one big array instead costs microseconds per call more)."""
    return [np.array(row) for row in values]


def replay_controller(item) -> None:
    """Feed a controller recorded measurements: item = (controller, q, qd, windows), q and qd
    N arrays (n,) (see :func:`rows`), windows N (q_ref, qd_ref) pairs (3, n)."""
    controller, q, qd, windows = item
    for k, (q_ref, qd_ref) in enumerate(windows):
        controller.step(q[k], qd[k], q_ref, qd_ref)


def _controller_time(make, result, reference, steps, repeats) -> float:
    """Median us per step of a fresh controller alone, fed the first ``steps`` measurements."""
    windows = [reference.window(k) for k in range(steps)]
    q, qd = rows(result.q_measured[:steps]), rows(result.qd_measured[:steps])
    timing = measure_fresh(lambda: (make(), q, qd, windows), replay_controller, repeats)
    return timing.per(steps)[0]


def _timed_run(arm, controller, uncertainty, seed, reference=None):
    start = time.perf_counter()
    result = arm.run(controller, uncertainty, seed, reference)
    return result, (time.perf_counter() - start) / result.time.size


def main_table(arm, quick, trained, tuned, tick) -> dict:
    """IAE per joint, control total variation and loop time per step, per scenario."""
    seeds = (0,) if quick else (0, 1)
    replay_steps, repeats = (arm.reference.time.size, 1) if quick else (REPLAY_STEPS, 3)
    names = [n for n in TABLE if n != PID_RETUNED or n in tuned]
    out = {}
    for scenario, sc in arm.scenarios.items():
        bounds = arm.bounds(sc.uncertainty)
        for name in names:
            iaes, tvs, times = [], [], []
            for seed in seeds:
                res, per_step = _timed_run(arm, build(name, arm, bounds, trained, tuned),
                                           sc.uncertainty, seed)
                iaes.append(iae(res.tracking_error, DT))
                tvs.append(control_total_variation(res.u))
                times.append(per_step)
                if seed == seeds[0]:
                    alone = _controller_time(
                        lambda name=name, bounds=bounds: build(name, arm, bounds, trained, tuned),
                        res, arm.reference, replay_steps, repeats)
                tick()
            out[(name, scenario)] = {"iae": np.mean(iaes, axis=0).tolist(),
                                     "iae_seeds": np.array(iaes).tolist(),
                                     "tv": np.mean(tvs, axis=0).tolist(),
                                     "us_per_step": float(np.median(times) * 1e6),
                                     "controller_us_per_step": alone}
    return out


def sweeps(arm, quick, trained, tick) -> dict:
    """IAE of :data:`SWEPT` against sensor noise, reference speed and disturbance speed."""
    base = arm.scenarios["no_payload"].uncertainty
    disturbed = arm.scenarios["disturbance"].uncertainty
    noise = (0.0, 4.0) if quick else NOISE_LEVELS
    speed = (1.0, 2.0) if quick else SPEED_SCALES
    disturbance = (1.0, 8.0) if quick else DISTURBANCE_SPEEDUPS
    points = {
        "noise": [(v, scaled_uncertainty(base, noise=v), 1.0) for v in noise],
        "speed": [(v, base, v) for v in speed],
        "disturbance": [(v, disturbed.replace(disturbance_frequency=tuple(
            v * np.array(disturbed.disturbance_frequency))), 1.0) for v in disturbance],
    }
    out = {}
    for sweep, cases in points.items():
        table = {name: [] for name in SWEPT}
        for _, unc, speed_scale in cases:
            # (32)'s bounds see the disturbance through its amplitudes only
            bounds = arm.bounds(disturbed if sweep == "disturbance" else unc, speed_scale)
            reference = None if speed_scale == 1.0 else faster_reference(arm.reference,
                                                                         speed_scale)
            for name in SWEPT:
                res = arm.run(build(name, arm, bounds, trained, {}), unc, 0, reference)
                table[name].append(iae(res.tracking_error, DT).tolist())
                tick()
        out[sweep] = {"values": [c[0] for c in cases], "iae": table}
    return out


SWEEP_LABELS = {
    "noise": "sensor noise and quantisation (x the real hardware)",
    "speed": "reference speed bound (x 35 deg/s; acceleration x its square)",
    "disturbance": "disturbance frequencies (x 0.1 and 0.5 Hz; disturbance scenario)",
}


def _fmt(x, digits=2):
    return "inf" if not math.isfinite(x) else f"{x:.{digits}f}"


def _winner(values: dict) -> str:
    """The controller with the smallest summed IAE and its margin over the next best."""
    sums = {name: float(np.sum(v)) for name, v in values.items()}
    order = sorted(sums, key=sums.get)
    return f"{order[0]} ({sums[order[1]] / sums[order[0]]:.2f}x)"


def _text(quick, tuned, scores, table, sweep, arm, elapsed, figure) -> str:
    lines = [
        "On the arm, test reference and scenarios of `emran reproduce` "
        f"({arm.reference.time.size * DT:.0f} s reference{', quick mode' if quick else ''}); "
        "the protocol (tuning on a training reference only, online pre-training of the networks, "
        "sweeps) is in `emran.bench.controllers`' docstring. IAE in deg*s (q2 / q3), control "
        "total variation (TV) in V summed over the run, time per step of the whole loop "
        "(controller + 10 ms plant step + logging, median over the scenario's runs) and of the "
        "controller alone (its estimator included; a fresh controller fed the first seed's "
        "recorded measurements, median of repeats).", "",
        "**Tuning** (summed IAE on the training reference; chosen: computed torque omega = "
        f"{tuned[COMPUTED_TORQUE]} rad/s; boundary layer Lambda_c = "
        f"{tuned[BOUNDARY_LAYER_SMC][0]} 1/s, K/phi = {tuned[BOUNDARY_LAYER_SMC][1]} 1/s"
        + (f"; PID retuned x{tuned[PID_RETUNED]}" if PID_RETUNED in tuned else "")
        + "):", "",
        markdown_table(["computed torque omega", *scores[COMPUTED_TORQUE]],
                       [["summed IAE", *(_fmt(v) for v in scores[COMPUTED_TORQUE].values())]]),
        "",
        markdown_table(["boundary layer (Lambda_c, K/phi)", *scores[BOUNDARY_LAYER_SMC]],
                       [["summed IAE",
                         *(_fmt(v) for v in scores[BOUNDARY_LAYER_SMC].values())]]), ""]
    for scenario, sc in arm.scenarios.items():
        rows = []
        for name in TABLE:
            cell = table.get((name, scenario))
            if cell is None:
                continue
            rows.append([name, f"{_fmt(cell['iae'][0])} / {_fmt(cell['iae'][1])}",
                         f"{_fmt(cell['tv'][0], 1)} / {_fmt(cell['tv'][1], 1)}",
                         f"{cell['us_per_step']:.0f}", f"{cell['controller_us_per_step']:.1f}"])
        lines += [f"**{sc.title}**", "",
                  markdown_table(["controller", "IAE q2 / q3", "TV q2 / q3 (V)",
                                  "loop us/step", "controller alone us/step"], rows), ""]
    lines += ["**When is the network worth it over the time-delay estimate?** IAE q2 / q3 of "
              "the NN-SMC, the TDE-SMC and the ablation TDE+NN-SMC (the EMRAN learning the "
              "residual on top of the time-delay estimate, n_hat = n(k-1) + h(chi)); the last "
              "column names the smallest summed IAE and its margin over the next best.", ""]
    for name, data in sweep.items():
        rows = []
        for i, value in enumerate(data["values"]):
            cells = {c: data["iae"][c][i] for c in SWEPT}
            rows.append([value, *(f"{_fmt(v[0])} / {_fmt(v[1])}" for v in cells.values()),
                         _winner(cells)])
        lines += [f"*{SWEEP_LABELS[name]}*", "",
                  markdown_table(["x", *SWEPT, "best"], rows), ""]
    lines += [_findings(table, sweep, arm), ""]
    if figure is not None:
        lines += [f"![IAE against the sweeps]({figure})", ""]
    lines += [f"Section run time {elapsed:.0f} s."]
    return "\n".join(lines)


def _findings(table, sweep, arm) -> str:
    """Where each of NN-SMC, TDE-SMC and TDE+NN-SMC wins, counted from the figures."""
    wins = {name: [] for name in SWEPT}
    for scenario in arm.scenarios:
        sums = {n: float(np.sum(table[(n, scenario)]["iae"])) for n in SWEPT}
        wins[min(sums, key=sums.get)].append(f"the {scenario} scenario")
    for name, data in sweep.items():
        for i, value in enumerate(data["values"]):
            sums = {n: float(np.sum(data["iae"][n][i])) for n in SWEPT}
            wins[min(sums, key=sums.get)].append(f"{name} x{value}")
    best_overall = {}
    for scenario in arm.scenarios:
        sums = {n: float(np.sum(c["iae"])) for (n, sc), c in table.items() if sc == scenario}
        best_overall[scenario] = min(sums, key=sums.get)
    parts = ["**Findings** (counted from the tables above, summed IAE of both joints):"]
    for name, where in wins.items():
        parts.append(f"- {name} is best of the three in " + (", ".join(where) if where
                                                              else "**no case**") + ".")
    parts.append("- Best of all controllers per scenario: " + ", ".join(
        f"{sc}: {name}" for sc, name in best_overall.items()) + ".")
    for name in (COMPUTED_TORQUE, BOUNDARY_LAYER_SMC, PID_RETUNED):
        ratios = []
        for scenario in arm.scenarios:
            if (name, scenario) not in table:
                continue
            cell, tde = table[(name, scenario)], table[(TDE_SMC, scenario)]
            ratios.append(f"{scenario}: IAE x{np.sum(cell['iae']) / np.sum(tde['iae']):.2f}, "
                          f"TV x{np.sum(cell['tv']) / np.sum(tde['tv']):.1f}")
        if ratios:
            parts.append(f"- {name} against TDE-SMC (summed over the joints): "
                         + "; ".join(ratios) + ".")
    parts.append("- Times: the sliding mode controllers and the PID run compiled kernels; the "
                 "computed-torque and boundary-layer laws are plain numpy (a handful of array "
                 "operations per step), so their time per step is Python overhead, not "
                 "arithmetic, and would shrink the same way if compiled.")
    return "\n".join(parts)


def _plot(sweep, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(sweep), figsize=(4.2 * len(sweep), 3.6))
    for ax, (name, data) in zip(axes, sweep.items(), strict=True):
        for controller in SWEPT:
            values = np.array(data["iae"][controller])
            ax.plot(data["values"], values.sum(axis=1), marker="o", label=controller)
        ax.set_xlabel(SWEEP_LABELS[name].split(" (")[0] + " (x)")
        ax.set_ylabel("IAE q2 + q3 [deg s]")
        ax.set_yscale("log")
        if name == "disturbance":
            ax.set_xscale("log", base=2)
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def run(quick: bool = False, peers: bool = True, progress=None,
        figure_dir: str | Path | None = None) -> Section:
    """Benchmark section 4 (see the module docstring). ``peers`` is unused (no optional
    packages here). Without ``quick`` the sweep figure is written to ``figure_dir``
    (default ``benchmarks/`` under the current directory) as ``controllers_sweeps.png``."""
    started = time.perf_counter()
    arm = Arm.paper(QUICK_DURATION if quick else 60.0, coarse_bounds=quick)
    done = 0

    def tick():
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, None, "controllers")

    tuned, scores = tune(arm, quick, tick)
    trained = _train(arm, quick)
    table = main_table(arm, quick, trained, tuned, tick)
    sweep = sweeps(arm, quick, trained, tick)
    figure = None
    if not quick:
        folder = Path("benchmarks") if figure_dir is None else Path(figure_dir)
        _plot(sweep, folder / "controllers_sweeps.png")
        figure = "benchmarks/controllers_sweeps.png"
    elapsed = time.perf_counter() - started
    data = {
        "quick": quick, "duration_s": arm.reference.time.size * DT, "units": {
            "iae": "deg*s", "tv": "V", "us_per_step": "microseconds"},
        "tuning": {"chosen": {k: list(v) if isinstance(v, tuple) else v
                              for k, v in tuned.items()},
                   "scores": {name: {str(k): v for k, v in tried.items()}
                              for name, tried in scores.items()}},
        "table": {f"{name}/{scenario}": cell for (name, scenario), cell in table.items()},
        "sweeps": sweep,
        "neurons": {"NN": ctl.network_in(trained["NN"]).n_neurons,
                    "residual": ctl.network_in(trained["residual"]).n_neurons},
        "elapsed_s": elapsed,
    }
    return Section("Controllers a user would pick instead", _text(
        quick, tuned, scores, table, sweep, arm, elapsed, figure), data)
