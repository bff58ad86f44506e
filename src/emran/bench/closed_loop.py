"""Benchmark section 2: the closed loop's speed, and where its time goes.

For the standard SMC, the TDE-SMC and the NN-SMC (an ``EMRAN(6, 2)`` with the paper's AEKF
configuration, trained online beforehand as ``emran reproduce`` does, so that it holds about a
dozen neurons and keeps learning), on the no-payload scenario:

- the whole paper run (the 60 s test reference, 6000 steps of :func:`emran.sim.simulate`) with
  the analytic plant and with MuJoCo, and the time per control step it implies (estimator +
  controller + 10 ms plant step + the loop's logging);
- each part alone, replayed from a recorded run: the plant's ``step`` (the recorded voltages),
  the controller's ``step`` with its estimator (the recorded measurements), the estimator's
  ``learn_one`` + ``predict_one`` (the recorded input patterns), the nominal model's ``f`` and
  ``g``, the reference's ``window``; what is left of the loop is the simulator's own bookkeeping;
- a cProfile of one NN-SMC run (functions by own time), to say where the time goes.

Every figure is a median over repeated runs after a cold first run (min and max beside); each
repeat uses fresh plants, controllers and copies of the trained network.
"""

from __future__ import annotations

import copy
import cProfile
import os
import pstats
import time

import numpy as np

from emran.bench._timing import Section, Timing, markdown_table, measure
from emran.bench.controllers import (
    Arm,
    build,
    measure_fresh,
    pretrained_estimator,
    replay_controller,
    rows,
)
from emran.study.closed_loop import DT
from emran.study.controllers import network_in
from emran.study.names import NN_SMC, SMC, TDE_SMC

__all__ = ["run"]

CONTROLLERS = (SMC, TDE_SMC, NN_SMC)
TARGET_STEP_US = 20.0
TARGET_RUN_S = {"analytic": 0.2, "mujoco": 0.5}
PAPER_STEPS = 6000
QUICK_DURATION = 2.0
"""Seconds of reference in quick mode (the structure is tested, not the figures)."""


def _controller(name, arm, bounds, network):
    """A fresh ``name`` of :data:`CONTROLLERS`, the NN-SMC with a copy of ``network``."""
    return build(name, arm, bounds, {"NN": network}, {})


def _replay_plant(item):
    plant, q0, voltages = item
    plant.reset(q0)
    for u in voltages:
        plant.step(u)


def _replay_estimator(item):
    estimator, chi, n = item
    for k in range(1, len(chi)):
        estimator.learn_one(chi[k - 1], n[k])
        estimator.predict_one(chi[k])


def _patterns(controller, q, qd, windows):
    """chi(k) and n(k-1) of (33) the controller saw, from one untimed replay."""
    chi, n = [], []
    for k, (q_ref, qd_ref) in enumerate(windows):
        controller.step(q[k], qd[k], q_ref, qd_ref)
        chi.append(np.array(controller.last.chi))
        n.append(np.array(controller.last.n))
    return chi, n


