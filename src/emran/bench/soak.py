"""Soak: the NN-SMC for 10^6 samples (2.8 h of arm time) with payload changes at random times.

The arm follows the test reference of ``emran reproduce`` over and over (60 s a lap, at rest at
the nominal posture where each lap ends and the next starts); each lap is a fresh plant with a
payload of 0, 1 or 2 kg picked up and dropped at random times of the lap and its own sensor-noise
seed, all drawn from one seeded generator. One controller and one network (starting empty,
learning all the time) run through every lap without a reset, so whatever grows, drifts or
leaks shows. Measured per tenth of the run: the largest tracking error, the largest network,
the resident memory (``VmRSS``) at its end; over the whole run: every non-finite value in the
voltages, states, uncertainty and estimate, and the verdicts of :func:`checks` (the error within
a bound set by the first tenth, the network no longer growing).
"""

from __future__ import annotations

import time

import numpy as np

from emran.bench._timing import Section, markdown_table
from emran.bench.controllers import Arm
from emran.bench.memory import rss_kib
from emran.sim import simulate
from emran.study.controllers import (
    network_config,
    network_in,
    new_network,
    shipped_estimate,
)
from emran.study.names import NN_SMC, TDE_SMC
from emran.study.paper_arm import paper_controller

__all__ = ["checks", "run", "section", "soak"]

DT = 0.01
SOAK_SAMPLES = 10**6
QUICK_SAMPLES = 2 * 10**4
ARMS = ((NN_SMC, None), (NN_SMC, 20), (TDE_SMC, None))
"""(controller, max_neurons) of each soak: the experiments' network as it is (None: its own
cap), the same with a cap of 20 neurons (the size above which the tuning's objective penalises
a network), and the time-delay estimate (no network) to tell the network's share from the
law's."""
PAYLOADS = (0.0, 1.0, 2.0)
"""kg, drawn per lap."""
TENTHS = 10
ERROR_GROWTH = 3.0
"""The run's error is bounded when no tenth's largest |e| exceeds this many times the first
tenth's: the first tenth already holds payload changes, so a controller that does not degrade
stays near it, and one that drifts or diverges leaves it."""


def checks(max_error_deg, max_neurons, cap: int | None = None) -> dict:
    """The soak's verdicts from its per-tenth figures: the error bound (``ERROR_GROWTH`` times
    the first tenth's largest |e|), whether every tenth kept within it, and whether the network
    stopped growing (no tenth of the second half above the first half's largest size, or, for
    a network with a neuron ``cap``, never above the cap: it cannot grow past it, so reaching
    it later is not growth without end).

    >>> checks([1.0, 2.9, 2.0, 1.0], [5, 8, 8, 7])["error_bounded"]
    True
    >>> checks([1.0, 3.1, 2.0, 1.0], [5, 8, 9, 7])
    {'error_bound_deg': 3.0, 'error_bounded': False, 'neurons_bounded': False}
    >>> checks([1.0, 1.0, 1.0, 1.0], [5, 8, 10, 10], cap=10)["neurons_bounded"]
    True
    """
    bound = ERROR_GROWTH * float(max_error_deg[0])
    half = len(max_neurons) // 2
    stopped = max(max_neurons[half:]) <= max(max_neurons[:half])
    return {"error_bound_deg": bound,
            "error_bounded": bool(max(max_error_deg) <= bound),
            "neurons_bounded": bool(stopped or (cap is not None
                                                and max(max_neurons) <= cap))}


def _lap_uncertainty(base, rng, lap_s: float):
    mass = float(rng.choice(PAYLOADS))
    if mass == 0.0:
        return base.replace(payload_mass=0.0)
    on, off = np.sort(rng.uniform(0.0, lap_s, 2))
    return base.replace(payload_mass=mass, payload_time=float(on),
                        payload_drop_time=float(max(off, on + DT)))


