"""The ``emran`` command: ``emran reproduce`` (the paper's experiments, on the paper's arm or on a
built-in robot), ``emran report`` (its report from a saved results.json), ``emran tune`` (the
equal-budget tuner), ``emran robots`` (the built-in robots), ``emran bench``, ``emran faults``,
``emran sweep`` and ``emran sweep-report`` (Monte Carlo on Dask) and ``emran export`` (the
controller as C)."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from emran.files import find_section, replace_section, write_text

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


def _out_dir_or_error(command: str, out: Path, folder: Path | None = None) -> bool:
    """Whether ``folder`` (default: the output folder ``out`` itself) takes files; if not, say
    so for ``command``, naming ``--out``."""
    try:
        _writable_dir(out if folder is None else folder)
    except OSError as exc:
        print(f"emran {command}: error: --out {out}: cannot write there ({exc.strerror or exc})",
              file=sys.stderr)
        return False
    return True


def _file_dir_or_error(command: str, out: Path) -> bool:
    """Whether the folder of the output file ``out`` takes files; if not, say so for ``command``."""
    return _out_dir_or_error(command, out, out.parent if str(out.parent) else Path("."))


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
    if not _out_dir_or_error("reproduce", out):
        return 1
    if args.robot is not None:
        return _reproduce_robot(args, out)
    settings = None
    if args.settings is not None:
        from emran.study.settings import load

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
    import contextlib

    from emran.experiments.tuning import BATCH, tune
    from emran.study import settings as st
    from emran.sweep.engine import cluster_client

    batch = BATCH if args.batch is None else args.batch

    if args.scheduler is not None and args.workers is not None:
        print("emran tune: error: --workers: the cluster at --scheduler has its own workers",
              file=sys.stderr)
        return 2
    out = Path(args.out)
    if not _file_dir_or_error("tune", out):
        return 1
    if args.storage is not None and not _file_dir_or_error("tune", Path(args.storage)):
        return 1
    command = (f"emran tune --trials {args.trials} --out {args.out} --seed {args.seed} "
               f"--duration {args.duration:g} --batch {batch}")
    on_cluster = args.scheduler is not None or args.workers is not None
    try:
        with (cluster_client(args.scheduler, args.workers) if on_cluster
              else contextlib.nullcontext()) as client:
            document = tune(args.trials, seed=args.seed, duration=args.duration,
                            progress=Progress(), command=command, storage=args.storage,
                            client=client, batch=batch)
    except KeyboardInterrupt:
        resume = (f"rerun the same command to resume from {args.storage}" if args.storage
                  else "give --storage FILE to make a tuner resumable")
        print(f"\nemran tune: interrupted; {resume}", file=sys.stderr)
        return 130
    st.save(document, out)
    for name, entry in document["controllers"].items():
        print(f"{name:<22} best J = {entry['best_objective']:.4g} "
              f"(trial {entry['best_trial']} of {len(entry['trials'])})")
    print(f"\n{document['elapsed_s']:.0f} s; settings: {out}")
    return 0


def _reproduce_robot(args, out: Path) -> int:
    from emran.experiments.robot_arm import reproduce_robot, write_robot_outputs
    from emran.robots import load

    try:
        load(args.robot)
    except ValueError as exc:
        print(f"emran reproduce: error: --robot: {exc}", file=sys.stderr)
        return 2
    results = reproduce_robot(args.robot, quick=args.quick, n_seeds=args.seeds,
                              progress=Progress())
    staging = Path(tempfile.mkdtemp(prefix=".emran-partial-", dir=out))
    try:
        report = write_robot_outputs(results, staging)
        _publish(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(report)
    print(f"report: {out / 'report.md'}\nresults: {out / 'results.json'}")
    return 0


def _robots(args) -> int:
    from emran.robots import catalogue

    rows = catalogue()
    width = max(len(r["name"]) for r in rows)
    print(f"{'name':<{width}}  joints  actuation  source")
    for r in rows:
        print(f"{r['name']:<{width}}  {r['joints']:>6}  {r['actuation']:<9}  {r['source']}")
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
    if not _file_dir_or_error("bench", out):
        return 1
    text = run_benchmarks(quick=args.quick, peers=not args.no_peers, progress=Progress(),
                          command=" ".join(["emran", *sys.argv[1:]]))
    write_text(out, text)
    print(f"\nwritten: {out}")
    return 0


def _export(args) -> int:
    from emran.export.header import export

    try:
        out = export(args.settings, args.out, args.network, args.max_neurons)
    except (OSError, ValueError) as exc:
        print(f"emran export: error: {exc}", file=sys.stderr)
        return 1
    print(f"written: {out} (emran_model.h, the library, Makefile, main.c); build with "
          f"`make -C {out}`")
    return 0


def _readme_or_error(command: str, readme: str | None, start: str, end: str) -> bool:
    """True when ``readme`` is None or a file holding the generated section's two markers,
    checked before a command runs for minutes and then fails to write its section."""
    if readme is None:
        return True
    try:
        find_section(Path(readme).read_text(), start, end, f"--readme {readme}")
    except OSError as exc:
        print(f"emran {command}: error: --readme {readme}: {exc.strerror or exc}",
              file=sys.stderr)
        return False
    except ValueError as exc:
        print(f"emran {command}: error: {exc}", file=sys.stderr)
        return False
    return True


def _faults(args) -> int:
    from emran.faults import markdown_tables, run_faults, write_faults
    from emran.faults.report import README_END, README_START, readme_section

    out = Path(args.out)
    if not (_readme_or_error("faults", args.readme, README_START, README_END)
            and _out_dir_or_error("faults", out)):
        return 1
    try:
        measured = run_faults(args.robot, args.quick, progress=Progress())
    except ValueError as exc:
        print(f"emran faults: error: --{exc}", file=sys.stderr)
        return 2
    results = write_faults(measured, out)
    if args.readme is not None:
        replace_section(args.readme, README_START, README_END,
                        readme_section(results, source=(out / "faults.json").as_posix()))
    print(markdown_tables(results))
    print("\n".join(results["findings"]))
    print(f"\nreport: {out / 'faults.html'}\nresults: {out / 'faults.json'}")
    return 0


def _sweep(args) -> int:
    from emran.sweep import load_spec
    from emran.sweep.engine import cluster_client, run_sweep
    from emran.sweep.report import write_report

    try:
        spec = load_spec(args.spec)
        if args.scheduler is not None and args.workers is not None:
            raise ValueError("--workers: the cluster at --scheduler has its own workers")
    except ValueError as exc:
        print(f"emran sweep: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    if not _out_dir_or_error("sweep", out):
        return 1
    try:
        with cluster_client(args.scheduler, args.workers) as client:
            counts = run_sweep(spec, out, client, draws=args.draws, chunk=args.chunk)
    except KeyboardInterrupt:
        print(f"\nemran sweep: interrupted; the finished chunks are in {out / 'rows'}; rerun "
              "the same command to resume", file=sys.stderr)
        return 130
    except ValueError as exc:
        print(f"emran sweep: error: {exc}", file=sys.stderr)
        return 2
    report = write_report(out)
    print(f"{counts['ran']} runs done, {counts['skipped']} already there, "
          f"{counts['total']} in all\nresults: {out / 'rows'}\nreport: {report}")
    return 0


def _sweep_report(args) -> int:
    from emran.sweep.report import README_END, README_START, readme_section, write_report

    if not _readme_or_error("sweep-report", args.readme, README_START, README_END):
        return 1
    try:
        report = write_report(Path(args.dir))
    except (OSError, ValueError) as exc:
        print(f"emran sweep-report: error: {exc}", file=sys.stderr)
        return 1
    if args.readme is not None:
        summary = json.loads((Path(args.dir) / "summary.json").read_text())
        replace_section(args.readme, README_START, README_END,
                        readme_section(summary, (Path(args.dir) / "summary.json").as_posix()))
    print(f"report: {report}")
    return 0


def _path(text: str) -> str:
    """A file or folder argument: any non-empty text (an empty one would mean the current
    folder without saying so)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a non-empty path, got {text!r}")
    return text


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
    rep.add_argument("--out", type=_path, default="results",
                     help="output folder (default: results)")
    rep.add_argument("--seeds", type=_positive_int, default=None,
                     help="sensor-noise seeds per cell (default 5, or 2 with --quick)")
    rep.add_argument("--quick", action="store_true", help="fewer seeds and a shorter sweep")
    rep.add_argument("--plant", choices=("analytic", "mujoco"), default="analytic",
                     help="the simulated arm: the analytic model or its MuJoCo twin")
    rep.add_argument("--settings", type=_path, default=None,
                     help="a settings file of emran tune for the equal-budget table "
                          "(default: the shipped one)")
    rep.add_argument("--robot", default=None, metavar="NAME",
                     help="run the scenarios and controllers on this built-in robot (MuJoCo "
                          "truth, Pinocchio nominal model; see `emran robots`) instead of the "
                          "paper's 2-link arm")
    rep.set_defaults(run=_reproduce)

    robots = sub.add_parser("robots", help="list the built-in robots")
    robots.set_defaults(run=_robots)

    tun = sub.add_parser("tune", help="tune every controller with the same budget (Optuna TPE) "
                         "on training references; writes a settings file")
    tun.add_argument("--trials", type=_positive_int, required=True,
                     help="trials per controller")
    tun.add_argument("--out", type=_path, required=True, help="the settings file to write (JSON)")
    tun.add_argument("--seed", type=int, default=0, help="the samplers' seed (default 0)")
    tun.add_argument("--duration", type=float, default=30.0,
                     help="s per training and validation reference (default 30)")
    tun.add_argument("--batch", type=_positive_int, default=None,
                     help="trials asked together, run in parallel (default: "
                          "emran.experiments.tuning.BATCH); part of the search: the same batch "
                          "gives the same trials on any cluster")
    tun.add_argument("--storage", type=_path, default=None,
                     help="an Optuna journal file for the studies: a killed tuner rerun with "
                          "the same command resumes from it (default: in memory)")
    tun.add_argument("--scheduler", default=None,
                     help="run the trials on the Dask scheduler at tcp://HOST:PORT (default: "
                          "in this process)")
    tun.add_argument("--workers", type=_positive_int, default=None,
                     help="run the trials on an embedded LocalCluster of N workers")
    tun.set_defaults(run=_tune)

    rpt = sub.add_parser("report", help="rebuild report.html, results.md and the findings "
                         "from a results.json, without rerunning")
    rpt.add_argument("results_json", help="a results.json written by emran reproduce")
    rpt.add_argument("--out", type=_path, required=True, help="output folder")
    rpt.add_argument("--readme", type=_path, default=None,
                     help="also rewrite this README's generated results section")
    rpt.set_defaults(run=_report)

    bench = sub.add_parser("bench", help="benchmarks against peers; writes BENCHMARKS.md")
    bench.add_argument("--quick", action="store_true", help="few repeats, small problems")
    bench.add_argument("--out", type=_path, default="BENCHMARKS.md",
                       help="output file (default: BENCHMARKS.md)")
    bench.add_argument("--no-peers", action="store_true",
                       help="emran's own cases only (no optional peer libraries)")
    bench.set_defaults(run=_bench)

    exp = sub.add_parser("export", help="write the controller as C: a header with a trained "
                         "learner and the settings, the library, a Makefile and main.c")
    exp.add_argument("--settings", type=_path, required=True,
                     help="controller settings JSON (format: emran.export.settings)")
    exp.add_argument("--network", default=None,
                     help="learner file written by EMRAN.save (for the nn and tde+nn estimators)")
    exp.add_argument("--out", type=_path, required=True, help="output folder")
    exp.add_argument("--max-neurons", type=_positive_int, default=None,
                     help="the C learner's fixed capacity (default: the config's max_neurons, "
                     "else 32 or the network's size if larger)")
    exp.set_defaults(run=_export)
    faults = sub.add_parser("faults", help="every controller through sensor, actuator, load and "
                                           "learner faults; writes faults.json and faults.html")
    faults.add_argument("--out", type=_path, required=True, help="output folder")
    faults.add_argument("--robot", default="ericc",
                        help="the simulated arm: ericc (default) or siciliano")
    faults.add_argument("--quick", action="store_true", help="a 6-s run, small tuning")
    faults.add_argument("--readme", type=_path, default=None,
                        help="also rewrite this README's generated faults section")
    faults.set_defaults(run=_faults)
    sweep = sub.add_parser("sweep", help="Monte Carlo sweep of a spec on Dask (resumable)")
    sweep.add_argument("spec", help="the sweep spec (TOML, e.g. examples/sweep_2link.toml)")
    sweep.add_argument("--out", type=_path, required=True,
                       help="results folder (rows/*.parquet, sweep.json, report.html)")
    sweep.add_argument("--scheduler", default=None,
                       help="address of a running Dask scheduler, tcp://HOST:PORT (default: "
                            "an embedded LocalCluster)")
    sweep.add_argument("--workers", type=_positive_int, default=None,
                       help="worker processes of the embedded cluster (default: one per core)")
    sweep.add_argument("--draws", type=_positive_int, default=None,
                       help="draws per scenario (default: the spec's)")
    sweep.add_argument("--chunk", type=_positive_int, default=100,
                       help="rows per Parquet file (default 100)")
    sweep.set_defaults(run=_sweep)

    sweep_report = sub.add_parser("sweep-report", help="rebuild a sweep's HTML report")
    sweep_report.add_argument("dir", help="the sweep's --out folder")
    sweep_report.add_argument("--readme", type=_path, default=None,
                              help="also rewrite this README's generated sweep section")
    sweep_report.set_defaults(run=_sweep_report)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    raise SystemExit(main())
