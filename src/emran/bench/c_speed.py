"""Real-time figures of the C controller: step time, worst case, memory footprint.

The controller of ``emran export`` (the NN-SMC: the sliding mode law with an EMRAN estimate) is
built with the system's C compiler and timed call by call in C (``bench_step.c``, one
``clock_gettime`` pair around each ``emran_smc_step``) over a closed loop with a stand-in plant,
for the 2-link arm (chi of 6 inputs, 2 outputs) and a 6-joint arm (18 inputs, 6 outputs), each
with a network grown to 12 neurons that can neither grow nor prune (``max_neurons = 12``,
``prune_threshold = 0``, as in ``learner_speed``): every step learns (the winner AEKF update),
predicts and applies the law. The nominal model's f and g are inputs of the step and not timed.
The footprint is ``sizeof(emran_net) + emran_net_memory() + sizeof(emran_smc)`` with
``EMRAN_MAX_JOINTS`` equal to the joints.
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from emran.bench._timing import Section, markdown_table
from emran.control import PAPER_TABLE2
from emran.export.build import C_FLAGS, SOURCES, find_compiler
from emran.export.header import export
from emran.export.settings import ControllerSettings
from emran.network import EMRAN, EMRANConfig
from emran.network.backends import memory_bytes

__all__ = ["ARMS", "GOAL_US", "footprints", "run", "time_controller"]

GOAL_US = 1.0
ARMS = (("2-link", 2), ("6-joint", 6))
N_NEURONS = 12
CAPACITIES = (12, 25, 50, 100)


def _grown_network(n_joints, n_neurons, seed=0):
    """An EMRAN (3 n inputs, n outputs) grown to ``n_neurons`` that can neither grow nor prune."""
    cfg = EMRANConfig.paper(max_neurons=n_neurons, prune_threshold=0.0)
    net = EMRAN(3 * n_joints, n_joints, cfg, seed=seed)
    rng = np.random.default_rng(seed + 1)
    while net.n_neurons < n_neurons:
        x = rng.uniform(-1.0, 1.0, 3 * n_joints)
        net.learn_one(x, np.sin(x[:n_joints] + x[n_joints : 2 * n_joints]))
    return net


def _settings(n_joints):
    theta = list(PAPER_TABLE2["theta"]) if n_joints == 2 else [0.3] * n_joints
    lambda_ = np.diag([PAPER_TABLE2["lambda_"][0]] * n_joints).tolist()
    return ControllerSettings(dt=0.01, Lambda=lambda_, alpha=PAPER_TABLE2["alpha"],
                              theta=tuple(theta), rho_s=1.0, g_M=12.0, rho_g=1.0,
                              voltage_limit=(10.0,) * n_joints, estimator="nn")


def time_controller(n_joints, n_neurons=N_NEURONS, steps=10**6, folder=None):
    """Export the controller, build ``bench_step.c`` with it and run it: its JSON as a dict."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(folder or tmp)
        _grown_network(n_joints, n_neurons).save(work / "net.npz")
        (work / "smc.json").write_text(_settings(n_joints).to_json())
        out = export(work / "smc.json", work / "c", work / "net.npz")
        driver = resources.files("emran.export") / "templates" / "bench_step.c"
        (out / "bench_step.c").write_text(driver.read_text(encoding="utf-8"))
        exe = out / "bench_step"
        subprocess.run([find_compiler(), *C_FLAGS, f"-DEMRAN_MAX_JOINTS={n_joints}",
                        f"-DSTEPS={steps}", f"-I{out}", str(out / "bench_step.c"),
                        *(str(out / s) for s in SOURCES), "-o", str(exe), "-lm"],
                       check=True, capture_output=True)
        done = subprocess.run([str(exe)], check=True, capture_output=True, text=True)
        return json.loads(done.stdout)


def footprints(n_joints, sizeof_net, sizeof_smc):
    """Bytes of a controller with a network of each capacity, winner and full update."""
    rows = []
    for capacity in CAPACITIES:
        for winner in (True, False):
            net = memory_bytes(EMRANConfig.paper(winner_only=winner), 3 * n_joints, n_joints,
                               capacity)
            rows.append({"capacity": capacity, "winner_only": winner,
                         "bytes": sizeof_net + net + sizeof_smc})
    return rows


def run(quick=False, peers=True, progress=None):
    steps = 10**5 if quick else 10**6
    data = {"steps": steps, "neurons": N_NEURONS, "goal_us": GOAL_US, "arms": {}}
    rows, foot_rows = [], []
    for name, n in ARMS:
        r = time_controller(n, steps=steps)
        r["footprint_bytes"] = r["sizeof_net"] + r["net_memory"] + r["sizeof_smc"]
        r["footprints"] = footprints(n, r["sizeof_net"], r["sizeof_smc"])
        data["arms"][name] = r
        rows.append([name, f"{3 * n} / {n}", r["neurons"], f"{r['median_ns'] / 1e3:.3f}",
                     f"{r['mean_ns'] / 1e3:.3f}", f"{r['p99_ns'] / 1e3:.3f}",
                     f"{r['p999_ns'] / 1e3:.3f}", f"{r['max_ns'] / 1e3:.1f}",
                     "yes" if r["median_ns"] / 1e3 <= GOAL_US else "no",
                     f"{r['footprint_bytes']:,}"])
        foot_rows += [[name, f["capacity"], "winner" if f["winner_only"] else "full",
                       f"{f['bytes']:,}"] for f in r["footprints"]]
    clock = min(r["clock_pair_ns"] for r in data["arms"].values())
    text = [f"`emran_smc_step` of the exported NN-SMC (winner AEKF-EMRAN at {N_NEURONS} neurons "
            f"that neither grow nor prune, so every step learns, predicts and applies the law), "
            f"timed call by call in C over {steps:,} steps of a closed loop with a stand-in "
            f"plant (f and g are inputs, not timed); one clock reading pair costs {clock} ns and "
            "is included. The CPU is shared with other jobs, so the worst case includes their "
            "preemptions; the median is the controller's own cost. Goal: <= "
            f"{GOAL_US:g} us a step.", "",
            markdown_table(["arm", "chi / n", "neurons", "median us", "mean us", "p99 us",
                            "p99.9 us", "max us", "median <= goal", "footprint B"], rows), "",
            "Footprint (sizeof(emran_net) + emran_net_memory() + sizeof(emran_smc), "
            "EMRAN_MAX_JOINTS = joints; the full update stores the full P):", "",
            markdown_table(["arm", "max neurons", "update", "bytes"], foot_rows)]
    return Section("C controller (real time)", "\n".join(text), data)
