"""Mutation testing of numba kernels, which mutmut skips (it leaves decorated functions alone).

    python tools/mutate_kernels.py [--out SCORE_FILE] [--jobs N] [--retry SCORE_FILE]
                                   MODULE TEST [TEST ...]                        e.g.
    python tools/mutate_kernels.py --out docs/mutation/kernels-fast.txt \
        src/emran/control/_fast.py tests/study/test_fast_paths.py

Every function of MODULE decorated with ``@njit`` gets the usual operator mutants, one at a time:
a comparison swapped (< <=, > >=, == !=), an arithmetic operator swapped (+ -, * /), ``and`` /
``or`` swapped, one operand of a boolean chain dropped, a number constant changed (c -> c + 1,
and 0.5 c). Each mutant is defined in place of the module's functions (callers reach them as module
attributes) and the TESTs run in this process under ``NUMBA_DISABLE_JIT=1`` (the kernels as
plain Python: no compilation per mutant, the same float64 arithmetic; numpy's overflow warnings
are ignored there, as compiled code raises none). A mutant is killed when the tests fail.
Prints the score and the survivors with their line (and writes them to SCORE_FILE, in the
format of tools/mutation_score.py, for tools/mutation_table.py). Run it with the repository's
``src`` first on PYTHONPATH. ``--jobs N`` tries the mutants in N forked processes (each one a
copy of this process after the unmutated check, so each redefines the kernels in its own
memory); the report is the same, in the same order. ``--retry SCORE_FILE`` (a report of this
tool on the same, unchanged module) tries again only the mutants whose line and description
it lists as survivors (every mutant of that line and description, where several share them)
and counts the others as killed, as they were by tests that are still there: after tests were
added for the survivors, that is the rerun's score without the hour of the full run. The
report says it was a retry.
"""

from __future__ import annotations

import ast
import contextlib
import copy
import multiprocessing
import os
import signal
import sys
import time
from pathlib import Path

from mutation_score import source_line  # this folder is on the path of a script run from it

SWAPS = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt, ast.Eq: ast.NotEq,
         ast.NotEq: ast.Eq, ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div,
         ast.Div: ast.Mult, ast.And: ast.Or, ast.Or: ast.And}


def _kernels(tree: ast.Module):
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and any(
                "njit" in ast.unparse(d) for d in node.decorator_list):
            yield node


def mutants(source: str):
    """(description, line, mutated source) for every mutant of the module's kernels."""
    tree = ast.parse(source)
    sites = []
    for kernel in _kernels(tree):
        for node in ast.walk(kernel):
            if isinstance(node, ast.Compare):
                sites += [(node, "op", i) for i, op in enumerate(node.ops) if type(op) in SWAPS]
            elif isinstance(node, ast.BinOp | ast.AugAssign) and type(node.op) in SWAPS:
                sites.append((node, "binop", 0))
            elif isinstance(node, ast.BoolOp):
                sites.append((node, "boolop", 0))
                sites += [(node, "drop", i) for i in range(len(node.values))]
            elif (isinstance(node, ast.Constant) and isinstance(node.value, int | float)
                  and not isinstance(node.value, bool)):
                sites += [(node, "plus1", 0), (node, "half", 0)]
    for index, (_, kind, i) in enumerate(sites):
        mutated = copy.deepcopy(tree)
        target = _site(mutated, index)
        line = target.lineno
        if kind == "op":
            old = type(target.ops[i])
            target.ops[i] = SWAPS[old]()
            what = f"comparison {old.__name__} -> {SWAPS[old].__name__}"
        elif kind in ("binop", "boolop"):
            old = type(target.op)
            target.op = SWAPS[old]()
            what = f"operator {old.__name__} -> {SWAPS[old].__name__}"
        elif kind == "drop":
            if len(target.values) < 2:
                continue
            del target.values[i]
            if len(target.values) == 1:
                _replace(mutated, target, target.values[0])
            what = f"operand {i + 1} of a boolean chain dropped"
        elif kind == "plus1":
            what = f"constant {target.value!r} + 1"
            target.value = target.value + 1
        else:
            if target.value == 0:
                continue
            what = f"constant {target.value!r} halved"
            target.value = 0.5 * target.value
        yield what, line, ast.unparse(mutated)


def _site(tree, index):
    """The index-th mutation site of ``tree`` in the order :func:`mutants` lists them."""
    count = 0
    for kernel in _kernels(tree):
        for node in ast.walk(kernel):
            n = 0
            if isinstance(node, ast.Compare):
                n = sum(type(op) in SWAPS for op in node.ops)
            elif isinstance(node, ast.BinOp | ast.AugAssign) and type(node.op) in SWAPS:
                n = 1
            elif isinstance(node, ast.BoolOp):
                n = 1 + len(node.values)
            elif (isinstance(node, ast.Constant) and isinstance(node.value, int | float)
                  and not isinstance(node.value, bool)):
                n = 2
            if count <= index < count + n:
                return node
            count += n
    raise IndexError(index)


