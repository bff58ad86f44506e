"""What a new user meets first: the CLI's habits (version, whole option names, one robot name,
an extra that is missing named in one line), the progress line that never goes silent, the
staging folders a killed run leaves, and file names a shell takes."""

import io
import os
import subprocess
import sys
import time

import pytest

from emran import __version__
from emran.cli import build_parser, main
from emran.extras import EXTRAS, MissingExtra, extra_for, require
from emran.files import STAGING_PREFIX, file_stem, remove_stale_staging, staged
from emran.progress import Progress


def test_version_is_the_package_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"emran {__version__}"


@pytest.mark.parametrize("argv", [["reproduce", "--seed", "3"], ["tune", "--trial", "2",
                                                                  "--out", "x.json"],
                                  ["bench", "--quic"]])
def test_an_abbreviated_option_is_refused_not_guessed(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err  # the short form is unknown, or the long one still missing
    assert "unrecognized arguments" in err or "the following arguments are required" in err


def test_every_command_names_a_robot_the_same_way(capsys):
    parser = build_parser()
    assert parser.parse_args(["faults", "--out", "x"]).robot == "ericc_like"
    assert parser.parse_args(["reproduce", "--robot", "ericc_like"]).robot == "ericc_like"
    for argv in (["faults", "--robot", "ericc", "--out", "x"], ["reproduce", "--robot", "ericc"]):
        with pytest.raises(SystemExit):
            parser.parse_args(argv)
        assert "invalid choice: 'ericc'" in capsys.readouterr().err


def test_a_missing_extra_is_one_line_naming_it(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "optuna", None)  # what an install without [tune] sees
    code = main(["tune", "--trials", "1", "--out", str(tmp_path / "s.json")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("emran tune: error: ") and 'pip install -e ".[tune]"' in err


def test_extra_for_maps_only_the_optional_packages():
    for module, extra in EXTRAS.items():
        found = extra_for(ModuleNotFoundError(f"No module named {module!r}", name=module))
        assert isinstance(found, MissingExtra) and found.extra == extra
    assert extra_for(ModuleNotFoundError("x", name="pinocchio.utils")).extra == "robots"
    assert extra_for(ModuleNotFoundError("x", name="numpy")) is None
    assert extra_for(ValueError("pinocchio")) is None


def test_require_names_the_extra_and_what_needs_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    with pytest.raises(MissingExtra, match=r"'pinocchio' for the model: pip install -e "
                                           r'"\.\[robots\]"'):
        require("pinocchio", "the model")
    with pytest.raises(ModuleNotFoundError) as err:
        require("surely_not_a_module_emran_needs")
    assert not isinstance(err.value, MissingExtra)


class _Log(io.StringIO):
    def isatty(self):
        return False


def test_progress_prints_its_first_line_at_once_and_beats_while_nothing_finishes(monkeypatch):
    import emran.progress as progress_module

    monkeypatch.setattr(progress_module, "HEARTBEAT", 0.01)
    monkeypatch.setattr(progress_module, "LOG_INTERVAL", 0.0)
    stream = _Log()
    with Progress("emran x: about to work", stream=stream) as progress:
        assert stream.getvalue() == "emran x: about to work\n"
        deadline = time.monotonic() + 10
        while stream.getvalue().count("\n") < 3 and time.monotonic() < deadline:
            time.sleep(0.01)
        beats = stream.getvalue().splitlines()[1:]
        assert len(beats) >= 2 and all("starting" in line for line in beats)
        progress(3, 4, "the third")
    lines = stream.getvalue().splitlines()
    assert any(line.startswith("[") and "3/4" in line and "the third" in line
               for line in lines)


def test_progress_without_a_total_counts():
    stream = _Log()
    progress = Progress(stream=stream)
    progress(7, None, "rows")
    assert stream.getvalue().startswith("7 done ") and "rows" in stream.getvalue()


def test_staging_leaves_nothing_behind_and_removes_what_a_killed_run_left(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f"{STAGING_PREFIX}{dead.pid}-abc"
    stale.mkdir()
    (stale / "big.csv").write_text("x")
    alive = tmp_path / f"{STAGING_PREFIX}{os.getpid()}-def"
    alive.mkdir()
    with pytest.raises(RuntimeError), staged(tmp_path) as folder:
        assert not stale.exists() and alive.exists()  # a running run's folder is kept
        (folder / "results.json").write_text("{}")
        raise RuntimeError("the run failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == [alive.name]
    with staged(tmp_path) as folder:
        (folder / "results.json").write_text("{}")
    assert (tmp_path / "results.json").read_text() == "{}"
    assert remove_stale_staging(tmp_path) == []


@pytest.mark.parametrize("name", ["NN-SMC, Table II rho_s, u_n = 0 outside",
                                  "NN-SMC (cold start)", "Boundary-layer SMC", "a/b\\c", "é1"])
def test_file_stems_need_no_quoting(name):
    stem = file_stem(name)
    assert stem and all(c.isascii() and (c.isalnum() or c in "._+-") for c in stem)
    assert not stem.startswith(("-", ".")) or name.startswith("-")


def test_a_name_without_letters_has_no_stem():
    with pytest.raises(ValueError, match="name: expected some letters or digits"):
        file_stem(" , = ")


def test_the_tuner_and_the_conditions_study_need_no_sweep_extra():
    """emran tune and emran conditions run with the tune extra alone: pyarrow and Dask are
    imported only where rows are stored or a cluster starts."""
    code = ("import sys\n"
            "for m in ('pyarrow', 'distributed', 'dask', 'pandas'): sys.modules[m] = None\n"
            "import emran.experiments.tuning, emran.sweep.tuning, emran.experiments.conditions\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