def soak(n_samples: int = SOAK_SAMPLES, seed: int = 0, coarse_bounds: bool = False,
         controller: str = NN_SMC, max_neurons: int | None = None, network=None) -> dict:
    """Run the soak for ``n_samples``; returns per-tenth and whole-run figures (JSON-ready).

    ``controller`` is "NN-SMC" (its network :func:`~emran.study.controllers.
    network_config`, its cap replaced by ``max_neurons`` unless None, made the shipped
    NN-SMC's estimate by :func:`~emran.study.controllers.shipped_estimate`) or "TDE-SMC";
    the laps (payloads, times, noise
    seeds) depend on ``seed`` only, so every arm of :data:`ARMS` sees the same ones.
    ``coarse_bounds`` computes the sector on the benchmark's coarse grid (seconds faster).
    ``network`` runs the NN-SMC with this estimator (one with ``n_neurons``, itself or behind
    adapters, e.g. a network of other settings wrapped to record every step,
    ``tools/soak_probe.py``) instead of a fresh one of ``network_config`` and ``max_neurons``.

    >>> out = soak(300, coarse_bounds=True)
    >>> out["samples"], out["non_finite"]
    (300, 0)
    """
    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < TENTHS:
        raise ValueError(f"n_samples must be an integer >= {TENTHS}, got {n_samples!r}")
    if controller not in (NN_SMC, TDE_SMC):
        raise ValueError(f"controller must be 'NN-SMC' or 'TDE-SMC', got {controller!r}")
    if network is not None and (controller != NN_SMC or network_in(network) is None):
        raise ValueError("network: an estimator with n_neurons, for the NN-SMC only")
    arm = Arm.paper(coarse_bounds=coarse_bounds)
    base = arm.scenarios["no_payload"].uncertainty
    bounds = arm.bounds(base.replace(payload_mass=max(PAYLOADS)))
    if controller == NN_SMC and network is None:
        config = network_config()
        if max_neurons is not None:
            config = config.replace(max_neurons=max_neurons)
        max_neurons = config.max_neurons
        network = shipped_estimate(new_network(seed=seed, config=config))
    name = controller
    controller = paper_controller(name, arm.model, bounds, arm.params.voltage_limit, network)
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
        "controller": name, "max_neurons_cap": max_neurons,
        "samples": done, "laps": laps, "payload_changes": payload_changes, "seed": seed,
        "arm_time_h": done * DT / 3600.0, "non_finite": non_finite,
        "max_error_deg": tenth_error.tolist(), "max_neurons": tenth_neurons.tolist(),
        **checks(tenth_error.tolist(), tenth_neurons.tolist(), _cap(network)),
        "rss_kib": tenth_rss,
        "rss_growth_after_first_tenth_kib": (rss[-1] - rss[0]) if len(rss) > 1 else None,
        "final_neurons": None if network is None else int(network_in(network).n_neurons),
        "elapsed_s": elapsed, "us_per_sample": 1e6 * elapsed / done,
    }


def _cap(network) -> int | None:
    """The neuron cap of the soak's network (None without a network or a cap)."""
    config = getattr(network_in(network), "config", None) if network is not None else None
    return getattr(config, "max_neurons", None)


def _label(out: dict) -> str:
    cap = out["max_neurons_cap"]
    return out["controller"] + ("" if out["final_neurons"] is None else
                                f", max_neurons {cap if cap is not None else 'none'}")


def run(quick: bool = False, peers: bool = True, progress=None) -> Section:
    """Benchmark section: every arm of :data:`ARMS` (:data:`QUICK_SAMPLES` with ``quick``).
    ``peers`` unused."""
    return section([soak(QUICK_SAMPLES if quick else SOAK_SAMPLES, coarse_bounds=quick,
                         controller=name, max_neurons=cap) for name, cap in ARMS])


def section(outs: list[dict]) -> Section:
    """The soak's section from the outputs of :func:`soak` (one per arm, a TDE-SMC among them):
    the verdicts, the figures, the per-tenth table."""
    first = outs[0]
    tde_worst = max(next(o for o in outs if o["controller"] == TDE_SMC)["max_error_deg"])
    parts = [f"{first['samples']} samples per arm ({first['arm_time_h']:.2f} h of arm time, "
             f"{first['laps']} laps of the test reference, {first['payload_changes']} payload "
             f"pick-ups and drops at random times, the same for every arm, seed "
             f"{first['seed']}), one controller and one network learning throughout, never "
             "reset. Arms whose error left its bound first, then by the final error.", ""]
    # unfavourable first: the arms whose error left its bound, then by the final error
    for out in sorted(outs, key=lambda o: (o["error_bounded"], -o["max_error_deg"][-1])):
        growth = out["rss_growth_after_first_tenth_kib"]
        neurons = ("no network" if out["final_neurons"] is None
                   else f"the network ended with {out['final_neurons']} neurons")
        bounded = ("within" if out["error_bounded"] else "NOT within")
        grows = ("" if out["final_neurons"] is None else
                 "; the network " + ("stopped growing" if out["neurons_bounded"] else
                                     "was still growing in the second half"))
        parts += [f"**{_label(out)}**: the error is {bounded} {ERROR_GROWTH:g} x the first "
                  f"tenth's in every tenth ({out['error_bound_deg']:.2f} deg){grows}; "
                  + ("" if out["controller"] == TDE_SMC else
                     f"worst tenth {max(out['max_error_deg']) / tde_worst:.1f} x TDE-SMC's; ")
                  + f"non-finite values anywhere: {out['non_finite']}; "
                  f"max |e| {out['max_error_deg'][0]:.2f} deg in the first tenth, "
                  f"{max(out['max_error_deg']):.2f} at most, {out['max_error_deg'][-1]:.2f} in "
                  f"the last; {neurons}; resident memory grew by "
                  f"{'-' if growth is None else growth} KiB after the first tenth; "
                  f"{out['us_per_sample']:.1f} us per closed-loop sample.", ""]
    rows = [(f"{10 * i}-{10 * (i + 1)} %",
             *(f"{o['max_error_deg'][i]:.3f}" for o in outs),
             *(o["max_neurons"][i] for o in outs if o["final_neurons"] is not None),
             *("-" if o["rss_kib"][i] is None else o["rss_kib"][i] for o in outs))
            for i in range(TENTHS)]
    header = ["part of the run", *(f"max |e| [deg] {_label(o)}" for o in outs),
              *(f"max neurons {_label(o)}" for o in outs if o["final_neurons"] is not None),
              *(f"VmRSS [KiB] {_label(o)}" for o in outs)]
    parts.append(markdown_table(header, rows))
    return Section("Soak: 10^6 samples of the NN-SMC", "\n".join(parts),
                   {_label(o): o for o in outs})
