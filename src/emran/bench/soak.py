"""Soak: the NN-SMC for 10^6 samples (2.8 h of arm time) with payload changes at random times.

The arm follows the test reference of ``emran reproduce`` over and over (60 s a lap, at rest at
the nominal posture where each lap ends and the next starts); each lap is a fresh plant with a
payload of 0, 1 or 2 kg picked up and dropped at random times of the lap and its own sensor-noise
seed, all drawn from one seeded generator. One controller and one network (starting empty,
learning all the time) run through every lap without a reset, so whatever grows, drifts or
leaks shows. Measured per tenth of the run: the largest tracking error, the largest network,
the resident memory (``VmRSS``) at its end; over the whole run: every non-finite value in the
voltages, states, uncertainty and estimate.
"""

from __future__ import annotations

import time

import numpy as np

from emran.bench._timing import Section, markdown_table
from emran.bench.controllers import Arm
from emran.bench.memory import rss_kib
from emran.experiments.controllers import new_network
from emran.experiments.runner import shared_controller
from emran.sim import simulate

__all__ = ["run", "soak"]

DT = 0.01
SOAK_SAMPLES = 10**6
QUICK_SAMPLES = 2 * 10**4
PAYLOADS = (0.0, 1.0, 2.0)
"""kg, drawn per lap."""
TENTHS = 10


def _lap_uncertainty(base, rng, lap_s: float):
    mass = float(rng.choice(PAYLOADS))
    if mass == 0.0:
        return base.replace(payload_mass=0.0)
    on, off = np.sort(rng.uniform(0.0, lap_s, 2))
    return base.replace(payload_mass=mass, payload_time=float(on),
                        payload_drop_time=float(max(off, on + DT)))


def soak(n_samples: int = SOAK_SAMPLES, seed: int = 0, coarse_bounds: bool = False) -> dict:
    """Run the soak for ``n_samples``; returns per-tenth and whole-run figures (JSON-ready).

    ``coarse_bounds`` computes the sector on the benchmark's coarse grid (seconds faster).

    >>> out = soak(300, coarse_bounds=True)
    >>> out["samples"], out["non_finite"]
    (300, 0)
    """
    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < TENTHS:
        raise ValueError(f"n_samples must be an integer >= {TENTHS}, got {n_samples!r}")
    arm = Arm.paper(coarse_bounds=coarse_bounds)
    base = arm.scenarios["no_payload"].uncertainty
    bounds = arm.bounds(base.replace(payload_mass=max(PAYLOADS)))
    network = new_network(seed=seed)
    controller = shared_controller("NN-SMC", arm.model, bounds, arm.params.voltage_limit,
                                   network)
    controller.reset()
    rng = np.random.default_rng(seed)
    lap = arm.reference.n_samples
    edges = np.linspace(0, n_samples, TENTHS + 1).round().astype(int)
    tenth_error = np.zeros(TENTHS)
    tenth_neurons = np.zeros(TENTHS, dtype=int)
    tenth_rss: list[int | None] = [None] * TENTHS
    non_finite, done, laps, payload_changes = 0, 0, 0, 0
    started = time.perf_counter()
    while done < n_samples:
        steps = min(lap, n_samples - done)
        truth = _lap_uncertainty(base, rng, lap * DT)
        payload_changes += 2 if truth.payload_mass > 0.0 else 0
        plant = arm.plant(truth, int(rng.integers(2**31)))
        result = simulate(plant, controller, arm.reference, duration=steps * DT,
                          reset_controller=False)
        for series in (result.u, result.q, result.qd, result.n, result.n_hat):
            non_finite += int(series.size - np.isfinite(series).sum())
        error = np.degrees(np.abs(result.tracking_error).max(axis=1))
        sample = done + np.arange(steps)
        tenth = np.searchsorted(edges, sample, side="right") - 1
        np.maximum.at(tenth_error, tenth, error)
        np.maximum.at(tenth_neurons, tenth, result.n_neurons)
        done += steps
        laps += 1
        for i in np.unique(tenth):
            if edges[i + 1] <= done:
                tenth_rss[i] = rss_kib()
    elapsed = time.perf_counter() - started
    rss = [r for r in tenth_rss if r is not None]
    return {
        "samples": done, "laps": laps, "payload_changes": payload_changes, "seed": seed,
        "arm_time_h": done * DT / 3600.0, "non_finite": non_finite,
        "max_error_deg": tenth_error.tolist(), "max_neurons": tenth_neurons.tolist(),
        "rss_kib": tenth_rss,
        "rss_growth_after_first_tenth_kib": (rss[-1] - rss[0]) if len(rss) > 1 else None,
        "final_neurons": int(network.n_neurons),
        "elapsed_s": elapsed, "us_per_sample": 1e6 * elapsed / done,
    }


def run(quick: bool = False, peers: bool = True, progress=None) -> Section:
    """Benchmark section: the soak (:data:`QUICK_SAMPLES` with ``quick``). ``peers`` unused."""
    out = soak(QUICK_SAMPLES if quick else SOAK_SAMPLES, coarse_bounds=quick)
    rows = [(f"{10 * i}-{10 * (i + 1)} %", f"{out['max_error_deg'][i]:.3f}",
             out["max_neurons"][i], "-" if out["rss_kib"][i] is None else out["rss_kib"][i])
            for i in range(TENTHS)]
    growth = out["rss_growth_after_first_tenth_kib"]
    text = "\n".join([
        f"The NN-SMC for {out['samples']} samples ({out['arm_time_h']:.2f} h of arm time, "
        f"{out['laps']} laps of the test reference, {out['payload_changes']} payload pick-ups "
        f"and drops at random times, seed {out['seed']}), one network learning throughout. "
        f"Non-finite values anywhere: {out['non_finite']}. Resident memory grew by "
        f"{'-' if growth is None else growth} KiB after the first tenth; the network ended with "
        f"{out['final_neurons']} neurons; {out['us_per_sample']:.1f} us per closed-loop sample "
        f"(controller, learner and plant).", "",
        markdown_table(["part of the run", "max |e| [deg]", "max neurons", "VmRSS [KiB]"], rows),
    ])
    return Section("Soak: 10^6 samples of the NN-SMC", text, out)
