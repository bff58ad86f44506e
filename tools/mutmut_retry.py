"""Rerun a mutmut group's survivors against the repository's current tests.

    python tools/mutmut_retry.py SCRATCH GROUP JOBS TESTS

TESTS is the group's test selection as ``tools/mutation.sh`` holds it (quoted, comma-separated
pytest arguments). SCRATCH is the group's scratch copy from its last ``tools/mutation.sh GROUP``
run (with its ``results.txt``). Every mutant that run did not kill (survived, no tests,
suspicious, or not checked when the run was stopped) runs again as mutmut runs it:
``pytest -x TESTS`` in the copy's ``mutants`` folder, in a process forked per mutant that
selects it by name, with the repository's tests and unmutated modules copied in first. The
mutants that were killed count as killed, as they were by tests that are still there. A full
mutmut run with a new test selection starts again from nothing (and this group's runs take more
than an hour); this is that run's score for the new tests. A mutant is killed when a test
fails, or when its tests take five times as long as on the unmutated modules (at least 120 s).
Refused if a mutated module changed since the run (its mutants would no longer be the
module's). Writes ``SCRATCH/results.txt`` anew, in the format of ``mutmut results --all
true``, and prints a line per mutant tried.
"""

from __future__ import annotations

import filecmp
import json
import os
import re
import shutil
import signal
import sys
import time
from pathlib import Path

from mutation_score import KILLED  # this folder is on the path of a script run from it
from mutation_score import statuses as read_statuses

TIMEOUT_S = 1200  # the unmutated run, which compiles the kernels in the copy


def _sync(root: Path, scratch: Path) -> None:
    """The repository's tests and unmutated modules into the copy; the mutated ones must match."""
    mutated = set(re.findall(r'"(src/[^"]+)"', (scratch / "pyproject.toml").read_text()
                             .split("only_mutate", 1)[1].split("\n", 1)[0]))
    for module in mutated:
        if not filecmp.cmp(root / module, scratch / module, shallow=False):
            sys.exit(f"{module} changed since the run in {scratch}: run the group again")
    for source in (root / "src").rglob("*.py"):
        relative = source.relative_to(root)
        if relative.as_posix() not in mutated:
            for target in (scratch / relative, scratch / "mutants" / relative):
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, target)
    for folder in (scratch / "tests", scratch / "mutants" / "tests"):
        shutil.rmtree(folder)
        shutil.copytree(root / "tests", folder)


def _run(mutants_dir: Path, names: list[str], tests: list[str], jobs: int,
         timeout: float, record=None) -> dict[str, str]:
    """Each mutant's tests in a child forked from this process, after it imported the copy's
    emran and loaded its compiled kernels once (mutmut's own way: an interpreter per mutant
    costs seconds of imports); the child picks its mutant with mutmut's trampoline."""
    import pytest
    from mutmut.mutation.trampoline import set_mutant_under_test

    os.chdir(mutants_dir)
    sys.path.insert(0, str(mutants_dir / "src"))
    import numpy as np

    from emran import EMRAN  # the copy's, imported and compiled once for every child

    EMRAN(1, 1).partial_fit(np.zeros((2, 1)), np.ones((2, 1))).predict(np.zeros((1, 1)))

    args = ["-x", "-q", "-p", "no:cacheprovider", *tests]
    queue, running, outcomes, stopped = list(names), {}, {}, set()
    while queue or running:
        while queue and len(running) < jobs:
            name = queue.pop(0)
            pid = os.fork()
            if pid == 0:  # the child: its mutant, the tests, its exit code
                set_mutant_under_test(name)
                quiet = os.open(os.devnull, os.O_WRONLY)
                os.dup2(quiet, 1)
                os.dup2(quiet, 2)
                os._exit(int(pytest.main(args)))
            running[pid] = (name, time.perf_counter())
        pid, status = os.waitpid(-1, os.WNOHANG)
        if pid == 0:
            time.sleep(0.02)
            for child, (_, started) in running.items():
                if child not in stopped and time.perf_counter() - started > timeout:
                    os.kill(child, signal.SIGKILL)
                    stopped.add(child)
            continue
        name, _ = running.pop(pid)
        code = os.waitstatus_to_exitcode(status)
        if pid in stopped:
            outcomes[name] = "timeout"
        elif code == 0:
            outcomes[name] = "survived"
        elif code in (1, 3):  # a test failed, or the mutant broke pytest's own run
            outcomes[name] = "killed"
        else:
            sys.exit(f"pytest exited with {code} on {name!r}")
        print(f"{len(outcomes)}/{len(names)} {outcomes[name]}: {name}", flush=True)
        if record is not None:
            record(name, outcomes[name])
    return outcomes


def main(scratch: str, group: str, jobs: str, selection: str) -> None:
    tests = json.loads(f"[{selection}]")
    root = Path(__file__).resolve().parents[1]
    scratch_dir = Path(scratch)
    results = scratch_dir / "results.txt"
    statuses = read_statuses(str(results))
    # the survivors first (what new tests aim at), then what the run did not reach
    retry = sorted((name for name, status in statuses.items()
                    if status not in KILLED and status != "skipped"),
                   key=lambda name: statuses[name] == "not checked")
    _sync(root, scratch_dir)
    started = time.perf_counter()
    if _run(scratch_dir / "mutants", [""], tests, 1, TIMEOUT_S)[""] != "survived":
        sys.exit("the tests fail on the unmutated modules in the scratch copy")
    # a mutant may recompile the kernels (another dtype) or loop for ever
    limit = max(120.0, 5 * (time.perf_counter() - started))
    note = (f"# a retry ({group}) of the {len(retry)} mutants the run did not kill, against "
            "the tests of the repository then (tools/mutmut_retry.py); the others counted "
            "killed, as in that run")

    def record(name, outcome):  # the file stays a whole report if the retry is stopped
        statuses[name] = outcome
        tmp = results.with_suffix(".tmp")
        tmp.write_text(note + "\n" + "".join(f"    {n}: {s}\n" for n, s in statuses.items()),
                       encoding="utf-8")
        tmp.replace(results)

    _run(scratch_dir / "mutants", retry, tests, int(jobs), limit, record)


if __name__ == "__main__":
    main(*sys.argv[1:])
