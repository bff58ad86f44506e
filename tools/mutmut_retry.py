"""Rerun a mutmut group's survivors against the repository's current tests.

    python tools/mutmut_retry.py SCRATCH GROUP JOBS TESTS

TESTS is the group's test selection as ``tools/mutation.sh`` holds it (quoted, comma-separated
pytest arguments). SCRATCH is the group's scratch copy from its last ``tools/mutation.sh GROUP`` run (with its
``results.txt``). Every mutant that run did not kill (survived, no tests, suspicious, or not checked when the
run was stopped) runs again
in mutmut's way, ``MUTANT_UNDER_TEST=NAME python -m pytest -x TESTS`` in the copy's ``mutants``
folder, with the repository's tests and unmutated modules copied in first; the mutants that were
killed count as killed, as they were by tests that are still there. A full mutmut run with a new
test selection starts again from nothing (and this group's runs take more than an hour); this is
that run's score for the new tests. A mutant is killed when a test fails, or when the tests take
five times as long as on the unmutated modules (at least 120 s). Refused if a mutated module changed since the run (its
mutants would no longer be the module's). Writes ``SCRATCH/results.txt`` anew, in the format of
``mutmut results --all true``, and prints a line per mutant tried.
"""

from __future__ import annotations

import filecmp
import json
import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

KILLED = {"killed", "timeout", "caught by type check"}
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


def _try(mutants_dir: Path, name: str, tests: list[str], timeout: float) -> str:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(MUTANT_UNDER_TEST=name, PYTHONPATH=str(mutants_dir / "src"))
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    try:
        done = subprocess.run(command, cwd=mutants_dir, env=env, capture_output=True,
                              timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return "timeout"
    if done.returncode == 0:
        return "survived"
    if done.returncode == 1:  # a test failed
        return "killed"
    sys.exit(f"pytest exited with {done.returncode} on {name}:\n{done.stdout.decode()[-2000:]}")


def main(scratch: str, group: str, jobs: str, selection: str) -> None:
    tests = json.loads(f"[{selection}]")
    root = Path(__file__).resolve().parents[1]
    scratch_dir = Path(scratch)
    results = scratch_dir / "results.txt"
    lines = results.read_text(encoding="utf-8").splitlines()
    statuses = {}
    for line in lines:
        found = re.match(r"\s*(\S+): (.+)$", line)
        if found and "__mutmut_" in found.group(1):
            statuses[found.group(1)] = found.group(2)
    retry = [name for name, status in statuses.items()
             if status not in KILLED and status != "skipped"]
    _sync(root, scratch_dir)
    started = time.perf_counter()
    if _try(scratch_dir / "mutants", "", tests, TIMEOUT_S) != "survived":
        sys.exit("the tests fail on the unmutated modules in the scratch copy")
    # a mutant may recompile the kernels (another dtype) or loop for ever
    limit = max(120.0, 5 * (time.perf_counter() - started))
    with ThreadPoolExecutor(int(jobs)) as pool:
        outcomes = list(pool.map(lambda n: _try(scratch_dir / "mutants", n, tests, limit),
                                 retry))
    for name, outcome in zip(retry, outcomes, strict=True):
        print(f"{outcome}: {name} (was {statuses[name]})")
        statuses[name] = outcome
    note = (f"# a retry ({group}) of the {len(retry)} mutants the run did not kill, against "
            "the tests of the repository then (tools/mutmut_retry.py); the others counted "
            "killed, as in that run")
    results.write_text(note + "\n" + "".join(f"    {name}: {status}\n"
                                             for name, status in statuses.items()),
                       encoding="utf-8")


if __name__ == "__main__":
    main(*sys.argv[1:])
