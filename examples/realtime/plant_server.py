"""The MuJoCo arm as a separate process: serves measurements to the C loop over a Unix socket.

    python plant_server.py SOCKET_PATH RATE_HZ DURATION_S [--payload KG] [--seed N]

Per sample it sends q_s(k), qdot_s(k) (the sensors' reading) and the reference rows k, k+1, k+2,
then waits for the voltage u(k), holds it over one sample (MuJoCo) and answers with sample k+1.
At the end it prints one JSON line: samples served, IAE (40) of the true positions per joint
(deg s), and the time the plant spent per step (it runs as fast as it can; the C loop sets the
rate).
"""

import argparse
import json
import os
import socket
import struct
import time

import numpy as np

from emran.metrics import iae
from emran.robots import ArmParameters, MujocoPlant, Uncertainty
from emran.trajectory import paper_reference

MSG_IN = 11  # what the C loop reads: q (2), qd (2), reference rows (6), more-to-come flag


def realtime_priority(priority=70):
    """Ask for SCHED_FIFO (below the C loop's 80): the plant stands in for the arm, which would
    not share the controller's CPU. False if the system refuses."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError):
        return False
    return True


def serve(path, rate, duration, payload=0.0, seed=0):
    fifo = realtime_priority()
    dt = 1.0 / rate
    params = ArmParameters.ericc_like()
    truth = Uncertainty.realistic(params).replace(payload_mass=payload)
    plant = MujocoPlant(params, truth, dt=dt, seed=seed, timestep=min(0.001, dt))
    ref = paper_reference(dt, duration)
    rows = np.concatenate((ref.q, ref.q_ahead))
    n = ref.n_samples
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    server.listen(1)
    print(json.dumps({"listening": path}), flush=True)
    conn, _ = server.accept()
    m = plant.reset(ref.q[0], ref.qd[0])
    errors, step_times = np.zeros((n, 2)), []
    for k in range(n + 1):
        more = 1.0 if k < n else 0.0
        window = rows[min(k, n - 1) : min(k, n - 1) + 3].ravel()
        conn.sendall(struct.pack(f"{MSG_IN}d", *m.q, *m.qd, *window, more))
        if k == n:
            break
        errors[k] = plant.state[0] - ref.q[k]
        u = struct.unpack("2d", _receive(conn, 16))
        start = time.perf_counter()
        m = plant.step(np.array(u))
        step_times.append(time.perf_counter() - start)
    conn.close()
    server.close()
    q2, q3 = iae(errors, dt)
    return {"samples": n, "plant_sched_fifo": fifo, "iae_deg_s": [float(q2), float(q3)],
            "plant_step_median_us": float(np.median(step_times) * 1e6),
            "plant_step_max_us": float(np.max(step_times) * 1e6)}


def _receive(conn, size):
    data = b""
    while len(data) < size:
        chunk = conn.recv(size - len(data))
        if not chunk:
            raise ConnectionError("the controller closed the connection")
        data += chunk
    return data


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("socket")
    parser.add_argument("rate", type=float)
    parser.add_argument("duration", type=float)
    parser.add_argument("--payload", type=float, default=0.0)
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    print(json.dumps(serve(a.socket, a.rate, a.duration, a.payload, a.seed)), flush=True)
