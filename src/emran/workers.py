"""Worker processes that end with the command that started them.

A process pool's workers outlive a parent killed by a signal (``kill``, a closed terminal, a
CI timeout): they go on computing, unseen, for as long as their task takes. Every pool of the
package starts its workers with :func:`end_with_parent`, which watches the parent and ends the
worker when the parent is gone.
"""

from __future__ import annotations

import os
import threading

__all__ = ["PARENT_CHECK_S", "end_with_parent"]

PARENT_CHECK_S = 1.0
"""s between two looks at the parent."""


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        threading.Event().wait(PARENT_CHECK_S)
    os._exit(1)  # the parent is gone: no one will read what this worker computes


def end_with_parent() -> None:
    """Start a daemon thread that ends this process once its parent has died (a pool's
    ``initializer``, or called first by one)."""
    threading.Thread(target=_watch, args=(os.getppid(),), name="emran-end-with-parent",
                     daemon=True).start()
