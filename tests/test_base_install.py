"""The README's first command on a base install: a fresh virtual environment with
``pip install -e .`` and nothing else runs ``emran reproduce`` and every command's help; a
command that needs an extra says which in one line; the export example runs after it.

Every other test runs where every extra is installed, so only this one sees what a new user sees.
It installs from the package index the machine's pip is configured with (CI has one).
"""

import os
import subprocess
import venv
from pathlib import Path

import pytest

from emran.cli import build_parser

pytestmark = pytest.mark.slow  # a fresh venv and a base install: the long tier

ROOT = Path(__file__).resolve().parents[1]


def _subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A fresh venv with the base install; returns a runner of its ``emran``."""
    folder = tmp_path_factory.mktemp("base-install")
    venv.create(folder / "venv", with_pip=True)
    bin_dir = folder / "venv" / "bin"
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "NUMBA_CACHE_DIR")}
    env["PATH"] = os.pathsep.join([str(bin_dir), env.get("PATH", "")])
    done = subprocess.run([str(bin_dir / "python"), "-m", "pip", "install", "-q", "-e",
                           str(ROOT)], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]

    def run(*args, cwd=folder):
        return subprocess.run([str(bin_dir / "emran"), *args], env=env, cwd=cwd,
                              capture_output=True, text=True)

    run.folder, run.python = folder, bin_dir / "python"
    return run


def test_the_base_install_has_no_extra(base):
    for module in ("pinocchio", "example_robot_data", "distributed", "optuna", "river",
                   "sklearn", "mkdocs", "pyarrow"):
        done = subprocess.run([str(base.python), "-c", f"import {module}"],
                              capture_output=True, text=True)
        assert done.returncode != 0, f"{module} is in the base install"


def test_help_and_version_of_every_command(base):
    assert base("--version").stdout.startswith("emran ")
    assert base("--help").returncode == 0
    for command in _subcommands():
        done = base(command, "--help")
        assert done.returncode == 0, (command, done.stderr[-2000:])
        assert "usage: emran " + command in done.stdout


def test_robots_lists_every_robot(base):
    done = base("robots")
    assert done.returncode == 0, done.stderr
    assert "ericc_like" in done.stdout and "puma560" in done.stdout
    assert 'needs the robots extra: pip install -e ".[robots]"' in done.stdout


@pytest.mark.parametrize("argv, extra", [
    (["reproduce", "--robot", "puma560", "--quick", "--out", "r"], "robots"),
    (["tune", "--trials", "1", "--out", "s.json"], "tune"),
    (["sweep", str(ROOT / "examples" / "sweep_2link.toml"), "--out", "w"], "sweep"),
])
def test_a_command_needing_an_extra_says_which_in_one_line(base, argv, extra):
    done = base(*argv)
    assert done.returncode == 2
    lines = done.stderr.splitlines()  # checked before the command announces itself
    assert len(lines) == 1 and lines[0].startswith(f"emran {argv[0]}: error: "), done.stderr
    assert f'pip install -e ".[{extra}]"' in lines[0]


def test_reproduce_quick_then_the_readme_export_example(base):
    done = base("reproduce", "--quick", "--out", "results")
    assert done.returncode == 0, done.stderr[-3000:]
    first = done.stderr.splitlines()[0]
    assert first.startswith("emran reproduce: the paper's experiments") and "kernels" in first
    out = base.folder / "results"
    for name in ("report.html", "results.md", "results.json", "controllers/controllers.json"):
        assert (out / name).is_file(), name
    assert not list(out.glob(".emran-partial-*"))
    assert all(not set(p.name) & set(", =") for p in out.rglob("*"))
    # the README's export example, as written, after the first command
    done = base("export", "--from", "results", "--controller", "NN-SMC", "--out", "controller")
    assert done.returncode == 0, done.stderr
    built = subprocess.run(["make", "-s", "-C", str(base.folder / "controller")],
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
