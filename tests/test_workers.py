"""A pool's worker ends when the command that started it is killed."""

import os
import signal
import subprocess
import sys
import time

CHILD = """
import concurrent.futures, os, sys, time
from emran.workers import end_with_parent

def sleep_long():
    return os.getpid(), time.sleep(120)

with concurrent.futures.ProcessPoolExecutor(1, initializer=end_with_parent) as pool:
    future = pool.submit(os.getpid)
    print(future.result(), flush=True)
    pool.submit(sleep_long)
    time.sleep(120)
"""


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # a zombie waits for its reaper, it does not run
        return fh.read().split()[2] != "Z"


def test_a_worker_ends_when_its_parent_is_killed():
    with subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE,
                          text=True) as parent:
        worker = int(parent.stdout.readline())
        assert _alive(worker)
        parent.send_signal(signal.SIGKILL)  # no cleanup of its own: only the watchdog acts
        parent.wait()
    deadline = time.monotonic() + 30
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(worker)
