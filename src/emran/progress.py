"""What a long command prints while it works: its first line at once, then a progress line that a
heartbeat redraws, so a terminal never sits silent while numba compiles or a cluster starts.

Every command of :mod:`emran.cli` that runs for more than a few seconds opens a :class:`Progress`
with the sentence that says what it is about to do; the work calls it as
``progress(done, total, label)`` after each step (``total`` None when unknown).
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from pathlib import Path

__all__ = ["COMPILE_ESTIMATE", "Progress", "kernels_cached"]

HEARTBEAT = 5.0
"""s between redraws when nothing has finished (a terminal redraws its line in place)."""
LOG_INTERVAL = 8.0
"""s between lines when the stream is not a terminal (a log file or a pipe)."""
COMPILE_ESTIMATE = "about 15 s on 2 cores"
"""How long the first run's compilation of the numba kernels takes on a 2-core machine with an
empty cache: ``emran reproduce --quick`` took 51 s cold and 40 s warm (the learner runs on the
compiled C library, so only the control, plant and loop kernels compile; PAPER-NOTES 35)."""


def kernels_cached() -> bool:
    """Whether numba's on-disk cache holds emran's compiled kernels (``.nbi`` index files beside
    the modules, or under ``NUMBA_CACHE_DIR``), so that this run will not compile them."""
    roots = [Path(__file__).parent]
    if os.environ.get("NUMBA_CACHE_DIR"):
        roots.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    return any(next(root.rglob("*.nbi"), None) is not None for root in roots)


def compile_note() -> str:
    """The clause a command's first line adds about the kernels."""
    if kernels_cached():
        return "the compiled kernels come from numba's cache"
    return (f"this first run compiles the numba kernels ({COMPILE_ESTIMATE}; later runs "
            "reuse the cache)")


class Progress:
    """A progress line on stderr: redrawn in place on a terminal, else a line every few seconds.

    ``with Progress("emran reproduce: ...") as progress:`` prints the sentence at once and
    starts the heartbeat, which redraws the line with the elapsed time every :data:`HEARTBEAT`
    s until the block ends, also while no step has finished yet.
    """

    def __init__(self, first_line: str = "", stream=None, width: int = 30):
        self.first_line = first_line
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = self.stream.isatty()
        self.start = time.perf_counter()
        self.state = (0, None, "starting")
        self._last_printed = -math.inf  # the first step is always shown
        self._printed_state = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> Progress:
        if self.first_line:
            self.stream.write(self.first_line + "\n")
            self.stream.flush()
        self._thread = threading.Thread(target=self._beat, name="emran-progress", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> bool:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if not self.tty and self.state != self._printed_state:  # the last step, not yet shown
            self._draw(final=True)
        if self.tty and self._last_printed > -math.inf:
            self.stream.write("\n")
            self.stream.flush()
        return False

    def __call__(self, done: int, total: int | None, label: str = "") -> None:
        with self._lock:
            self.state = (done, total, label)
            self._draw(final=total is not None and done >= total)

    def _beat(self) -> None:
        while not self._stop.wait(HEARTBEAT):
            with self._lock:
                self._draw(final=False, heartbeat=True)

    def line(self) -> str:
        """The progress line for the current state."""
        done, total, label = self.state
        elapsed = time.perf_counter() - self.start
        if total:
            filled = int(round(self.width * min(done / total, 1.0)))
            bar = f"[{'#' * filled}{'.' * (self.width - filled)}] {done}/{total}"
        else:
            bar = f"{done} done"
        return f"{bar} {elapsed:6.1f} s  {label}"

    def _draw(self, final: bool, heartbeat: bool = False) -> None:
        elapsed = time.perf_counter() - self.start
        if self.tty:
            self.stream.write("\r" + self.line()[:110].ljust(110))
        elif final or elapsed - self._last_printed >= (LOG_INTERVAL if heartbeat else 5.0):
            self.stream.write(self.line() + "\n")
        else:
            return
        self._last_printed, self._printed_state = elapsed, self.state
        self.stream.flush()
