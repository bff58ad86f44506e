"""Timing and reporting helpers shared by every benchmark case."""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Section", "Timing", "machine_facts", "markdown_table", "measure", "measure_together"]


@dataclass(frozen=True)
class Timing:
    """Seconds per call: the median, min and max over ``repeats`` runs after warm-up, and the
    cold first call (compilation included when nothing was cached)."""

    median: float
    min: float
    max: float
    cold: float
    repeats: int

    def per(self, n: int, unit: float = 1e-6) -> tuple[float, float, float]:
        """(median, min, max) per one of ``n`` items inside a call, in ``unit`` (default us)."""
        return tuple(v / n / unit for v in (self.median, self.min, self.max))


def measure(fn, repeats: int = 7, warmup: int = 1) -> Timing:
    """Time ``fn()`` once cold, ``warmup`` times more unrecorded, then ``repeats`` times."""
    return measure_together({"fn": fn}, repeats, warmup)["fn"]


def measure_together(fns: dict, repeats: int = 7, warmup: int = 1) -> dict:
    """:func:`measure` of every function of ``fns`` ({name: fn}) side by side: each is timed
    once cold and warmed up, then the repeats go round, one call of each in turn, so that a
    slower spell of a shared machine falls on all of them and not on one (their ratios are
    what a table compares). Returns {name: Timing}."""
    cold = {}
    for name, fn in fns.items():
        start = time.perf_counter()
        fn()
        cold[name] = time.perf_counter() - start
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    times = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: Timing(float(np.median(t)), float(min(t)), float(max(t)), cold[name],
                         repeats) for name, t in times.items()}


@dataclass
class Section:
    """One part of BENCHMARKS.md: a title, markdown text and the figures behind it (for JSON)."""

    title: str
    text: str
    data: dict = field(default_factory=dict)


def markdown_table(header, rows) -> str:
    lines = ["| " + " | ".join(str(h) for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def machine_facts() -> dict:
    """CPU model, cores, Python and the versions of the numerical stack."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    facts = {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
             "platform": platform.platform()}
    for module in ("numpy", "scipy", "numba", "mujoco", "emran"):
        try:
            facts[module] = __import__(module).__version__
        except ImportError:
            facts[module] = "not installed"
    return facts