def _profile(arm, controller, uncertainty, top: int = 10) -> list[list]:
    """The ``top`` functions by own time in one closed-loop run: name, calls, us per step."""
    profiler = cProfile.Profile()
    profiler.enable()
    result = arm.run(controller, uncertainty, 0)
    profiler.disable()
    steps = result.time.size
    stats = pstats.Stats(profiler).stats
    rows = sorted(stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    out = []
    for (path, line, func), (_, calls, own, cumulative, _) in rows:
        where = path.split("site-packages/")[-1].split("src/")[-1]
        out.append([f"`{where}:{line}({func})`", calls, f"{own / steps * 1e6:.1f}",
                    f"{cumulative / steps * 1e6:.1f}"])
    return out


def _us(timing: Timing, n: int) -> tuple[float, float, float]:
    return timing.per(n)


def _cell(values) -> str:
    median, low, high = values
    return f"{median:.1f} ({low:.1f}-{high:.1f})"


def run(quick: bool = False, peers: bool = True, progress=None) -> Section:
    """Benchmark section 2 (see the module docstring); ``peers`` is unused."""
    started = time.perf_counter()
    repeats = 1 if quick else 3
    duration = QUICK_DURATION if quick else PAPER_STEPS * DT
    arm = Arm.paper(duration, coarse_bounds=quick)
    mujoco = arm.with_plant("mujoco")
    unc = arm.scenarios["no_payload"].uncertainty
    bounds = arm.bounds(unc)
    network = pretrained_estimator(arm, seed=0, n_references=1 if quick else 4,
                                   duration=QUICK_DURATION if quick else 60.0)
    steps = arm.reference.time.size
    windows = [arm.reference.window(k) for k in range(steps)]
    q0 = arm.reference.q[0]

    figures: dict = {"steps": steps, "neurons": network_in(network).n_neurons, "loop": {},
                     "parts": {}}
    for i, name in enumerate(CONTROLLERS):
        if progress is not None:
            progress(i, len(CONTROLLERS), name)
        loop = {}
        for kind, setup in (("analytic", arm), ("mujoco", mujoco)):
            timing = measure_fresh(
                lambda setup=setup, name=name: (setup, _controller(name, arm, bounds, network)),
                lambda item: item[0].run(item[1], unc, 0), repeats)
            loop[kind] = {"run_s": (timing.median, timing.min, timing.max),
                          "cold_s": timing.cold, "us_per_step": _us(timing, steps)}
        figures["loop"][name] = loop

        recorded = arm.run(_controller(name, arm, bounds, network), unc, 0)
        q, qd = rows(recorded.q_measured), rows(recorded.qd_measured)
        parts = {"controller": _us(measure_fresh(
            lambda name=name, q=q, qd=qd: (_controller(name, arm, bounds, network), q, qd,
                                           windows),
            replay_controller, repeats), steps)}
        if name == NN_SMC:
            chi, n = _patterns(_controller(name, arm, bounds, network), q, qd, windows)
            parts["estimator"] = _us(measure_fresh(
                lambda chi=chi, n=n: (copy.deepcopy(network), chi, n), _replay_estimator,
                repeats), steps - 1)
        figures["parts"][name] = parts

    voltages = rows(recorded.u)
    for kind, setup in (("analytic", arm), ("mujoco", mujoco)):
        figures["parts"][f"plant ({kind})"] = _us(measure_fresh(
            lambda setup=setup: (setup.plant(unc, 0), q0, voltages), _replay_plant, repeats),
            steps)
    sample_q, sample_qd = q[steps // 2], qd[steps // 2]

    f_and_g = getattr(arm.model, "f_and_g", None)

    def model_calls():
        for _ in range(steps):
            if f_and_g is None:
                arm.model.f(sample_q, sample_qd)
                arm.model.g(sample_q)
            else:
                f_and_g(sample_q, sample_qd)

    def windows_calls():
        for k in range(steps):
            arm.reference.window(k)

    figures["parts"]["nominal f + g"] = _us(measure(model_calls, repeats), steps)
    figures["parts"]["reference window"] = _us(measure(windows_calls, repeats), steps)
    profile = _profile(arm, _controller(NN_SMC, arm, bounds, network), unc)
    figures["profile_nn_smc"] = profile
    figures["load_average"] = os.getloadavg()
    figures["elapsed_s"] = time.perf_counter() - started
    return Section("Closed-loop speed", _text(figures, quick, repeats), figures)


def _text(fig, quick, repeats) -> str:
    steps = fig["steps"]
    parts = fig["parts"]
    lines = [
        f"No-payload scenario, {steps} steps ({steps * DT:.0f} s"
        f"{', quick mode: a 60 s run is estimated as 6000 x the time per step' if quick else ''}"
        f"); median (min-max) of {repeats} run(s) after a cold one; the NN-SMC's EMRAN was "
        f"trained online beforehand and holds {fig['neurons']} neurons. Load average while "
        f"measuring: {', '.join(f'{v:.1f}' for v in fig['load_average'])} "
        "(other processes share the cores; the figures are upper bounds).", "",
        "**Whole loop** (`emran.sim.simulate`, estimator + controller + plant + logging):", ""]
    rows = []
    verdicts = []
    for name, loop in fig["loop"].items():
        row = [name]
        for kind in ("analytic", "mujoco"):
            per_step = loop[kind]["us_per_step"]
            run_s = per_step[0] * PAPER_STEPS * 1e-6
            row += [_cell(per_step), f"{run_s:.3f}", f"{loop[kind]['cold_s']:.2f}"]
            verdicts.append((name, kind, per_step[0], run_s))
        rows.append(row)
    lines += [markdown_table(
        ["controller", "analytic us/step", "analytic 60 s run (s)", "analytic cold run (s)",
         "MuJoCo us/step", "MuJoCo 60 s run (s)", "MuJoCo cold run (s)"], rows), ""]
    lines += ["**Each part alone** (replayed from a recorded run, us per step):", ""]
    part_rows = []
    for name in fig["loop"]:
        for part, values in parts[name].items():
            label = f"{name} controller step (estimator included)" if part == "controller" \
                else f"{name}: EMRAN learn_one + predict_one"
            part_rows.append([label, _cell(values)])
    for part in ("plant (analytic)", "plant (mujoco)", "nominal f + g", "reference window"):
        part_rows.append([part, _cell(parts[part])])
    lines += [markdown_table(["part", "us/step"], part_rows), ""]
    lines += ["**Targets**:", ""]
    for name, kind, per_step, run_s in verdicts:
        if kind == "analytic":
            lines.append(f"- {name}, analytic: {per_step:.1f} us/step "
                         f"({'met' if per_step <= TARGET_STEP_US else 'missed'}, target "
                         f"<= {TARGET_STEP_US:.0f}); 60 s run {run_s:.3f} s "
                         f"({'met' if run_s <= TARGET_RUN_S[kind] else 'missed'}, target "
                         f"<= {TARGET_RUN_S[kind]} s).")
        else:
            lines.append(f"- {name}, MuJoCo: 60 s run {run_s:.3f} s "
                         f"({'met' if run_s <= TARGET_RUN_S[kind] else 'missed'}, target "
                         f"<= {TARGET_RUN_S[kind]} s).")
    mujoco_plant = parts["plant (mujoco)"][0]
    mujoco_run = mujoco_plant * PAPER_STEPS * 1e-6
    verdict = "more than" if mujoco_run > TARGET_RUN_S["mujoco"] else "within"
    lines += ["", f"MuJoCo's plant alone takes {mujoco_plant:.0f} us per step "
              f"({mujoco_run:.2f} s per 60 s run: {verdict} the {TARGET_RUN_S['mujoco']} s "
              "target by itself), for its 10 RK4 substeps of 1 ms per 10 ms sample.",
              "", _where_the_time_goes(fig), "",
              "**cProfile of one NN-SMC run** (analytic plant; own time and cumulative time per "
              "step, us; profiling inflates every figure):", "",
              markdown_table(["function", "calls", "own us/step", "cumulative us/step"],
                             fig["profile_nn_smc"])]
    return "\n".join(lines)


def _where_the_time_goes(fig) -> str:
    """The NN-SMC's analytic step split into its parts, largest first."""
    parts = fig["parts"]
    total = fig["loop"][NN_SMC]["analytic"]["us_per_step"][0]
    controller = parts[NN_SMC]["controller"][0]
    estimator = parts[NN_SMC]["estimator"][0]
    shares = {"EMRAN (learn + predict)": estimator,
              "sliding mode law without the EMRAN (incl. nominal f, g)": controller - estimator,
              "  of which nominal f + g": parts["nominal f + g"][0],
              "analytic plant step (RK4 + sensors)": parts["plant (analytic)"][0],
              "reference window": parts["reference window"][0]}
    shares["simulator bookkeeping (rest of the loop)"] = total - (
        controller + parts["plant (analytic)"][0] + parts["reference window"][0])
    rows = [[k, f"{v:.1f}", f"{100 * v / total:.0f} %"] for k, v in shares.items()]
    return ("**Where the NN-SMC's time goes** (analytic, "
            f"{total:.1f} us per step in the loop; the parts are timed apart, so their sum "
            "can differ from the loop's by the timing noise, and a negative rest is that "
            "noise):\n\n"
            + markdown_table(["part", "us/step", "share"], rows))
