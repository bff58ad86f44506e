"""Memory: peak resident set size of a long learner run and of ``emran reproduce``.

Each run happens in a fresh interpreter so that its peak is its own: a wrapper process reads its
only child's ``ru_maxrss`` (``RUSAGE_CHILDREN``, KiB on Linux), and the learner child also
samples its current RSS (``VmRSS`` of ``/proc/self/status``) at checkpoints, so that a flat
profile after the network size settles is visible.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time

import numpy as np

from emran.bench._timing import Section, markdown_table

__all__ = ["learner_run", "reproduce_run", "rss_kib", "run", "run_child"]

CHECKPOINTS = (0.01, 0.25, 0.5, 0.75, 1.0)


def rss_kib(field="VmRSS"):
    """``field`` (VmRSS: now, VmHWM: peak) of this process in KiB, or None off Linux."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def learner_run(n_steps, seed=0):
    """Run an EMRAN (paper preset, 6 inputs, 2 outputs) for ``n_steps`` on a periodic stream.

    The inputs follow incommensurate sines (a trajectory, like the controller's input pattern),
    so the network size settles. Returns the RSS, peak RSS and size at :data:`CHECKPOINTS`.
    Inputs are generated in chunks, so the run itself allocates nothing that grows.

    >>> learner_run(200)["checkpoints"][-1]["step"]
    200
    """
    from emran import EMRAN

    net = EMRAN(6, 2, seed=seed)
    phase = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, 6)
    freq = np.array([1.0, np.sqrt(2.0), np.sqrt(3.0), 0.5 * np.sqrt(5.0), 0.7, 0.3]) * 0.01
    marks = sorted({max(1, round(f * n_steps)) for f in CHECKPOINTS})
    out, k, chunk = [], 0, 10000
    start = time.perf_counter()
    while k < n_steps:
        t = np.arange(k, min(k + chunk, n_steps))[:, None]
        X = np.sin(freq * t + phase)
        Y = np.c_[np.sin(X[:, 0] + X[:, 1]) * X[:, 2], np.cos(X[:, 3] - X[:, 4]) * X[:, 5]]
        for x, y in zip(X, Y, strict=True):
            net.predict_one(x)
            net.learn_one(x, y)
            k += 1
            if k == marks[0]:
                marks.pop(0)
                out.append({"step": k, "rss_kib": rss_kib(), "peak_kib": rss_kib("VmHWM"),
                            "n_neurons": net.n_neurons, "seconds": time.perf_counter() - start})
    return {"checkpoints": out}


def run_child(argv, timeout):
    """Run ``argv``: (return code or None on timeout, seconds, stdout, stderr tail)."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=out, stderr=err, text=True)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            return None, timeout, "", f"timed out after {timeout} s"
        seconds = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        return proc.returncode, seconds, out.read(), err.read()[-2000:]


# RUSAGE_CHILDREN is the maximum over every child ever waited for, so each measured command
# runs under a fresh wrapper whose only child it is.
_WRAPPER = (
    "import json, resource, subprocess, sys\n"
    "done = subprocess.run(sys.argv[1:])\n"
    "peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss\n"
    "print(json.dumps({'peak_kib': peak, 'returncode': done.returncode}), file=sys.stderr)\n")


def _peak_of(argv, timeout):
    """Run ``argv`` under a wrapper whose only child it is: (rc, peak KiB, seconds, out, err)."""
    rc, seconds, out, err = run_child([sys.executable, "-c", _WRAPPER, *argv], timeout)
    if rc is None:
        return None, None, seconds, out, err
    lines = err.strip().splitlines()
    try:
        info = json.loads(lines[-1])
    except (IndexError, ValueError):
        return rc, None, seconds, out, err
    return info["returncode"], info["peak_kib"], seconds, out, "\n".join(lines[:-1])


def reproduce_run(quick, timeout):
    """Peak RSS of ``emran reproduce [--quick] --out <tmp>`` (a dict, with the error if any)."""
    with tempfile.TemporaryDirectory(prefix="emran-bench-reproduce-") as tmp:
        argv = [sys.executable, "-m", "emran.cli", "reproduce", "--out", tmp]
        if quick:
            argv.append("--quick")
        rc, peak, seconds, _, err = _peak_of(argv, timeout)
    command = "emran reproduce" + (" --quick" if quick else "") + " --out <tmpdir>"
    result = {"command": command, "returncode": rc, "peak_kib": peak, "seconds": seconds}
    if rc != 0:
        result["error"] = (err.strip().splitlines() or ["(no message)"])[-1]
    return result


def run(quick=False, peers=True, progress=None, reproduce=True):
    """The learner run (10^6 steps, 10^5 in quick mode) and the reproduce run, each in a child.

    ``reproduce=False`` skips the reproduce run (it takes minutes even with ``--quick``; the
    test suite uses this).
    """
    n_steps = 10**5 if quick else 10**6
    code = ("import json, sys\nfrom emran.bench.memory import learner_run\n"
            f"print(json.dumps(learner_run({n_steps})))\n")
    rc, peak, seconds, out, err = _peak_of([sys.executable, "-c", code], timeout=3600)
    data = {"learner": {"steps": n_steps, "returncode": rc, "peak_kib": peak,
                        "seconds": seconds}}
    text = [f"Peak resident memory (`ru_maxrss` of a fresh child process) of a {n_steps:,}-step "
            "learner run (paper preset, 6 inputs, 2 outputs, inputs on a quasi-periodic "
            "trajectory so that the size settles), with the current RSS sampled at checkpoints "
            "inside the run:", ""]
    if rc == 0:
        marks = json.loads(out)["checkpoints"]
        data["learner"]["checkpoints"] = marks
        rows = [(f"{m['step']:,}", f"{m['rss_kib'] / 1024:.1f}", f"{m['peak_kib'] / 1024:.1f}",
                 m["n_neurons"]) for m in marks]
        text += [markdown_table(["step", "RSS (MiB)", "peak so far (MiB)", "neurons"], rows), ""]
        quarter = next(m for m in marks if m["step"] >= n_steps // 4)
        growth = (marks[-1]["rss_kib"] - quarter["rss_kib"]) / 1024
        data["learner"]["rss_growth_after_quarter_mib"] = growth
        text.append(f"Peak of the whole child: **{peak / 1024:.1f} MiB** in {seconds:.1f} s "
                    f"(interpreter, numpy and numba included). RSS change from step "
                    f"{quarter['step']:,} to the end: **{growth:+.2f} MiB** "
                    f"({'flat' if abs(growth) < 1.0 else 'NOT flat'}).")
    else:
        text.append(f"The learner run failed (return code {rc}): `{err.strip()[-300:]}`.")
    text.append("")
    if not reproduce:
        data["reproduce"] = None
        text.append("The `emran reproduce` run was skipped (`reproduce=False`).")
        return Section("Memory", "\n".join(text), data)
    rep = reproduce_run(quick, timeout=1800 if quick else 7200)
    data["reproduce"] = rep
    if rep["returncode"] == 0 and rep["peak_kib"] is not None:
        text.append(f"`{rep['command']}`: peak **{rep['peak_kib'] / 1024:.1f} MiB** "
                    f"({rep['seconds']:.1f} s).")
    else:
        text.append(f"`{rep['command']}` did not complete (return code {rep['returncode']}): "
                    f"`{rep.get('error', 'no peak reported')}`; no figure.")
    return Section("Memory", "\n".join(text), data)