def _replace(tree, old, new):
    for parent in ast.walk(tree):
        for field, value in ast.iter_fields(parent):
            if value is old:
                setattr(parent, field, new)
            elif isinstance(value, list):
                parent_list = value
                for j, item in enumerate(parent_list):
                    if item is old:
                        parent_list[j] = new


_TRIAL: list = []
"""[passes, mutated sources, seconds allowed] of the running :func:`main`, for
:func:`_survives` (a forked worker finds them here)."""


def _too_long(signum, frame):
    raise TimeoutError("the mutant ran ten times longer than the unmutated module")


def _survives(index: int) -> bool:
    passes, texts, limit = _TRIAL
    signal.signal(signal.SIGALRM, _too_long)  # a mutated loop bound may never end
    signal.alarm(limit)
    try:
        return passes(texts[index])
    except Exception:  # a mutant that cannot even be defined, or that hangs, is killed
        return False
    finally:
        signal.alarm(0)


def _survivors(report: str) -> set[tuple[int, str]]:
    """(line, description) of every survivor a report of :func:`main` lists."""
    found = set()
    for text in report.splitlines():
        parts = text.strip().split(": ", 2)
        if text.startswith("    line ") and len(parts) == 3:
            found.add((int(parts[0].removeprefix("line ")), parts[1]))
    return found


def main(module: str, tests: list[str], out: str | None = None, jobs: int = 1,
         retry: str | None = None) -> int:
    # the kernels as plain Python: no compilation per mutant (set before numba is imported)
    os.environ["NUMBA_DISABLE_JIT"] = "1"
    import importlib

    import pytest

    root = Path(__file__).resolve().parents[1]
    path = root / module
    source = path.read_text()
    name = ".".join(path.relative_to(root / "src").with_suffix("").parts)
    namespace = vars(importlib.import_module(name))
    kernel_names = {kernel.name for kernel in _kernels(ast.parse(source))}
    # every kernel object defined so far, by identity (kept alive), to find where it was imported
    defined = {id(namespace[kernel]): (namespace[kernel], kernel) for kernel in kernel_names}
    args = ["-x", "-q", "-p", "no:cacheprovider", "-W", "ignore::RuntimeWarning", *tests]

    def passes(text: str) -> bool:
        # redefine the module's functions in place: callers reach them as module attributes,
        # and modules that imported a kernel by name (``from ._filter import run_filter``) get
        # the redefined one too
        exec(compile(text, str(path), "exec"), namespace)
        for module in list(sys.modules.values()):
            for attr, value in list(vars(module).items()):
                if id(value) in defined and defined[id(value)][0] is value:
                    setattr(module, attr, namespace[defined[id(value)][1]])
        defined.update({id(namespace[kernel]): (namespace[kernel], kernel)
                        for kernel in kernel_names})
        with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):
            return pytest.main(args) == 0

    start = time.perf_counter()
    if not passes(source):
        print("the tests fail on the unmutated module under NUMBA_DISABLE_JIT=1", file=sys.stderr)
        return 2
    limit = max(30, round(10 * (time.perf_counter() - start)))
    listed = list(mutants(source))
    total = len(listed)
    again = None
    if retry is not None:
        previous = Path(retry).read_text()
        if f"numba kernels of {module}" not in previous:
            print(f"{retry} is not a report on {module}", file=sys.stderr)
            return 2
        again = _survivors(previous)
        listed = [(what, line, text) for what, line, text in listed if (line, what) in again]
    _TRIAL[:] = [passes, [text for _, _, text in listed], limit]
    killed, survivors = total - len(listed), []
    if jobs > 1:  # fork: the children inherit the imported modules and ``passes``
        pool = multiprocessing.get_context("fork").Pool(jobs)
        outcomes = pool.imap(_survives, range(len(listed)))
    else:
        pool, outcomes = None, map(_survives, range(len(listed)))
    for index, ((what, line, _), survived) in enumerate(zip(listed, outcomes, strict=True)):
        killed += not survived
        print(f"{index + 1} {'survived' if survived else 'killed'}: line {line}: {what}",
              file=sys.stderr, flush=True)  # progress, for a long run
        if survived:
            survivors.append(f"    line {line}: {what}: {source.splitlines()[line - 1].strip()}")
    if pool is not None:
        pool.close()
        pool.join()
    passes(source)
    retried = ([] if again is None else
               [f"# a retry of the {len(listed)} mutants {retry} listed as survivors (by line "
                "and description); the others counted killed, as in that run"])
    report = "\n".join([
        f"# mutation of the numba kernels of {module}", *retried, source_line(name, path),
        f"{name} (numba kernels): {killed} of {total} killed "
        f"({100.0 * killed / max(total, 1):.1f} %); killed {killed}, survived {len(survivors)}",
        *survivors]) + "\n"
    print(report, end="")
    if out is not None:
        from emran.files import write_text

        write_text(out, report)
    return 0


if __name__ == "__main__":
    arguments = sys.argv[1:]
    options = {"--out": None, "--jobs": "1", "--retry": None}
    while arguments[:1] and arguments[0] in options:
        options[arguments[0]], arguments = arguments[1], arguments[2:]
    raise SystemExit(main(arguments[0], arguments[1:], options["--out"],
                          int(options["--jobs"]), options["--retry"]))
