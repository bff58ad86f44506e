"""The ``emran`` command: ``emran reproduce`` (the paper's experiments, on the paper's arm or on a
built-in robot), ``emran report`` (its report from a saved results.json), ``emran tune`` (the
equal-budget tuner), ``emran robots`` (the built-in robots), ``emran conditions`` (does a
network beat the time-delay estimate, under which conditions, and why), ``emran bench``,
``emran faults``,
``emran sweep`` and ``emran sweep-report`` (Monte Carlo on Dask) and ``emran export`` (the
controller as C)."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import tempfile
from pathlib import Path

import emran
from emran.bench import CASES as BENCH_CASES
from emran.extras import extra_for, require
from emran.files import find_section, replace_section, staged, write_text
from emran.progress import Progress, compile_note
from emran.robots.builtin import NAMES as BUILT_IN_ROBOTS
from emran.robots.parameters import TWO_LINK_ARMS

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad option on one line and exits with status 2, and takes an
    option only by its whole name (``--seed`` is not ``--seeds``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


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


def _reproduce(args) -> int:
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
    seeds = args.seeds or (2 if args.quick else 5)
    first = (f"emran reproduce: the paper's experiments on the {args.plant} 2-link arm, "
             f"{seeds} seeds{' (--quick)' if args.quick else ''}, both passes (paper and "
             f"equal-budget settings) on 2 workers; {compile_note()}")
    with staged(out) as folder, Progress(first) as progress:
        progress(0, None, "loading the package")
        from emran.experiments import reproduce, terminal_table, write_outputs

        results, runs, deployable = reproduce(plant=args.plant, n_seeds=args.seeds,
                                              quick=args.quick, progress=progress,
                                              settings=settings)
        write_outputs(results, runs, folder, deployable)
    print(terminal_table(results))
    print(f"\nreport: {out / 'report.html'}\nresults: {out / 'results.json'}\n"
          f"controllers to export: {out / 'controllers'} (emran export --from {out} "
          f"--controller NN-SMC --out controller)")
    return 0


def _tune(args) -> int:
    import contextlib

    from emran.experiments.tuning import BATCH, tune
    from emran.study import registry
    from emran.study import settings as st
    from emran.sweep.engine import cluster_client

    batch = BATCH if args.batch is None else args.batch
    tunable = registry.names(tuned=True)
    unknown = [n for n in args.controllers or () if n not in tunable]
    if unknown:
        print(f"emran tune: error: --controllers: expected some of {list(tunable)}, got "
              f"{unknown}", file=sys.stderr)
        return 2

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
    if args.controllers:
        command += " --controllers " + " ".join(shlex.quote(n) for n in args.controllers)
    on_cluster = args.scheduler is not None or args.workers is not None
    try:
        with (cluster_client(args.scheduler, args.workers) if on_cluster
              else contextlib.nullcontext()) as client:
            first = (f"emran tune: {args.trials} trials per controller, batches of {batch}, "
                     f"{args.duration:g} s training references; {compile_note()}")
            with Progress(first) as progress:
                document = tune(args.trials, seed=args.seed, duration=args.duration,
                                progress=progress, command=command, storage=args.storage,
                                client=client, batch=batch, controllers=args.controllers)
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
    # every --robot runs on its Pinocchio model, the 2-link arms too
    require("pinocchio", "emran reproduce --robot")
    first = (f"emran reproduce --robot {args.robot}: the three scenarios and the controllers "
             f"on {args.robot}{' (--quick)' if args.quick else ''}; {compile_note()}")
    with staged(out) as folder, Progress(first) as progress:
        progress(0, None, f"building {args.robot}'s models")
        from emran.experiments.robot_arm import reproduce_robot, write_robot_outputs

        results = reproduce_robot(args.robot, quick=args.quick, n_seeds=args.seeds,
                                  progress=progress)
        report = write_robot_outputs(results, folder)
    print(report)
    print(f"report: {out / 'report.md'}\nresults: {out / 'results.json'}")
    return 0


def _conditions(args) -> int:
    from emran.experiments.conditions import readme_markers

    out = Path(args.out)
    markers = readme_markers(args.robot)
    if not (_readme_or_error("conditions", args.readme, *markers)
            and _out_dir_or_error("conditions", out)):
        return 1
    from emran.study.setups import setup_class

    for library in setup_class(args.robot).LIBRARIES:
        require(library, "emran conditions --robot")
    from emran.experiments.conditions import BASELINE, BUDGETS, grid

    budget = BUDGETS["quick" if args.quick else "full"]
    conditions, estimators = grid(args.robot)
    if args.estimators is not None:  # the baseline first, as the study runs it
        estimators = tuple(dict.fromkeys([BASELINE, *args.estimators]))
    first = (f"emran conditions: {len(estimators)} estimators x {len(conditions)} conditions on "
             f"{args.robot}{' (--quick)' if args.quick else ''}, {budget.trials} trials each, "
             f"{budget.seeds} test seeds, on {args.workers} worker(s); {compile_note()}")
    with staged(out) as folder, Progress(first) as progress:
        progress(0, None, "loading the package")
        from emran.experiments.conditions import (
            conditions_study,
            verdict_sentences,
            write_outputs,
        )

        document = conditions_study(args.robot, quick=args.quick, estimators=estimators,
                                    workers=args.workers, progress=progress)
        write_outputs(document, folder)
    if args.readme is not None:
        from emran.experiments.conditions import readme_section

        replace_section(args.readme, *markers,
                        readme_section(document, (out / "conditions.json").as_posix()))
    print("\n".join(verdict_sentences(document)))
    print(f"\nreport: {out / 'report.html'}\nresults: {out / 'conditions.json'}")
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
    from emran.experiments.report import README_END, README_START, rebuild

    source, out = Path(args.results_json), Path(args.out)
    if not _readme_or_error("report", args.readme, README_START, README_END):
        return 1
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
    except ValueError as exc:  # the reader's message names the file, the JSON path, the rule
        print(f"emran report: error: {exc}", file=sys.stderr)
        return 1
    except KeyError as exc:
        print(f"emran report: error: results_json: {source} is not a complete emran "
              f"results.json (no {exc})", file=sys.stderr)
        return 1
    print(f"report: {out / 'report.html'}\nresults: {out / 'results.md'}")
    return 0


def _bench(args) -> int:
    from emran.bench import run_benchmarks

    out = Path(args.out)
    if not _file_dir_or_error("bench", out):
        return 1
    first = (f"emran bench: the benchmarks{' (--quick)' if args.quick else ''}, "
             f"{'without' if args.no_peers else 'with'} the peer libraries; {compile_note()}")
    with Progress(first) as progress:
        text = run_benchmarks(quick=args.quick, peers=not args.no_peers, progress=progress,
                              command=" ".join(["emran", *sys.argv[1:]]),
                              **({"cases": tuple(args.cases)} if args.cases else {}))
    write_text(out, text)
    print(f"\nwritten: {out}")
    return 0


def _export(args) -> int:
    from emran.export.deployable import find
    from emran.export.header import export

    try:
        settings, network = args.settings, args.network
        if args.from_ is not None:
            if settings is not None or network is not None:
                raise ValueError("--from: give either --from with --controller, or --settings "
                                 "(and --network), not both")
            if args.controller is None:
                raise ValueError("--controller: required with --from (e.g. NN-SMC)")
            settings, network = find(args.from_, args.controller, args.pass_)
        elif settings is None:
            raise ValueError("--settings: required without --from (or give --from "
                             "RESULTS_DIR --controller NAME)")
        elif args.controller is not None:
            raise ValueError("--controller: only with --from")
        out = export(settings, args.out, network, args.max_neurons)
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
        first = (f"emran faults: every controller through every fault on {args.robot}"
                 f"{' (--quick)' if args.quick else ''}; {compile_note()}")
        with Progress(first) as progress:
            measured = run_faults(args.robot, args.quick, progress=progress)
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
        first = (f"emran sweep: {args.spec} on "
                 f"{args.scheduler or 'an embedded Dask cluster'}, the workers started first "
                 f"({compile_note()})")
        with Progress(first) as progress:
            progress(0, None, "starting the cluster")
            with cluster_client(args.scheduler, args.workers) as client:
                counts = run_sweep(spec, out, client, draws=args.draws, chunk=args.chunk,
                                   progress=progress)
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


def _estimator_name(text: str) -> str:
    # read where it is used: the study's module is not loaded to build the parser
    from emran.experiments.conditions import ESTIMATORS

    if text not in ESTIMATORS:
        raise argparse.ArgumentTypeError(f"expected one of {list(ESTIMATORS)}, got {text!r}")
    return text


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="emran", description=__doc__)
    parser.add_argument("--version", action="version", version=f"emran {emran.__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    rep = sub.add_parser("reproduce", help="run the paper's experiments on the simulated arm")
    rep.add_argument("--out", type=_path, default="results",
                     help="output folder (default: results)")
    rep.add_argument("--seeds", type=_positive_int, default=None,
                     help="sensor-noise seeds per cell (default 5, or 2 with --quick)")
    rep.add_argument("--quick", action="store_true",
                     help="a smoke run, not the paper's figures: 2 seeds instead of 5, the "
                          "networks trained on 2 references of 30 s instead of 4 of 60 s, 3 "
                          "sweep points instead of 5 (with --robot: a 20 s reference, one 20 s "
                          "training reference, 1 seed)")
    rep.add_argument("--plant", choices=("analytic", "mujoco"), default="analytic",
                     help="the simulated arm: the analytic model or its MuJoCo twin")
    rep.add_argument("--settings", type=_path, default=None,
                     help="a settings file of emran tune for the equal-budget table "
                          "(default: the shipped one)")
    rep.add_argument("--robot", default=None, choices=BUILT_IN_ROBOTS, metavar="NAME",
                     help="run the scenarios and controllers on this built-in robot (MuJoCo "
                          "truth, Pinocchio nominal model: the robots extra; one of "
                          f"{', '.join(BUILT_IN_ROBOTS)}, see `emran robots`) instead of the "
                          "paper's 2-link arm")
    rep.set_defaults(run=_reproduce)

    cond = sub.add_parser("conditions", help="does an online network beat the one-line "
                          "time-delay estimate, by how much and why: every estimator tuned "
                          "with the same budget under conditions that stress it")
    cond.add_argument("--robot", default="ericc_like", choices=BUILT_IN_ROBOTS, metavar="NAME",
                      help="the arm (default ericc_like, the analytic 2-link plant: every "
                           "condition and estimator; puma560 and the other n-joint robots run "
                           "on their MuJoCo truth, the robots extra, a smaller grid)")
    cond.add_argument("--quick", action="store_true",
                      help="a smoke run, under 10 minutes on 2 cores: 4 trials per estimator "
                           "and condition instead of 16, 2 test seeds instead of 5, one 15 s "
                           "training and a 15 s validation reference instead of two of 30 s "
                           "and one of 30 s, a 20 s test reference instead of 60 s (periodic "
                           "task: 2 cycles instead of 3); its figures are not the study's")
    cond.add_argument("--estimators", nargs="+", metavar="NAME", default=None,
                      type=_estimator_name,
                      help="the estimators to compare (TDE-SMC, the baseline, always runs; "
                           "default: the robot's grid, which leaves out OS-ELM for its cost); "
                           "names as in the report, e.g. 'RBF-ELM' 'OS-ELM'")
    cond.add_argument("--workers", type=_positive_int, default=2,
                      help="processes to run the cells on (default 2)")
    cond.add_argument("--out", type=_path, required=True, help="output folder")
    cond.add_argument("--readme", type=_path, default=None,
                      help="also rewrite this README's generated conditions section (the answer)")
    cond.set_defaults(run=_conditions)

    robots = sub.add_parser("robots", help="list the built-in robots")
    robots.set_defaults(run=_robots)

    tun = sub.add_parser("tune", help="tune every controller with the same budget (Optuna TPE) "
                         "on training references; writes a settings file")
    tun.add_argument("--trials", type=_positive_int, required=True,
                     help="trials per controller")
    tun.add_argument("--out", type=_path, required=True, help="the settings file to write (JSON)")
    tun.add_argument("--controllers", nargs="+", default=None, metavar="NAME",
                     help="tune these registered controllers (and those they nest) only "
                          "(default: every one with a tuning space, emran.study.registry; "
                          "EMRAN_PLUGINS=module:function registers your own)")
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
    bench.add_argument("--quick", action="store_true",
                       help="a smoke run: few repeats and small problems, figures not for "
                            "BENCHMARKS.md")
    bench.add_argument("--out", type=_path, default="BENCHMARKS.md",
                       help="output file (default: BENCHMARKS.md)")
    bench.add_argument("--no-peers", action="store_true",
                       help="emran's own cases only (no optional peer libraries)")
    bench.add_argument("--cases", nargs="+", metavar="CASE", choices=BENCH_CASES,
                       help="only these sections, in this order (default: all of "
                            f"{', '.join(BENCH_CASES)}); the file holds only them")
    bench.set_defaults(run=_bench)

    exp = sub.add_parser("export", help="write the controller as C: a header with a trained "
                         "learner and the settings, the library, a Makefile and main.c",
                         description="Write a sliding mode controller as C. Either take it "
                         "from a reproduction (emran reproduce --out RESULTS_DIR writes every "
                         "controller's settings and trained network into RESULTS_DIR/"
                         "controllers/): emran export --from RESULTS_DIR --controller NN-SMC "
                         "--out DIR; or give the files: --settings FILE [--network FILE].")
    exp.add_argument("--from", dest="from_", type=_path, default=None, metavar="RESULTS_DIR",
                     help="the --out folder of emran reproduce, whose controllers/ holds the "
                          "settings and trained networks (designed for the payload scenario's "
                          "sector, trained on seed 0)")
    exp.add_argument("--controller", default=None, metavar="NAME",
                     help="with --from: the controller to export (NN-SMC, SMC, TDE-SMC, "
                          "TDE+NN-SMC, ...; controllers/controllers.json lists them)")
    exp.add_argument("--pass", dest="pass_", default="paper", choices=("paper", "tuned"),
                     help="with --from: the paper's settings (default) or the equal-budget "
                          "tuned ones")
    exp.add_argument("--settings", type=_path, default=None,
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
    faults.add_argument("--robot", default="ericc_like", choices=tuple(TWO_LINK_ARMS),
                        help="the simulated 2-link arm: ericc_like (default) or siciliano")
    faults.add_argument("--quick", action="store_true",
                        help="a smoke run: 6 s runs with each fault at 2 s, one 2 s training "
                             "reference, coarse sectors")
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


NEEDS = {"tune": ("optuna",), "conditions": ("optuna",), "sweep": ("distributed", "pyarrow"),
         "sweep-report": ("pyarrow",)}
"""The optional packages each command needs (:data:`emran.extras.EXTRAS` names their extras),
checked before the command prints or writes anything."""


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        for module in NEEDS.get(args.command, ()):
            require(module, f"emran {args.command}")
        return args.run(args)
    except ImportError as exc:
        missing = extra_for(exc)
        if missing is None:
            raise
        print(f"emran {args.command}: error: {missing}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
