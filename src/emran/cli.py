"""The ``emran`` command: ``emran reproduce`` (the paper's experiments), ``emran report`` (its
report from a saved results.json), ``emran tune`` (the equal-budget tuner) and ``emran bench``."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad option on one line and exits with status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


class Progress:
    """A one-line progress bar on stderr (redrawn in place on a terminal, else sparse lines)."""

    def __init__(self, stream=None, width: int = 30):
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = self.stream.isatty()
        self.start = time.perf_counter()
        self._last_printed = -1.0

    def __call__(self, done: int, total: int, label: str = "") -> None:
        fraction = done / total if total else 1.0
        filled = int(round(self.width * fraction))
        elapsed = time.perf_counter() - self.start
        line = (f"[{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} "
                f"{elapsed:5.1f} s  {label}")
        if self.tty:
            self.stream.write("\r" + line[:110].ljust(110))
            if done >= total:
                self.stream.write("\n")
        elif done >= total or elapsed - self._last_printed >= 5.0:
            self._last_printed = elapsed
            self.stream.write(line + "\n")
        self.stream.flush()


def _writable_dir(path: Path) -> Path:
    """Create ``path`` if needed and prove it takes files; raise OSError with the reason if not."""
    path.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(dir=path, prefix=".emran-write-check-"):
        pass
    return path


def _publish(staging: Path, out: Path) -> None:
    """Move the finished files from ``staging`` into ``out``, so a failed run leaves nothing behind
    that looks complete."""
    for item in sorted(staging.iterdir()):
        target = out / item.name
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(item, target)


def _reproduce(args) -> int:
    from emran.experiments import reproduce, terminal_table, write_outputs

    out = Path(args.out)
    try:
        _writable_dir(out)
    except OSError as exc:
        print(f"emran reproduce: error: --out {out}: cannot write there ({exc.strerror or exc})",
              file=sys.stderr)
        return 1
    settings = None
    if args.settings is not None:
        from emran.experiments.settings import load

        try:
            settings = load(args.settings)
        except (OSError, ValueError) as exc:
            print(f"emran reproduce: error: --settings {args.settings}: {exc}", file=sys.stderr)
            return 1
    staging = Path(tempfile.mkdtemp(prefix=".emran-partial-", dir=out))
    try:
        results, runs = reproduce(plant=args.plant, n_seeds=args.seeds, quick=args.quick,
                                  progress=Progress(), settings=settings)
        write_outputs(results, runs, staging)
        _publish(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(terminal_table(results))
    print(f"\nreport: {out / 'report.html'}\nresults: {out / 'results.json'}")
    return 0


def _tune(args) -> int:
    from emran.experiments import settings as st
    from emran.experiments.tuning import tune

    out = Path(args.out)
    try:
        _writable_dir(out.parent if str(out.parent) else Path("."))
    except OSError as exc:
        print(f"emran tune: error: --out {out}: cannot write there ({exc.strerror or exc})",
              file=sys.stderr)
        return 1
    document = tune(args.trials, seed=args.seed, duration=args.duration, progress=Progress(),
                    command=f"emran tune --trials {args.trials} --out {args.out} "
                            f"--seed {args.seed} --duration {args.duration:g}")
    st.save(document, out)
    for name, entry in document["controllers"].items():
        print(f"{name:<22} best J = {entry['best_objective']:.4g} "
              f"(trial {entry['best_trial']} of {len(entry['trials'])})")
    print(f"\n{document['elapsed_s']:.0f} s; settings: {out}")
    return 0


def _report(args) -> int:
    from emran.experiments.report import rebuild

    source, out = Path(args.results_json), Path(args.out)
    try:
        _writable_dir(out)
        results = rebuild(source, out)
        if args.readme is not None:
            from emran.experiments.report import update_readme

            update_readme(Path(args.readme), results)
    except OSError as exc:
        print(f"emran report: error: {exc.filename or out}: {exc.strerror or exc}",
              file=sys.stderr)
        return 1
    except (ValueError, KeyError) as exc:
        print(f"emran report: error: results_json: {source} is not a complete emran "
              f"results.json ({exc})", file=sys.stderr)
        return 1
    print(f"report: {out / 'report.html'}\nresults: {out / 'results.md'}")
    return 0


def _bench(args) -> int:
    from emran.bench import run_benchmarks

    out = Path(args.out)
    try:
        _writable_dir(out.parent if str(out.parent) else Path("."))
    except OSError as exc:
        print(f"emran bench: error: --out {out}: cannot write there ({exc.strerror or exc})",
              file=sys.stderr)
        return 1
    text = run_benchmarks(quick=args.quick, peers=not args.no_peers, progress=Progress(),
                          command=" ".join(["emran", *sys.argv[1:]]))
    tmp = out.with_name(f".{out.name}.partial")
    tmp.write_text(text)
    os.replace(tmp, out)
    print(f"\nwritten: {out}")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="emran", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    rep = sub.add_parser("reproduce", help="run the paper's experiments on the simulated arm")
    rep.add_argument("--out", default="results", help="output folder (default: results)")
    rep.add_argument("--seeds", type=_positive_int, default=None,
                     help="sensor-noise seeds per cell (default 5, or 2 with --quick)")
    rep.add_argument("--quick", action="store_true", help="fewer seeds and a shorter sweep")
    rep.add_argument("--plant", choices=("analytic", "mujoco"), default="analytic",
                     help="the simulated arm: the analytic model or its MuJoCo twin")
    rep.add_argument("--settings", default=None,
                     help="a settings file of emran tune for the equal-budget table "
                          "(default: the shipped one)")
    rep.set_defaults(run=_reproduce)

    tun = sub.add_parser("tune", help="tune every controller with the same budget (Optuna TPE) "
                         "on training references; writes a settings file")
    tun.add_argument("--trials", type=_positive_int, required=True,
                     help="trials per controller")
    tun.add_argument("--out", required=True, help="the settings file to write (JSON)")
    tun.add_argument("--seed", type=int, default=0, help="the samplers' seed (default 0)")
    tun.add_argument("--duration", type=float, default=30.0,
                     help="s per training and validation reference (default 30)")
    tun.set_defaults(run=_tune)

    rpt = sub.add_parser("report", help="rebuild report.html, results.md and the findings "
                         "from a results.json, without rerunning")
    rpt.add_argument("results_json", help="a results.json written by emran reproduce")
    rpt.add_argument("--out", required=True, help="output folder")
    rpt.add_argument("--readme", default=None,
                     help="also rewrite this README's generated results section")
    rpt.set_defaults(run=_report)

    bench = sub.add_parser("bench", help="benchmarks against peers; writes BENCHMARKS.md")
    bench.add_argument("--quick", action="store_true", help="few repeats, small problems")
    bench.add_argument("--out", default="BENCHMARKS.md",
                       help="output file (default: BENCHMARKS.md)")
    bench.add_argument("--no-peers", action="store_true",
                       help="emran's own cases only (no optional peer libraries)")
    bench.set_defaults(run=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    raise SystemExit(main())
