"""Mutation testing of the C learner, which neither mutmut nor tools/mutate_kernels.py reaches.

    python tools/mutate_c.py [--file C_FILE] [--sample N --seed S] [--jobs J] [--timeout SECONDS]
                             [--time-limit SECONDS] [--out SCORE_FILE] TEST [TEST ...]   e.g.
    python tools/mutate_c.py --sample 120 --seed 1 --out docs/mutation/c-learner.txt \
        tests/network/test_network_backends.py

C_FILE (default src/emran/export/c/emran_net.c) gets line-level operator mutants inside its
function bodies, one occurrence at a time: a comparison swapped (< <=, > >=, == !=), ``+`` /
``-`` and ``+=`` / ``-=`` swapped, ``*`` / ``/`` swapped, ``&&`` / ``||`` swapped, a constant
changed (0.0 -> 1.0, 1.0 -> 2.0, 0.5 -> 1.0, 2.0 -> 1.0). Comments, string literals and
preprocessor lines are left alone, and so are ``emran_strerror`` (messages) and the ``NEED(...)``
checks of ``emran_net_config_check`` (the settings' bounds, which the Python config checks
first). An arithmetic operator is mutated only with a space on both sides (`` * ``): the file's
style, and what tells a product from a pointer's ``*`` and a sum from a sign.

Each mutant needs a rebuild, so ``--sample N --seed S`` tries N of them, drawn at random with
the seed (the order is the seed's shuffle of every mutant: a run stopped after K of them has
tried the sample ``--sample K --seed S`` gives). Each of J jobs (``--jobs``, default 1) works
in its own scratch copy of the repository in the temporary folder (src, tests, setup.py,
pyproject.toml, conftest.py): it writes the mutated file there, rebuilds the extension in place
(``setup.py build_ext --inplace``, with this Python) and runs ``pytest -x TEST ...`` on the
copy's src, stopped after ``--timeout`` seconds (default 300; a timeout counts as killed). A
mutant that does not compile is killed by the compiler: listed, and left out of the score. The
unmutated file must build and pass first. ``--time-limit`` starts no mutant once that many
seconds have passed since the start; the report then says how many of the sample ran. Prints
the score and the survivors, each with its line, the change and the line as mutated (and
writes them to SCORE_FILE, in the format of tools/mutation_score.py, for
tools/mutation_table.py: the file is named by its path under src, ``emran/export/c/emran_net.c``,
and fingerprinted as it was copied).
"""

from __future__ import annotations

import os
import queue
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mutation_score import source_line  # this folder is on the path of a script run from it

ROOT = Path(__file__).resolve().parents[1]
# what the build and the tests read (conftest.py: hypothesis without deadlines, as in the suite)
COPIED = ("src", "tests", "setup.py", "pyproject.toml", "conftest.py")
LEFT_ALONE = {"emran_strerror"}  # the error messages: wording, not arithmetic
# (pattern in the masked code, replacement); the look-arounds keep <<, >>, -> and <<= whole,
# and a constant from matching inside 10.0, 0.05 or 1.0e-3
SWAPS = [
    (r"(?<!<)<=", "<"), (r"(?<!<)<(?![<=])", "<="),
    (r"(?<![>-])>=", ">"), (r"(?<![>-])>(?![>=])", ">="),
    (r"==", "!="), (r"!=", "=="),
    (r"(?<= )\+(?= )", "-"), (r"(?<= )-(?= )", "+"),
    (r"(?<= )\+=(?= )", "-="), (r"(?<= )-=(?= )", "+="),
    (r"(?<= )\*(?= )", "/"), (r"(?<= )/(?= )", "*"),
    (r"&&", "||"), (r"\|\|", "&&"),
    (r"(?<![\w.])0\.0(?![\w.])", "1.0"), (r"(?<![\w.])1\.0(?![\w.])", "2.0"),
    (r"(?<![\w.])0\.5(?![\w.])", "1.0"), (r"(?<![\w.])2\.0(?![\w.])", "1.0"),
]


def _blank(text: str, start: int, end: int) -> str:
    """``text`` with [start, end) made spaces, its newlines kept (line numbers stay)."""
    return text[:start] + re.sub(r"[^\n]", " ", text[start:end]) + text[end:]


