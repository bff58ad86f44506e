"""The C NN-SMC at a fixed rate against the MuJoCo arm in another process; deadline misses.

    python examples/realtime/run.py [--rates 100 1000] [--duration 60] [--out FILE.json]

For each rate: sizes the sector of (32) for that sampling time, exports the controller with an
empty EMRAN (it learns online, in C) through ``emran export``, writes the nominal model's
parameters (``arm_model.h``), builds ``rt_loop.c`` with the system's C compiler, starts
``plant_server.py`` (MuJoCo) and runs the loop over a Unix socket for ``duration`` seconds of
reference. Prints, per rate: cycles, deadline misses, wake-up latency (jitter) and compute time,
the IAE (40) of the run and whether real-time scheduling was granted, with the load average
of the machine (the loop shares its CPU with whatever else runs).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from emran.control import SlidingModeController
from emran.export.build import C_FLAGS, SOURCES, find_compiler
from emran.export.header import export
from emran.export.settings import ControllerSettings
from emran.network import EMRAN
from emran.robots import ArmParameters, NominalModel, Uncertainty
from emran.robots import lumped as L
from emran.study.controllers import network_config
from emran.study.scenarios import sector_bounds

HERE = Path(__file__).resolve().parent


def arm_header(model) -> str:
    """#defines of the nominal model's base parameters (emran.robots.lumped), for rt_loop.c."""
    t = model.theta
    names = {"B11": L.B11, "B_COS": L.B_COS, "J2": L.J2, "ARM2": L.ARM2,
             "COUPLING": L.COUPLING, "G1": L.G1, "G2": L.G2}
    for base, sl in (("GAIN", L.GAIN), ("VISCOUS", L.VISCOUS), ("EMF", L.EMF)):
        names[f"{base}_0"], names[f"{base}_1"] = sl.start, sl.start + 1
    lines = ["/* arm_model.h - the nominal ERICC-like arm's base parameters (run.py) */"]
    lines += [f"#define ARM_{k} {float(t[i])!r}" for k, i in names.items()]
    return "\n".join(lines) + "\n"


def build(rate, folder: Path) -> Path:
    dt = 1.0 / rate
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    bounds = sector_bounds(model, Uncertainty.realistic(params), dt)
    smc = SlidingModeController.from_bounds(model, bounds, dt)
    (folder / "smc.json").write_text(ControllerSettings.from_controller(smc, bounds, "nn")
                                     .to_json())
    EMRAN(6, 2, network_config().replace(max_neurons=24), seed=0).save(folder / "net.npz")
    out = export(folder / "smc.json", folder / "c", folder / "net.npz")
    (out / "arm_model.h").write_text(arm_header(model))
    exe = out / "rt_loop"
    subprocess.run([find_compiler(), *C_FLAGS, f"-I{out}",
                    str(HERE / "rt_loop.c"), *(str(out / s) for s in SOURCES), "-o", str(exe),
                    "-lm"], check=True)
    return exe


def run_rate(rate, duration, folder: Path) -> dict:
    exe = build(rate, folder)
    sock = folder / "plant.sock"
    with subprocess.Popen([sys.executable, str(HERE / "plant_server.py"), str(sock), str(rate),
                           str(duration)], stdout=subprocess.PIPE, text=True) as plant:
        try:
            ready = json.loads(plant.stdout.readline())
            if ready.get("listening") != str(sock):
                raise RuntimeError(f"plant_server did not start: {ready}")
            load_before = os.getloadavg()
            loop = subprocess.run([str(exe), str(sock), str(rate)], capture_output=True,
                                  text=True, timeout=10 * duration + 60)
            if loop.returncode != 0:
                raise RuntimeError(f"rt_loop failed: {loop.stderr}")
            plant_result = json.loads(plant.stdout.readline())
            plant.wait(timeout=30)
        finally:
            if plant.poll() is None:
                plant.kill()
    return {**json.loads(loop.stdout), **plant_result, "duration_s": duration,
            "load_average_1min": [load_before[0], os.getloadavg()[0]], "cpus": os.cpu_count()}


def main(rates=(100.0, 1000.0), duration=60.0, out=None):
    results = []
    for rate in rates:
        with tempfile.TemporaryDirectory() as tmp:
            r = run_rate(rate, duration, Path(tmp))
        results.append(r)
        print(f"{rate:6.0f} Hz: {r['cycles']} cycles, {r['misses']} deadline misses; wake-up "
              f"latency mean {r['wake_mean_ns'] / 1e3:.1f} us, p99 {r['wake_p99_ns'] / 1e3:.1f} "
              f"us, max {r['wake_max_ns'] / 1e3:.1f} us; C step median "
              f"{r['compute_median_ns'] / 1e3:.2f} us, max {r['compute_max_ns'] / 1e3:.1f} us; "
              f"IAE {r['iae_deg_s'][0]:.3f} / {r['iae_deg_s'][1]:.3f} deg s; neurons "
              f"{r['neurons']}; SCHED_FIFO {'granted' if r['sched_fifo'] else 'refused'}; "
              f"load {r['load_average_1min'][0]:.1f} on {r['cpus']} CPUs")
    if out:
        tmp = Path(out).with_suffix(".partial")
        tmp.write_text(json.dumps(results, indent=1))
        os.replace(tmp, out)
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[100.0, 1000.0])
    parser.add_argument("--duration", type=float, default=60.0, help="reference length, s")
    parser.add_argument("--out", default=None, help="write the figures as JSON here")
    a = parser.parse_args()
    main(a.rates, a.duration, a.out)
