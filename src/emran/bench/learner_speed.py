"""Learner speed: time per ``predict_one`` + ``learn_one`` step at a fixed network size.

A network is grown to L neurons on a smooth 6-input, 2-output stream with ``max_neurons = L``
(at the cap a novel sample updates instead of growing) and ``prune_threshold = 0`` (no
normalised output is below 0, so nothing is pruned, yet the pruning bookkeeping still runs
every step). The timed stream is the same distribution, so the size stays L while every step
does the work of a real one.
"""

from __future__ import annotations

import cProfile
import json
import math
import pstats
import subprocess
import sys
import time

import numpy as np

from emran.bench._timing import Section, markdown_table, measure, measure_together
from emran.network import EMRAN, EMRANConfig

__all__ = ["OUTPUT_SHAPES", "VARIANTS", "block_steps", "cold_start", "fixed_size_network",
           "online_network", "output_cost", "output_stream", "run", "smooth_stream",
           "step_timing"]

N_INPUTS, N_OUTPUTS = 6, 2
SIZES = (1, 5, 12, 25, 50, 100)
QUICK_SIZES = (1, 12, 50)
VARIANTS = (("c", True, True), ("c", True, False), ("c", False, True), ("c", False, False),
            ("numpy", True, True), ("numpy", True, False), ("numpy", False, True),
            ("numpy", False, False))
"""(backend, winner_only, adaptive) of every timed learner."""

TARGET_US, TARGET_RATIO = 5.0, 10.0
BATCH_TARGET_US = 1.5  # learn_many, per sample, winner update at 12 neurons (issue 9)
BATCH_ESTIMATORS = ("windowed", "vb")


def smooth_stream(n_samples, seed=0):
    """x uniform in [-1, 1]^6, y = (sin(x0 + x1) + x4 x5, cos(x2 x3) - x4 / 2): (N, 6), (N, 2).

    >>> X, Y = smooth_stream(4)
    >>> X.shape, Y.shape
    ((4, 6), (4, 2))
    """
    X = np.random.default_rng(seed).uniform(-1.0, 1.0, (n_samples, N_INPUTS))
    Y = np.c_[np.sin(X[:, 0] + X[:, 1]) + X[:, 4] * X[:, 5],
              np.cos(X[:, 2] * X[:, 3]) - X[:, 4] / 2]
    return X, Y


def fixed_size_network(n_neurons, winner_only=True, adaptive=True, backend=None, seed=0,
                       noise_estimator="windowed"):
    """An EMRAN (6 inputs, 2 outputs) grown to ``n_neurons`` that can neither grow nor prune.

    >>> fixed_size_network(5, backend="numpy").n_neurons
    5
    """
    cfg = EMRANConfig.paper(winner_only=winner_only, adaptive=adaptive, max_neurons=n_neurons,
                            prune_threshold=0.0, noise_estimator=noise_estimator)
    net = EMRAN(N_INPUTS, N_OUTPUTS, cfg, seed=seed, backend=backend)
    X, Y = smooth_stream(200 * n_neurons, seed=seed + 1)
    for x, y in zip(X, Y, strict=True):
        if net.n_neurons == n_neurons:
            return net
        net.learn_one(x, y)
    raise RuntimeError(f"the stream grew only {net.n_neurons} of {n_neurons} neurons")


def _stepper(net, X, Y):
    pairs = list(zip(X, Y, strict=True))

    def steps():
        for x, y in pairs:
            net.predict_one(x)
            net.learn_one(x, y)
    return steps


def block_steps(net, X, Y, block_seconds):
    """Steps of a block of ``predict_one`` + ``learn_one`` calls lasting about
    ``block_seconds`` (from one step's time; at least 3, at most the rows of X)."""
    start = time.perf_counter()
    _stepper(net, X[:1], Y[:1])()
    one = max(time.perf_counter() - start, 1e-7)
    return int(min(max(block_seconds / one, 3), X.shape[0]))


