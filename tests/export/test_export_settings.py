"""What `emran export` accepts must build: the settings' derived values (g_M + rho_g, T^2,
T^2 (g_M + rho_g)) are checked like the values, every number of the header is finite C, the
library is sized for the joint count, and a hypothesis test builds and runs the folders of drawn
settings files at the edges of what validation accepts."""

import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from emran.cli import main
from emran.export import build, header
from emran.export import settings as settings_file
from emran.export.header import export, render_header
from emran.export.settings import ControllerSettings
from emran.network import EMRAN, EMRANConfig

TINY = sys.float_info.min  # the smallest normal double


def settings_data(n=2, **changes):
    data = {"format": "emran-smc-settings", "version": 1, "T": 0.01, "Lambda": [0.92] * n,
            "alpha": 0.95, "theta": [0.3] * n, "rho_s": 0.5, "g_M": 30.0, "rho_g": 5.0,
            "U_M": 10.0, "estimator": "tde", "outside": "paper"}
    return {**data, **changes}


@pytest.mark.parametrize(("changes", "message"), [
    ({"g_M": 1.7e308, "rho_g": 1.7e308}, "g_M + rho_g must be finite"),
    ({"T": 1e-200}, "T^2 = 0.0"),           # (30) would divide by zero
    ({"T": 1e200}, "T^2 = inf"),             # (30) would divide by inf
    ({"T": 1e-154}, "T^2 must be a finite normal"),  # T^2 subnormal: 1 / T^2 overflows
    ({"T": 1e-150, "g_M": 1e-10, "rho_g": 0.0}, "T^2 (g_M + rho_g) ="),
    ({"T": 1e150, "g_M": 1e10}, "T^2 (g_M + rho_g) ="),
])
def test_derived_values_are_refused_naming_the_settings(changes, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ControllerSettings.from_dict(settings_data(**changes))


def test_export_refuses_a_derived_overflow_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "smc.json").write_text(json.dumps(settings_data(g_M=1e308, rho_g=1e308)))
    code = main(["export", "--settings", str(tmp_path / "smc.json"), "--out",
                 str(tmp_path / "out")])
    assert code == 1 and "g_M + rho_g must be finite" in capsys.readouterr().err
    assert not (tmp_path / "out" / "emran_model.h").exists()


def test_the_header_writer_refuses_a_number_c_cannot_read():
    """Defence behind validation: a non-finite value reaching the writer (here forced into a
    validated object) is refused by name, never written as the identifier ``inf``."""
    s = ControllerSettings.from_dict(settings_data())
    object.__setattr__(s, "rho_g", math.inf)
    with pytest.raises(ValueError, match=r"g_M \+ rho_g = inf cannot be written into C"):
        render_header(s)
    object.__setattr__(s, "rho_g", 5.0)
    object.__setattr__(s, "theta", (0.3, math.nan))
    with pytest.raises(ValueError, match="theta = nan cannot be written into C"):
        render_header(s)


def test_too_many_joints_are_refused_with_the_limit():
    limit = settings_file.MAX_JOINTS
    with pytest.raises(ValueError, match=f"at most {limit}"):
        ControllerSettings.from_dict(settings_data(limit + 1))


def test_the_exported_library_is_sized_for_the_joints():
    assert f"#define EMRAN_MAX_JOINTS {build.MAX_JOINTS}\n" in header.library_header(2)
    assert "#define EMRAN_MAX_JOINTS 12\n" in header.library_header(12)
    assert (build.source_dir() / "emran.h").read_text().count(
        f"#define EMRAN_MAX_JOINTS {build.MAX_JOINTS}\n") == 1  # what the bindings assume