def masked(source: str) -> str:
    """``source`` with what is not mutated blanked: comments, string and character literals,
    preprocessor lines (with their continuations) and ``NEED(...)`` calls."""
    text = source
    literal = re.compile(r'/\*.*?\*/|//[^\n]*|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'', re.S)
    for match in literal.finditer(source):  # one pass: a "/*" inside a string is no comment
        text = _blank(text, match.start(), match.end())
    for match in re.finditer(r"^[ \t]*#(?:[^\n]*\\\n)*[^\n]*", text, re.M):
        text = _blank(text, match.start(), match.end())
    for match in re.finditer(r"\bNEED\s*\(", text):  # to its closing parenthesis
        depth = 0
        for end in range(match.end() - 1, len(text)):
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            if depth == 0:
                break
        text = _blank(text, match.start(), end + 1)
    return text


def bodies(code: str):
    """(name, start, end) of every function body of the masked ``code``: a top-level brace
    after a ``)``; the name is the first identifier called in the header before it."""
    depth, header, body = 0, 0, None
    for i, char in enumerate(code):
        if char == "{":
            if depth == 0 and code[header:i].rstrip().endswith(")"):
                name, body = re.search(r"(\w+)\s*\(", code[header:i]).group(1), i
            depth += 1
        elif char == "}":
            depth -= 1
            if depth == 0:
                if body is not None:
                    yield name, body, i + 1
                header, body = i + 1, None
        elif char == ";" and depth == 0:
            header = i + 1


def mutants(source: str) -> list[tuple[int, str, str]]:
    """(line, description, mutated source) of every mutant, in the file's order."""
    code = masked(source)
    sites = []
    for name, start, end in bodies(code):
        if name in LEFT_ALONE:
            continue
        for pattern, new in SWAPS:
            for match in re.compile(pattern).finditer(code, start, end):
                sites.append((match.start(), match.end(), new))
    found = []
    for begin, stop, new in sorted(sites):
        line = source.count("\n", 0, begin) + 1
        found.append((line, f"{source[begin:stop]} -> {new}",
                      source[:begin] + new + source[stop:]))
    return found


def _build(scratch: Path, extensions: list[Path]) -> bool:
    """Build the copy's extension in place afresh; False if it did not compile."""
    # setup.py's extension is optional: a failed compile only warns, and build_ext --inplace
    # then copies the last build's file out of build/; so both go first, and the sign of a
    # failure is an extension file not written
    shutil.rmtree(scratch / "build", ignore_errors=True)
    for path in extensions:
        (scratch / path).unlink(missing_ok=True)
    subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--inplace", "--force"],
                   cwd=scratch, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return all((scratch / path).exists() for path in extensions)


def _outcome(scratch: Path, c_file: Path, text: str, extensions: list[Path], tests: list[str],
             timeout: float) -> str:
    """What the tests make of ``text`` as the copy's ``c_file``: survived, killed, timeout or
    not compiled."""
    (scratch / c_file).write_text(text)
    if not _build(scratch, extensions):
        return "not compiled"
    env = {**os.environ, "PYTHONPATH": str(scratch / "src")}  # ahead of the editable install
    try:
        run = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                              "-p", "no:randomly", *tests], cwd=scratch, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=timeout)
    except subprocess.TimeoutExpired:  # a mutated loop bound may never end
        return "timeout"
    return "survived" if run.returncode == 0 else "killed"


def _scratch() -> Path:
    """A new scratch copy of the repository's files the build and the tests read."""
    scratch = Path(tempfile.mkdtemp(prefix="emran-mutate-c."))
    for name in COPIED:
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copy2)(ROOT / name, scratch / name)
    return scratch


