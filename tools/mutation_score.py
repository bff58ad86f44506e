"""Score per module from ``mutmut results --all true``: tools/mutation_score.py RESULTS GROUP OUT.

A mutant is killed when a test failed or timed out on it; the score is killed / (every mutant
that ran), and the survivors (and mutants no selected test reaches) are listed by name; the
report is printed and written whole to OUT (docs/mutation/GROUP.txt). It records the SHA-256
of each mutated module as the run mutated it (RESULTS lies in the run's scratch copy, whose
``src`` holds them), so that ``tools/mutation_table.py`` can tell a score of the current
source from one of a source changed since.
"""

import hashlib
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path

KILLED = {"killed", "timeout", "caught by type check"}


def fingerprint(path: Path) -> str:
    """The SHA-256 of the file at ``path``, in hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def source_line(module: str, path: Path) -> str:
    """The report line that fingerprints ``module`` (``emran.metrics``) by its file's SHA-256."""
    return f"# source {module} sha256={fingerprint(path)}"


def module_path(src: Path, module: str) -> Path:
    """``src/emran/metrics.py`` for ``emran.metrics`` (a package's ``__init__.py``); a name
    with a slash is a file's path under ``src``, as tools/mutate_c.py names a C file
    (``emran/export/c/emran_net.c``)."""
    if "/" in module:
        return src / module
    path = src.joinpath(*module.split("."))
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def statuses(path: str) -> dict[str, str]:
    """Mutant name -> status, in the file's order, from ``mutmut results --all true``."""
    found = (re.match(r"\s*(\S+): (.+)$", line) for line in open(path, encoding="utf-8"))
    return {m.group(1): m.group(2) for m in found if m and "__mutmut_" in m.group(1)}


def main(path: str, group: str, out: str) -> None:
    status_by_module: dict[str, Counter] = defaultdict(Counter)
    survivors: dict[str, list[str]] = defaultdict(list)
    for name, status in statuses(path).items():
        module = re.split(r"\.x[_ǁ]", name, maxsplit=1)[0]
        status_by_module[module][status] += 1
        if status not in KILLED:
            survivors[module].append(f"{name} ({status})")
    lines = [f"# mutation group {group}"]
    lines += [line.rstrip() for line in open(path, encoding="utf-8") if line.startswith("# ")]
    src = Path(path).resolve().parent / "src"  # the scratch copy's modules, as mutated
    lines += [source_line(module, module_path(src, module)) for module in sorted(status_by_module)]
    for module, counts in sorted(status_by_module.items()):
        ran = sum(n for status, n in counts.items() if status not in ("skipped", "not checked"))
        killed = sum(counts[s] for s in KILLED)
        score = f"{100.0 * killed / ran:.1f} %" if ran else "-"
        lines.append(f"{module}: {killed} of {ran} killed ({score}); " +
                     ", ".join(f"{s} {n}" for s, n in sorted(counts.items())))
        lines += [f"    {survivor}" for survivor in survivors[module]]
    report = "\n".join(lines) + "\n"
    print(report, end="")
    # the repository's own emran (this file is tools/mutation_score.py)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    from emran.files import write_text

    write_text(out, report)


if __name__ == "__main__":
    main(*sys.argv[1:4])