def step_timing(net, X, Y, repeats, block_seconds):
    """Timing of one predict_one + learn_one step, blocks of steps sized to ``block_seconds``."""
    n = block_steps(net, X, Y, block_seconds)
    timing = measure(_stepper(net, X[:n], Y[:n]), repeats=repeats, warmup=1)
    return timing, n


def cold_start():
    """Seconds for ``import emran`` and for the first and second steps, in a fresh interpreter."""
    code = (
        "import time, json\n"
        "t0 = time.perf_counter()\n"
        "import numpy as np\n"
        "from emran import EMRAN\n"
        "t1 = time.perf_counter()\n"
        "net = EMRAN(6, 2, seed=0)\n"
        "x, y = np.full(6, 0.1), np.zeros(2)\n"
        "t2 = time.perf_counter(); net.predict_one(x); net.learn_one(x, y)\n"
        "t3 = time.perf_counter(); net.predict_one(x); net.learn_one(x, y)\n"
        "t4 = time.perf_counter()\n"
        "print(json.dumps({'import': t1 - t0, 'first_step': t3 - t2, 'second_step': t4 - t3}))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1:]}
    return json.loads(done.stdout)


def _profile(net, X, Y, top=8):
    """cProfile of the step loop: the functions where the time goes, by own time."""
    profiler = cProfile.Profile()
    steps = _stepper(net, X, Y)
    profiler.runcall(steps)
    stats = pstats.Stats(profiler)
    total = stats.total_tt
    rows = []
    for (file, line, name), (_, ncalls, tottime, _, _) in sorted(
            stats.stats.items(), key=lambda kv: -kv[1][2])[:top]:
        where = f"{file.rsplit('/', 2)[-1]}:{line}({name})" if line else name
        rows.append((f"`{where}`", ncalls, f"{tottime / X.shape[0] * 1e6:.2f}",
                     f"{100 * tottime / total:.0f} %"))
    return rows, total / X.shape[0] * 1e6


def call_floor(repeats=7):
    """Microseconds of two calls that do nothing: a numba function taking seven arrays (what
    dispatching a kernel with the learner's arguments costs) and ``numpy.empty(4)`` (a yardstick
    of this interpreter's speed)."""
    import numba

    @numba.njit(cache=False)
    def nothing(a, b, c, d, e, f, g):
        return 0

    arrays = [np.zeros(4) for _ in range(7)]
    nothing(*arrays)
    n = 20000

    def dispatch():
        for _ in range(n):
            nothing(*arrays)

    def empty():
        for _ in range(n):
            np.empty(4)
    return {"numba_dispatch_7_arrays_us": measure(dispatch, repeats).per(n)[0],
            "numpy_empty_us": measure(empty, repeats).per(n)[0]}


def batch_timing(sizes, repeats, X, Y):
    """Microseconds per sample of ``learn_many`` over the whole of X, Y (one compiled call) at
    each size, winner update, for each estimator of :data:`BATCH_ESTIMATORS`."""
    out = {}
    for estimator in BATCH_ESTIMATORS:
        out[estimator] = {}
        for L in sizes:
            net = fixed_size_network(L, noise_estimator=estimator)
            timing = measure(lambda net=net: net.learn_many(X, Y), repeats=repeats, warmup=1)
            if net.n_neurons != L:
                raise RuntimeError(f"learn_many {estimator}: the size changed from {L}")
            med, lo, hi = timing.per(X.shape[0])
            out[estimator][L] = {"median_us": med, "min_us": lo, "max_us": hi}
    return out


OUTPUT_SHAPES = ((18, 6), (21, 7))
"""(inputs, outputs) of the many-output timing: a 6-joint arm's and a 7-joint arm's inverse
dynamics, (q, qdot, qddot) -> tau."""
OUTPUT_NEURONS = 25  # the online preset's cap
OUTPUT_TARGET = 3.0  # issue 25: n outputs with the tail at <= 3x the cost of one


def output_stream(n_samples, n_inputs, n_outputs, seed=0):
    """x uniform in [-1, 1]^m, y_i = sin(2 x_i) + x_(m-1-i): a smooth map with a linear part.

    >>> [a.shape for a in output_stream(3, 4, 2)]
    [(3, 4), (3, 2)]
    """
    X = np.random.default_rng(seed).uniform(-1.0, 1.0, (n_samples, n_inputs))
    return X, np.sin(2 * X[:, :n_outputs]) + X[:, ::-1][:, :n_outputs]


def online_network(n_inputs, n_outputs, per_output, n_neurons=OUTPUT_NEURONS, seed=0):
    """``EMRANConfig.online()`` grown to ``n_neurons`` (its cap) that no longer prunes, with
    the linear tail's covariance joint or per output (PAPER-NOTES 31)."""
    cfg = EMRANConfig.online(max_neurons=n_neurons, prune_threshold=0.0,
                             tail_per_output=per_output)
    net = EMRAN(n_inputs, n_outputs, cfg, seed=seed)
    X, Y = output_stream(400 * n_neurons, n_inputs, n_outputs, seed=seed + 1)
    for x, y in zip(X, Y, strict=True):
        if net.n_neurons == n_neurons:
            return net
        net.learn_one(x, y)
    raise RuntimeError(f"the stream grew only {net.n_neurons} of {n_neurons} neurons")


def output_cost(repeats, block_seconds):
    """Per-step and ``learn_many`` microseconds of the online preset at 1 and at n outputs,
    the tail's covariance joint and per output, for each shape of :data:`OUTPUT_SHAPES`: the
    four learners of a shape timed side by side (:func:`measure_together`), since the table's
    figures are their ratios."""
    out = {}
    for m, n in OUTPUT_SHAPES:
        X, Y = output_stream(4000, m, n, seed=98)
        Xb = X[:2000]
        fns, nets = {}, {}
        for outputs in (1, n):
            for per_output in (False, True):
                key = (outputs, per_output)
                net, Yo = online_network(m, outputs, per_output), Y[:, :outputs]
                k = block_steps(net, X, Yo, block_seconds)
                nets[key] = net, k
                fns[key, "step"] = _stepper(net, X[:k], Yo[:k])
                fns[key, "learn_many"] = (lambda net=net, Xb=Xb, Yb=Yo[:2000]:
                                          net.learn_many(Xb, Yb))
        timings = measure_together(fns, repeats=repeats, warmup=1)
        for (outputs, per_output), (net, k) in nets.items():
            name = f"{m}x{outputs}, {'per output' if per_output else 'joint'}"
            if net.n_neurons != OUTPUT_NEURONS:
                raise RuntimeError(f"{name}: the size changed")
            out[name] = {"inputs": m, "outputs": outputs, "per_output": per_output,
                         "step_us": timings[(outputs, per_output), "step"].per(k)[0],
                         "learn_many_us": timings[(outputs, per_output), "learn_many"].per(2000)[0]}
    return out


def _output_section(cost):
    """The many-output table and its verdicts, from :func:`output_cost`'s figures."""
    rows, verdict = [], []
    for m, n in OUTPUT_SHAPES:
        one = cost[f"{m}x1, per output"]
        for outputs in (1, n):
            for mode in ("joint", "per output"):
                c = cost[f"{m}x{outputs}, {mode}"]
                rows.append([m, outputs, mode, _fmt(c["step_us"]),
                             f"{c['step_us'] / one['step_us']:.2f}",
                             _fmt(c["learn_many_us"]),
                             f"{c['learn_many_us'] / one['learn_many_us']:.2f}"])
        many, joint = cost[f"{m}x{n}, per output"], cost[f"{m}x{n}, joint"]
        ratio = many["step_us"] / one["step_us"]
        met = "met" if ratio <= OUTPUT_TARGET else "missed"
        verdict.append(
            f"- {m} inputs, {n} outputs, per-output tail blocks: **{ratio:.2f}x** one output's "
            f"step (target <= {OUTPUT_TARGET:g}x): **{met}**; "
            f"{many['learn_many_us'] / one['learn_many_us']:.2f}x inside `learn_many`, where "
            f"no Python call is shared. The joint tail block costs "
            f"{joint['step_us'] / one['step_us']:.1f}x.")
    return [
        f"Many outputs: `EMRANConfig.online()` at its cap of {OUTPUT_NEURONS} neurons, the linear "
        "tail's covariance one block over [lambda_0, A] (`joint`, the preset) or one block per "
        "output (`tail_per_output=True`, PAPER-NOTES 31); ratios against one output with the "
        "same inputs and per-output blocks (one output is one block either way). The four "
        "learners of a shape are timed side by side, one run of each in turn, so that a "
        "slower spell of the machine falls on all four.", "",
        markdown_table(["inputs", "outputs", "tail covariance", "step us", "x one output",
                        "learn_many us", "x one output"], rows), "", *verdict]


def _label(backend, winner, adaptive):
    return f"{backend}, {'winner' if winner else 'full'}, {'AEKF' if adaptive else 'EKF'}"


def _fmt(us):
    return f"{us:.3g}"


def run(quick=False, peers=True, progress=None):
    """Time every variant of :data:`VARIANTS` at every size; ratios against the targets."""
    sizes = QUICK_SIZES if quick else SIZES
    repeats, block = (3, 0.002) if quick else (7, 0.05)
    X, Y = smooth_stream(4000, seed=99)
    cold = cold_start()
    data = {"sizes": list(sizes), "repeats": repeats, "cold": cold, "timings": {}}
    rows = []
    for k, (backend, winner, adaptive) in enumerate(VARIANTS):
        label = _label(backend, winner, adaptive)
        cells, per = [], {}
        for L in sizes:
            if progress is not None:
                progress(k, len(VARIANTS), f"{label} L={L}")
            net = fixed_size_network(L, winner, adaptive, backend)
            timing, n = step_timing(net, X, Y, repeats, block)
            if net.n_neurons != L:
                raise RuntimeError(f"{label}: the size changed from {L} to {net.n_neurons}")
            med, lo, hi = timing.per(n)
            per[L] = {"median_us": med, "min_us": lo, "max_us": hi, "steps_per_run": n}
            cells.append(f"{_fmt(med)} ({_fmt(lo)}-{_fmt(hi)})")
        data["timings"][label] = per
        rows.append([label, *cells])

    t = data["timings"]
    win, full = t[_label("c", True, True)], t[_label("c", False, True)]  # the default backend
    mid = 12 if 12 in sizes else sizes[len(sizes) // 2]
    cmp_size = 50 if 50 in sizes else sizes[-1]
    at12 = win[mid]["median_us"]
    ratio = full[cmp_size]["median_us"] / win[cmp_size]["median_us"]
    ratio_ekf = (t[_label("c", False, False)][cmp_size]["median_us"]
                 / t[_label("c", True, False)][cmp_size]["median_us"])
    big = sizes[-1]
    slope = (math.log(win[big]["median_us"] / win[mid]["median_us"]) / math.log(big / mid))
    numpy_ratio = t[_label("numpy", True, True)][mid]["median_us"] / at12
    data["ratios"] = {f"winner_aekf_c_us_at_{mid}": at12,
                      f"full_over_winner_aekf_at_{cmp_size}": ratio,
                      f"full_over_winner_ekf_at_{cmp_size}": ratio_ekf,
                      f"winner_loglog_slope_{mid}_to_{big}": slope,
                      f"numpy_over_c_winner_aekf_at_{mid}": numpy_ratio}

    verdict = [
        f"- Winner AEKF (C, the default backend) at {mid} neurons: median **{at12:.2f} us** "
        f"per step (target <= {TARGET_US:g} us): **{'met' if at12 <= TARGET_US else 'missed'}**.",
        f"- Full over winner update at {cmp_size} neurons (C): **{ratio:.1f}x** with the AEKF, "
        f"{ratio_ekf:.1f}x with the EKF (target >= {TARGET_RATIO:g}x): "
        f"**{'met' if min(ratio, ratio_ekf) >= TARGET_RATIO else 'missed'}**.",
        f"- Winner cost against size: log-log slope {slope:.2f} from {mid} to {big} neurons "
        f"(time x{win[big]['median_us'] / at12:.2f} for neurons x{big / mid:.3g}; target: at most "
        f"linear, slope <= 1): **{'met' if slope <= 1.0 else 'missed'}**.",
        f"- The C step is {numpy_ratio:.0f}x faster than the numpy reference (winner AEKF, "
        f"{mid} neurons).",
    ]
    batch = batch_timing(sizes, repeats, X[:2000], Y[:2000])
    data["learn_many"] = batch
    at12_batch = batch["windowed"][mid]["median_us"]
    data["ratios"][f"learn_many_winner_aekf_us_at_{mid}"] = at12_batch
    verdict.append(
        f"- `learn_many` (one compiled call over a 2000-sample stream, winner update) at {mid} "
        f"neurons: **{at12_batch:.2f} us** per sample with the paper's AEKF, "
        f"{batch['vb'][mid]['median_us']:.2f} us with the \"vb\" estimator (target <= "
        f"{BATCH_TARGET_US:g} us): **{'met' if at12_batch <= BATCH_TARGET_US else 'missed'}**; "
        f"{at12 / at12_batch:.1f}x faster than the `predict_one` + `learn_one` loop.")
    batch_rows = [[f"learn_many, winner, {est}",
                   *(_fmt(batch[est][L]["median_us"]) for L in sizes)] for est in batch]
    if "error" in cold:
        verdict.append(f"- Cold start in a fresh interpreter failed: {cold['error']}.")
    else:
        verdict.append(
            f"- Cold start in a fresh interpreter (the default backend, C: nothing to compile): "
            f"`import emran` {cold['import'] * 1e3:.0f} ms, first step "
            f"{cold['first_step'] * 1e3:.1f} ms, second step {cold['second_step'] * 1e6:.1f} us.")

    text = [
        "Median time per `predict_one` + `learn_one` step in microseconds (min-max over "
        f"{repeats} runs after one warm-up run; each run is a block of steps lasting about "
        f"{block * 1e3:g} ms), 6 inputs, 2 outputs, network size held fixed (grown with "
        "`max_neurons` = L, `prune_threshold` = 0: no growth, no pruning, the novelty and "
        "pruning checks still run). The Python loop and the input checks of the public "
        "methods are included: this is what a caller sees.", "",
        markdown_table(["backend, update, filter", *(f"L = {L}" for L in sizes)],
                       rows + batch_rows), "",
        *verdict,
    ]
    data["many_outputs"] = output_cost(repeats, block)
    text += ["", *_output_section(data["many_outputs"])]
    if at12 > TARGET_US:
        prof_rows, prof_total = _profile(fixed_size_network(mid), X[:2000], Y[:2000])
        floor = call_floor(repeats)
        data["profile_us_per_step"] = prof_total
        data["call_floor"] = floor
        text += ["", f"Where the time of a {mid}-neuron winner AEKF step goes (cProfile over "
                 f"2000 steps, {prof_total:.1f} us per step under the profiler, which inflates "
                 "the Python-level calls):", "",
                 markdown_table(["function", "calls", "own us/step", "share"], prof_rows), "",
                 "Yardsticks measured in the same process: calling a numba function that does "
                 "nothing with seven array arguments costs "
                 f"{floor['numba_dispatch_7_arrays_us']:.2f} us, `numpy.empty(4)` "
                 f"{floor['numpy_empty_us']:.2f} us. A step makes two "
                 "kernel calls (`predict`, `learn`) and two `numpy.empty` calls, plus the "
                 "Python-level work of the public methods (argument checks, the `LearnStep` "
                 "tuple): on this machine that fixed cost alone is a large part of the budget, "
                 "whatever the kernels compute. A caller that needs the last microseconds would "
                 "have to run the loop inside compiled code."]
    return Section("Learner speed", "\n".join(text), data)
