"""Running many :class:`~emran.study.run.RunSpec` on Dask: the embedded ``LocalCluster`` (one
single-threaded worker process per core) by default, or any running cluster by its address.

Every run is one Dask task named by its spec hash; the client writes the rows back to the
:class:`~emran.sweep.store.ResultStore` a chunk at a time, so an interrupted sweep keeps every
chunk it finished, and the next call runs only what is missing. A worker that dies costs only
the runs it held: the scheduler runs them again elsewhere, and since a row depends on its spec
alone, the dataset is the one a serial run gives.
"""

from __future__ import annotations

import contextlib
import logging
import os
import uuid

from emran.provenance import provenance
from emran.study.run import RunSpec, execute
from emran.sweep.spec import SweepSpec

__all__ = ["cluster_client", "evaluate", "run_serial", "run_sweep"]

DEFAULT_CHUNK = 100
"""Rows per Parquet file."""


@contextlib.contextmanager
def cluster_client(scheduler: str | None = None, workers: int | None = None):
    """A ``distributed.Client``: on the cluster at ``scheduler`` (``tcp://HOST:PORT``), or on
    an embedded ``LocalCluster`` of ``workers`` single-threaded processes (default: one per
    core), closed on exit."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise ValueError("workers: the cluster at --scheduler has its own workers")
        with Client(scheduler) as client:
            yield client
        return
    workers = os.cpu_count() or 1 if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def _submit(client, specs: list[RunSpec]):
    # the keys name the runs; the call's own token keeps them apart from the keys of an
    # interrupted call that the scheduler may still be cancelling
    token = uuid.uuid4().hex[:8]
    return client.map(execute, specs, key=[f"emran-run-{s.hash}-{token}" for s in specs],
                      retries=2)


def evaluate(client, specs: list[RunSpec]) -> list[dict]:
    """The rows of ``specs`` run on ``client``'s cluster, in the order of ``specs`` (the
    primitive a tuner evaluates its trials with).

    Equal specs are run once.
    """
    futures = _submit(client, list(dict.fromkeys(specs)))
    by_hash = dict(zip((s.hash for s in dict.fromkeys(specs)), client.gather(futures),
                       strict=True))
    return [by_hash[s.hash] for s in specs]


def run_serial(specs: list[RunSpec]) -> list[dict]:
    """The rows of ``specs`` run one after the other in this process (the reference a
    distributed sweep must equal)."""
    return [execute(s) for s in specs]


def run_sweep(spec: SweepSpec, out, client, draws: int | None = None,
              chunk: int = DEFAULT_CHUNK, progress=None, on_row=None) -> dict:
    """Run every missing run of ``spec`` (``draws`` replaces its count) on ``client``, writing
    the rows to ``out``; returns {"total", "skipped", "ran"}.

    ``progress(done, total, label)`` (:class:`emran.progress.Progress`) is told when the runs
    are submitted and after each row.

    ``on_row(row)`` is called for each new row after it joins the chunk being filled (an
    exception there, like Ctrl-C, stops the sweep after that chunk is written).
    """
    from distributed import as_completed

    # pyarrow (the sweep extra) only where rows are stored: the tuner evaluates on this module
    # with the tune extra alone
    from emran.sweep.store import ResultStore

    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk: expected an integer >= 1, got {chunk!r}")
    specs = spec.expand(draws)
    store = ResultStore(out)
    store.create({"spec": spec.to_json(), "draws": draws or spec.draws, "runs": len(specs),
                  "provenance": provenance()})
    done = store.finished()
    todo = [s for s in specs if s.hash not in done]
    counts = {"total": len(specs), "skipped": len(specs) - len(todo), "ran": 0}
    if not todo:
        return counts
    buffer: list[dict] = []
    # a window of runs in flight, refilled as they finish: the scheduler never holds the
    # whole sweep, rows start to arrive at once, and Ctrl-C has little to cancel
    window = max(16, 4 * max(1, len(client.scheduler_info()["workers"])))
    pending = iter(range(0, len(todo), window))
    futures = as_completed(_submit(client, todo[:window]))
    next(pending)
    def tell(label):
        if progress is not None:
            progress(counts["skipped"] + counts["ran"], len(specs), label)

    tell(f"{len(todo)} runs submitted, waiting for the first (each worker builds its arm "
         "and compiles its kernels first)")
    try:
        for future in futures:
            buffer.append(future.result())
            future.release()
            counts["ran"] += 1
            tell(f"{counts['ran']} of {len(todo)} new runs done")
            if futures.count() < window // 2:
                start = next(pending, None)
                if start is not None:
                    futures.update(_submit(client, todo[start:start + window]))
            if on_row is not None:
                on_row(buffer[-1])
            if len(buffer) >= chunk:
                store.write(buffer)
                buffer = []
    finally:
        if buffer:
            store.write(buffer)
        client.cancel(list(futures.futures))
    return counts
