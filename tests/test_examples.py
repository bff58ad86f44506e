"""The examples run as a new user would run them, and say what they claim."""

import runpy
import sys
from pathlib import Path

import numpy as np

from emran.metrics import iae

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_learn_hermite_prints_a_small_error(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["learn_hermite.py"])
    runpy.run_path(str(EXAMPLES / "learn_hermite.py"), run_name="__main__")
    out = capsys.readouterr().out
    rmse = float(out.split("test RMSE")[1].split()[0])
    assert rmse <= 0.05


def test_closed_loop_example_orders_the_controllers(tmp_path, capsys):
    module = runpy.run_path(str(EXAMPLES / "closed_loop.py"))
    results = module["main"](payload=0.0, plot=tmp_path / "run.png")
    assert (tmp_path / "run.png").is_file()
    smc, nn = (iae(results[name].tracking_error, 0.01) for name in ("SMC", "NN-SMC"))
    assert np.all(nn < 0.5 * smc)
    assert "NN-SMC" in capsys.readouterr().out


def test_realtime_example_runs_the_c_loop_against_mujoco(capsys):
    module = runpy.run_path(str(EXAMPLES / "realtime" / "run.py"))
    (result,) = module["main"](rates=(100.0,), duration=1.0)
    assert result["cycles"] == result["samples"] == 100  # one C step per plant sample
    assert result["misses"] >= 0 and result["wake_max_ns"] >= result["wake_median_ns"] >= 0
    assert max(result["iae_deg_s"]) < 1.0  # the C controller tracks the MuJoCo arm
    assert "deadline misses" in capsys.readouterr().out