def _build_and_run(out):
    """`make` of the exported folder with warnings as errors, then its example loop, which
    must get through emran_model_init (the C checks accept what the Python accepted)."""
    flags = " ".join((*build.C_FLAGS, "-Werror"))
    done = subprocess.run(["make", "-C", str(out), f"CFLAGS={flags}"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    run = subprocess.run([str(out / "main")], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_more_joints_than_the_default_capacity_export_build_and_run(tmp_path):
    (tmp_path / "smc.json").write_text(json.dumps(settings_data(12)))
    out = export(tmp_path / "smc.json", tmp_path / "out")
    text = _build_and_run(out)
    error = float(text.split("after 10 s: ")[1].split(" rad")[0])
    assert error < 0.05  # the 12-joint example loop tracks its ramp


# ------------------------------------------------------------------ every accepted file builds

_NETWORKS: dict[int, Path] = {}
_NET_DIR = tempfile.TemporaryDirectory(prefix="emran-export-nets-")


def _network(n):
    """An EMRAN for n joints (3 n inputs (33), n outputs), trained a little, saved once."""
    if n not in _NETWORKS:
        net = EMRAN(3 * n, n, EMRANConfig.paper(max_neurons=6), seed=0)
        rng = np.random.default_rng(n)
        for _ in range(30):
            net.learn_one(rng.normal(0.0, 0.5, 3 * n), rng.normal(0.0, 0.01, n))
        _NETWORKS[n] = Path(_NET_DIR.name) / f"net{n}.npz"
        net.save(_NETWORKS[n])
    return _NETWORKS[n]


def edge(typical, low, high):
    """A value: typical, at the edges of what validation accepts, or anywhere between."""
    return st.one_of(st.just(typical), st.sampled_from([low, high]),
                     st.floats(low, high, allow_nan=False, allow_infinity=False))


T_RANGE = (math.sqrt(TINY) * 1.0000001, 1e154)  # T^2 normal and finite


@st.composite
def settings_files(draw):
    n = draw(st.integers(1, 12))
    half = sys.float_info.max / 2  # g_M + rho_g at the largest finite double
    return settings_data(
        n, T=draw(edge(0.01, *T_RANGE)), g_M=draw(edge(30.0, 1e-300, half)),
        rho_g=draw(edge(5.0, 0.0, half)), rho_s=draw(edge(0.5, 1e-300, 1e300)),
        U_M=draw(st.lists(edge(10.0, 1e-300, 1e300), min_size=n, max_size=n)),
        alpha=draw(edge(0.95, -0.9999999, 0.9999999)),
        theta=draw(st.lists(edge(0.3, 1e-300, 0.9999999), min_size=n, max_size=n)),
        Lambda=draw(st.lists(edge(0.92, -0.9999999, 0.9999999), min_size=n, max_size=n)),
        estimator=draw(st.sampled_from(["none", "tde", "nn", "tde+nn"])),
        outside=draw(st.sampled_from(["paper", "zero"])))


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=settings_files())
@example(data=settings_data(10))  # more joints than the library's default capacity
@example(data=settings_data(2, T=T_RANGE[0], g_M=1.0, rho_g=0.0, estimator="nn"))
@example(data=settings_data(3, T=1e154, g_M=sys.float_info.max / 1e308 / 1.1, rho_g=0.0,
                            U_M=1e300, rho_s=1e-300, estimator="tde+nn"))
@example(data=settings_data(1, g_M=sys.float_info.max / 2, rho_g=sys.float_info.max / 2))
def test_every_accepted_settings_file_exports_a_folder_that_builds_and_runs(data):
    try:
        ControllerSettings.from_dict(data)
    except ValueError as err:  # refused: the message names a setting of the file
        assert any(key in str(err) for key in ("T", "g_M", "rho_g", "Lambda", "theta", "alpha",
                                               "rho_s", "U_M")), err
        return
    with tempfile.TemporaryDirectory(prefix="emran-export-") as tmp:
        (Path(tmp) / "smc.json").write_text(json.dumps(data))
        n = len(data["theta"])
        network = _network(n) if data["estimator"] in ("nn", "tde+nn") else None
        out = export(Path(tmp) / "smc.json", Path(tmp) / "out", network)
        _build_and_run(out)
