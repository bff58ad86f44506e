"""Benchmark section: n-joint robots (Pinocchio nominal model, MuJoCo truth, 6-joint NN-SMC).

- the nominal model's ``f_and_g`` (Pinocchio: B^-1 and C qd + G, then (24)) per call, on the
  Puma 560 and UR5 (6 joints) and the Panda (7), at the arm's home posture;
- one 6-joint NN-SMC step: the sliding mode controller on the Puma 560's Pinocchio model with an
  ``EMRAN(18, 6)`` holding 20 neurons (grown on random patterns, growth and pruning then stopped
  so that it keeps 20), replayed on the measurements of a recorded closed-loop run; the step
  includes ``f_and_g``, ``learn_one`` and ``predict_one``;
- a 60 s Puma 560 NN-SMC run on the MuJoCo plant (no-payload scenario of
  :class:`emran.study.robot_setup.RobotSetup`, the network cold-started), the whole
  :func:`emran.sim.simulate` loop.

Medians over repeats after a cold first run; each repeat uses fresh plants, controllers and
copies of the network.
"""

from __future__ import annotations

import copy
import os
import time

import numpy as np

from emran.bench._timing import Section, markdown_table, measure
from emran.network import EMRAN, EMRANConfig
from emran.robots import PinocchioModel, load
from emran.study.closed_loop import DT
from emran.study.names import NN_SMC_COLD
from emran.study.robot_setup import RobotSetup
from emran.trajectory import joint_space_reference

__all__ = ["run"]

TARGET_STEP_US = 50.0
TARGET_MODEL_US = 10.0
TARGET_RUN_S = 3.0
NEURONS = 20
MODEL_CALLS = 2000
RUN_SECONDS = 60.0
QUICK_RUN_SECONDS = 5.0


def network_with(n_inputs, n_outputs, neurons, seed=0):
    """An EMRAN holding exactly ``neurons`` neurons: grown on random patterns with thresholds
    that accept every novelty, then frozen in size (growth capped, pruning off)."""
    config = EMRANConfig.paper(max_neurons=neurons, pruning=False, error_threshold=1e-12,
                               rms_threshold=1e-12, distance_threshold=1e-12)
    net = EMRAN(n_inputs, n_outputs, config=config, seed=seed)
    rng = np.random.default_rng(seed)
    while net.n_neurons < neurons:
        net.learn_one(rng.uniform(-1, 1, n_inputs), rng.uniform(-1, 1, n_outputs))
    return net


def _model_calls(model, q, qd):
    for _ in range(MODEL_CALLS):
        model.f_and_g(q, qd)


def _replay(item):
    controller, q, qd, windows = item
    for k, (q_ref, qd_ref) in enumerate(windows):
        controller.step(q[k], qd[k], q_ref, qd_ref)


def run(quick: bool = False, peers: bool = True, progress=None) -> Section:
    """The section (see the module docstring); ``peers`` is unused."""
    started = time.perf_counter()
    repeats = 1 if quick else 5
    figures: dict = {"f_and_g_us": {}, "targets": {"step_us": TARGET_STEP_US,
                                                    "f_and_g_us": TARGET_MODEL_US,
                                                    "run_s": TARGET_RUN_S}}
    for name in ("puma560", "ur5", "panda"):
        robot = load(name)
        model = PinocchioModel(robot)
        q, qd = np.array(robot.home), np.full(robot.n_joints, 0.1)
        timing = measure(lambda model=model, q=q, qd=qd: _model_calls(model, q, qd), repeats)
        figures["f_and_g_us"][name] = timing.per(MODEL_CALLS)

    setup = RobotSetup("puma560", quick=True)
    seconds = QUICK_RUN_SECONDS if quick else RUN_SECONDS
    reference = joint_space_reference(setup.robot.home, setup.robot.q_limits, DT, seconds)
    network = network_with(18, 6, NEURONS)
    recorded = setup.run(setup.sliding_mode("no_payload", copy.deepcopy(network)), "no_payload",
                         0, reference)
    steps = reference.time.size
    windows = [reference.window(k) for k in range(steps)]
    q = [np.array(v) for v in recorded.q_measured]
    qd = [np.array(v) for v in recorded.qd_measured]
    step = measure(lambda: _replay((setup.sliding_mode("no_payload", copy.deepcopy(network)), q,
                                    qd, windows)), repeats)
    figures["nn_smc_step_us"] = step.per(steps)
    figures["neurons"] = NEURONS

    def whole_run():
        controller = setup.controller(NN_SMC_COLD, "no_payload", seed=0)
        setup.run(controller, "no_payload", 0, reference)

    loop = measure(whole_run, repeats)
    figures["run_s"] = (loop.median * RUN_SECONDS / seconds, loop.min * RUN_SECONDS / seconds,
                        loop.max * RUN_SECONDS / seconds)
    figures["run_seconds_measured"] = seconds
    # the process's CPU time of one run: what the run costs when the cores are not shared
    cpu = time.process_time()
    whole_run()
    figures["run_cpu_s"] = (time.process_time() - cpu) * RUN_SECONDS / seconds
    figures["load_average"] = os.getloadavg()
    figures["elapsed_s"] = time.perf_counter() - started
    return Section("n-joint robots", _text(figures, quick, repeats), figures)


def _cell(values, digits=1):
    median, low, high = values
    return f"{median:.{digits}f} ({low:.{digits}f}-{high:.{digits}f})"


def _verdict(value, target):
    return f"{'met' if value <= target else 'missed'}, target <= {target:g}"


def _text(fig, quick, repeats):
    rows = [[f"`PinocchioModel.f_and_g`, {name}", _cell(v), _verdict(v[0], TARGET_MODEL_US)]
            for name, v in fig["f_and_g_us"].items()]
    rows.append([f"NN-SMC step, Puma 560 (EMRAN 18 -> 6, {fig['neurons']} neurons)",
                 _cell(fig["nn_smc_step_us"]), _verdict(fig["nn_smc_step_us"][0],
                                                        TARGET_STEP_US)])
    rows.append(["60 s Puma 560 NN-SMC run on MuJoCo (s)", _cell(fig["run_s"], 2),
                 _verdict(fig["run_s"][0], TARGET_RUN_S)])
    rows.append(["... its CPU time (s, one run)", f"{fig['run_cpu_s']:.2f}",
                 _verdict(fig["run_cpu_s"], TARGET_RUN_S)])
    scaled = (f" (quick mode: {fig['run_seconds_measured']:g} s measured, scaled to 60 s)"
              if quick else "")
    return "\n".join([
        f"Median (min-max) of {repeats} run(s) after a cold one{scaled}; load average "
        f"{', '.join(f'{v:.1f}' for v in fig['load_average'])} (shared cores: upper bounds).",
        "", markdown_table(["case", "us per call / step (s for the run)", "target"], rows)])