def main(c_file: str, tests: list[str], sample: int | None = None, seed: int = 0,
         jobs: int = 1, timeout: float = 300.0, time_limit: float | None = None,
         out: str | None = None) -> int:
    # imported now: the checkout may be edited during an hour's run
    sys.path.insert(0, str(ROOT / "src"))
    from emran.files import write_text

    start = time.time()
    relative = Path(c_file).resolve().relative_to(ROOT)
    name = relative.relative_to("src").as_posix()  # the table's name of a file under src
    scratches = [_scratch() for _ in range(jobs)]
    # the file as it was copied (the checkout may change after), fingerprinted before mutation
    first = scratches[0]
    source, fingerprint = (first / relative).read_text(), source_line(name, first / relative)
    try:
        # the extension files a build writes: those there after building with the copied
        # ones (and any stale one of an older setup.py) removed
        _build(first, [path.relative_to(first) for path in (first / "src").rglob("*.so")])
        extensions = [path.relative_to(first) for path in (first / "src").rglob("*.so")]
        if not extensions or _outcome(first, relative, source, extensions, tests,
                                      timeout) != "survived":
            print("the unmutated file does not build, or its tests fail", file=sys.stderr)
            return 2
        print(f"unmutated: built and passed in {time.time() - start:.0f} s", file=sys.stderr,
              flush=True)
        listed = mutants(source)
        order = list(range(len(listed)))
        random.Random(seed).shuffle(order)
        order = order[:sample]
        free: queue.Queue[Path] = queue.Queue()
        for scratch in scratches:
            free.put(scratch)
        deadline = None if time_limit is None else start + time_limit

        def attempt(index: int) -> str | None:
            if deadline is not None and time.time() > deadline:
                return None  # started in order, so the ones that ran are the order's first
            scratch = free.get()
            try:
                return _outcome(scratch, relative, listed[index][2], extensions, tests, timeout)
            finally:
                free.put(scratch)

        outcomes = {}
        with ThreadPoolExecutor(jobs) as pool:
            ran = zip(order, pool.map(attempt, order), strict=True)
            for count, (index, outcome) in enumerate(ran, 1):
                if outcome is not None:
                    outcomes[index] = outcome
                    line, what, _ = listed[index]
                    print(f"{count} {outcome}: line {line}: {what}", file=sys.stderr, flush=True)
    finally:
        for scratch in scratches:
            shutil.rmtree(scratch, ignore_errors=True)
    report = "\n".join([
        f"# mutation of the C file {c_file} (tools/mutate_c.py)",
        *_summary(listed, order, outcomes, seed, round(time.time() - start)), fingerprint,
        *_scores(name, listed, outcomes)]) + "\n"
    print(report, end="")
    if out is not None:
        write_text(out, report)
    return 0


def _entry(listed, index: int) -> str:
    """A mutant as the report lists it: its line, the change, the line as mutated."""
    line, what, text = listed[index]
    return f"line {line}: {what}: {text.splitlines()[line - 1].strip()}"


def _summary(listed, order, outcomes, seed: int, seconds: int) -> list[str]:
    """The report's comment lines: the sample, what did not compile, the wall time."""
    lines = [f"# a sample of {len(order)} of the {len(listed)} mutants, seed {seed}",
             "# a survivor: its line, the change, the line as mutated"]
    if len(outcomes) < len(order):
        lines.append(f"# the time limit stopped the run after {len(outcomes)} of them: the "
                     f"sample --sample {len(outcomes)} --seed {seed} tries")
    compiler = [i for i in sorted(outcomes) if outcomes[i] == "not compiled"]
    lines.append(f"# {len(compiler)} did not compile (killed by the compiler, not in the score)"
                 + (":" if compiler else ""))
    lines += [f"#     {_entry(listed, i)}" for i in compiler]
    return [*lines, f"# wall time {seconds} s"]


def _scores(name: str, listed, outcomes) -> list[str]:
    """The score line (killed counts timeouts) and the survivors, in the file's order."""
    counts = {s: sum(o == s for o in outcomes.values()) for s in ("killed", "survived", "timeout")}
    scored, killed = sum(counts.values()), counts["killed"] + counts["timeout"]
    score = f"{100.0 * killed / scored:.1f} %" if scored else "-"
    return [f"{name}: {killed} of {scored} killed ({score}); "
            + ", ".join(f"{s} {n}" for s, n in counts.items() if n),
            *(f"    {_entry(listed, i)}" for i in sorted(outcomes) if outcomes[i] == "survived")]


if __name__ == "__main__":
    arguments = sys.argv[1:]
    options = {"--file": "src/emran/export/c/emran_net.c", "--sample": None, "--seed": "0",
               "--jobs": "1", "--timeout": "300", "--time-limit": None, "--out": None}
    while arguments[:1] and arguments[0] in options:
        options[arguments[0]], arguments = arguments[1], arguments[2:]
    raise SystemExit(main(
        options["--file"], arguments,
        None if options["--sample"] is None else int(options["--sample"]),
        int(options["--seed"]), int(options["--jobs"]), float(options["--timeout"]),
        None if options["--time-limit"] is None else float(options["--time-limit"]),
        options["--out"]))
