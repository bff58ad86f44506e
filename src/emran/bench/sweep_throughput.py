"""Benchmark section: sweep throughput, the run core on Dask.

- **Runs per second per worker** for the 2-link 60 s run of each sliding mode controller of
  the sweep (:func:`emran.study.run.execute`, warm caches, in this process), all through the
  compiled closed loop (:mod:`emran.study.compiled`; the NN controllers' network learns inside
  it), and, beside them, the same runs through :func:`emran.sim.simulate` (what they cost
  before). The goal for the NN-SMC: >= 20 runs/s per worker.
- **Scaling**: the same batch of TDE-SMC and NN-SMC runs on an embedded ``LocalCluster`` of 1
  and of 2 single-threaded worker processes (the goal: >= 1.8x from 1 to 2); each cluster is
  warmed first (one run per worker), so the figures are steady-state throughput.
- **Dask's overhead per task**: a batch of empty tasks on the 1-worker cluster, seconds per
  task (the cost a run pays on top of its own time).
- **numba's cache shared**: the compiled loop's dispatcher in each worker reports how many of
  its signatures were compiled there rather than loaded from the on-disk cache (0 expected:
  this process warmed the cache before the workers started).
"""

from __future__ import annotations

import os
import time

import numpy as np

from emran.bench._timing import Section, markdown_table, measure
from emran.study.closed_loop import run_closed_loop
from emran.study.compiled import compilations
from emran.study.names import NN_SMC, SMC, TDE_NN_SMC, TDE_SMC
from emran.study.run import RunSpec, execute, prepare

__all__ = ["run"]

CONTROLLERS = (SMC, TDE_SMC, NN_SMC, TDE_NN_SMC)
GOAL_RUNS_PER_S = 20.0
"""Runs per second per worker the 2-link 60 s NN-SMC run should reach (issue 10)."""
QUICK_DURATION = 5.0
"""Seconds of reference in quick mode (the structure is tested, not the figures)."""


def _spec(name: str, duration: float, seed: int = 0) -> RunSpec:
    settings = {"training_runs": 1, "training_duration": 10.0} if "NN" in name else {}
    return RunSpec(name, settings, duration=duration, seed=seed)


def _python_loop(spec: RunSpec):
    params, truth, controller, reference = prepare(spec)
    return run_closed_loop(controller, spec.plant, params, truth, spec.seed, reference)


def _cpu_seconds(fn, repeats: int) -> float:
    """The median CPU time of ``fn()`` in this process (what a run costs its worker, apart
    from the time the machine's other jobs take the core: wall time on a loaded machine
    overstates it)."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return float(np.median(times))


def _nothing(i):
    return i


def _cluster_figures(specs, workers: int, n_empty: int) -> dict:
    from emran.sweep.engine import cluster_client, evaluate

    with cluster_client(workers=workers) as client:
        # warm every worker: imports, caches, the first compiled call
        client.run(execute, specs[0])
        start = time.perf_counter()
        evaluate(client, specs)
        elapsed = time.perf_counter() - start
        figures = {"runs": len(specs), "seconds": elapsed, "runs_per_s": len(specs) / elapsed,
                   "compiled_in_workers": sum(client.run(compilations).values())}
        if workers == 1:
            start = time.perf_counter()
            client.gather(client.map(_nothing, range(n_empty), pure=False))
            figures["overhead_s_per_task"] = (time.perf_counter() - start) / n_empty
    return figures


def run(quick: bool = False, peers: bool = True, progress=None) -> Section:
    """The section (see the module docstring); ``peers`` is unused."""
    duration = QUICK_DURATION if quick else 60.0
    cores = os.cpu_count() or 1
    repeats = 1 if quick else 5
    per_run = {}
    for i, name in enumerate(CONTROLLERS):
        if progress is not None:
            progress(i, len(CONTROLLERS) + 2, name)
        spec = _spec(name, duration)
        execute(spec)  # caches: sector, reference, trained network
        timing = measure(lambda spec=spec: execute(spec), repeats=repeats)
        per_run[name] = {"core_s": timing.median, "core_runs_per_s": 1.0 / timing.median,
                         "core_cpu_s": _cpu_seconds(lambda spec=spec: execute(spec), repeats)}
        python = measure(lambda spec=spec: _python_loop(spec), repeats=repeats)
        per_run[name]["simulate_s"] = python.median
    n_batch = 8 if quick else 40
    batch = [_spec(name, duration, seed) for seed in range(n_batch // 2)
             for name in (TDE_SMC, NN_SMC)]
    scaling = {}
    for workers in (1, 2):
        if progress is not None:
            progress(len(CONTROLLERS) + workers - 1, len(CONTROLLERS) + 2, f"{workers} workers")
        scaling[workers] = _cluster_figures(batch, workers, 50 if quick else 500)
    speedup = scaling[2]["runs_per_s"] / scaling[1]["runs_per_s"]
    rows = [[name, f"{1e3 * f['core_s']:.1f}", f"{f['core_runs_per_s']:.1f}",
             f"{1e3 * f['core_cpu_s']:.1f}", f"{1e3 * f['simulate_s']:.1f}",
             f"{f['simulate_s'] / f['core_s']:.1f}x"]
            for name, f in per_run.items()]
    nn = per_run[NN_SMC]
    verdict = (f"The NN-SMC run {'misses' if nn['core_runs_per_s'] < GOAL_RUNS_PER_S else 'meets'}"
               f" the goal of {GOAL_RUNS_PER_S:g} runs/s per worker: "
               f"{nn['core_runs_per_s']:.1f} runs/s ({1e3 * nn['core_s']:.1f} ms a run; "
               f"{1e3 * nn['core_cpu_s']:.1f} ms of CPU, {1 / nn['core_cpu_s']:.1f} runs per "
               f"CPU-second) on {cores} cores at load average {os.getloadavg()[0]:.1f}.")
    text = "\n".join([
        verdict, "",
        f"One run = {duration:g} s of the paper's test reference on the 2-link arm (no-payload "
        f"scenario), in this process with warm caches; median of {repeats}.", "",
        markdown_table(["controller", "ms per run (run core)", "runs/s per worker",
                        "CPU ms per run", "ms per run through simulate()", "speed-up"], rows),
        "",
        f"Scaling on an embedded LocalCluster ({cores} cores here), {len(batch)} runs "
        "(TDE-SMC and NN-SMC alternating):", "",
        markdown_table(["workers", "runs/s", "s", "signatures compiled in workers"],
                       [[w, f"{f['runs_per_s']:.2f}", f"{f['seconds']:.2f}",
                         f["compiled_in_workers"]] for w, f in scaling.items()]), "",
        f"Speed-up from 1 to 2 workers: {speedup:.2f}x (goal >= 1.8x). Dask's overhead: "
        f"{1e3 * scaling[1]['overhead_s_per_task']:.2f} ms per empty task on 1 worker."])
    return Section("Sweep throughput", text,
                   {"duration_s": duration, "per_run": per_run, "scaling": scaling,
                    "speedup_1_to_2": speedup, "cores": cores})
