"""Tuning on the sweep's engine: an Optuna study whose trials run on a Dask cluster (or in this
process), stored in a journal file that survives a restart.

:func:`optimize` asks the study for a batch of trials (``ask(trial)`` suggests a trial's
parameters and returns its job), evaluates the batch's jobs at once (``evaluate(jobs)``: on the
cluster with :func:`map_jobs`, or :func:`spec_evaluator` for trials made of run specs) and
tells the study, until it holds ``trials`` finished trials. The study lives in
``JournalStorage(JournalFileBackend(path))`` (or in memory without a path): a killed tuner,
restarted with the same call, reopens it and runs only the trials still missing; a trial that
was running when it died is marked failed and asked again.

What is guaranteed. The suggestion of the trial in slot i (the i-th finished trial of the
study) comes from a TPE sampler seeded by ``(seed, i)`` alone (:func:`slot_sampler`), and the
trials of one batch are asked before any of them is told, so each sees exactly the finished
trials of the batches before it (TPE ignores failed and running trials). Hence the study's
finished trials - parameters, values, order - depend on ``seed``, ``batch`` and the
evaluation, not on the cluster's size, nor on whether or where the tuner was interrupted:
a tuner killed at any point but between the tells of one batch (a few milliseconds, after the
batch's whole evaluation) resumes to the trials of an uninterrupted run. Killed inside that
window, the batch's told trials stay and the rest are asked with them in the history, so the
later suggestions may differ. A different ``batch`` is a different search.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from emran.sweep.engine import evaluate

__all__ = ["finished_trials", "map_jobs", "open_study", "optimize", "share", "slot_sampler",
           "spec_evaluator"]


def open_study(path, name: str, direction: str = "minimize"):
    """The study ``name`` in the journal file ``path`` (created if missing; None: in memory).
    Its sampler is set per trial by :func:`optimize`."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = None
    if path is not None:
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        storage = JournalStorage(JournalFileBackend(str(path)))
    return optuna.create_study(study_name=name, storage=storage, load_if_exists=True,
                               direction=direction)


def slot_sampler(seed: int, slot: int, n_startup_trials: int = 10):
    """The TPE sampler that suggests the trial of ``slot`` (module docstring): seeded by
    ``(seed, slot)`` through a :class:`numpy.random.SeedSequence`."""
    import optuna

    state = np.random.SeedSequence([seed, slot]).generate_state(1)[0]
    return optuna.samplers.TPESampler(seed=int(state), n_startup_trials=n_startup_trials)


def finished_trials(study) -> list:
    """The study's finished (COMPLETE) trials, in the order they were asked."""
    import optuna

    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))


def _fail_stale(study) -> None:
    """Mark trials left running by a tuner that died as failed (they are asked again)."""
    import optuna

    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)


def optimize(study, trials: int, ask, evaluate_jobs, seed: int = 0, batch: int = 4,
             n_startup_trials: int = 10, on_told=None):
    """Run ``study`` to ``trials`` finished trials (module docstring); returns the study.

    ``ask(trial) -> job`` suggests the trial's parameters; ``evaluate_jobs(jobs) -> [(value,
    user_attrs), ...]`` evaluates a batch (same order); each trial gets its ``user_attrs``
    before it is told its value. ``on_told(slot, trial, value)`` is called after each tell.
    """
    for name, value, low in (("trials", trials, 1), ("batch", batch, 1),
                             ("n_startup_trials", n_startup_trials, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name}: expected an integer >= {low}, got {value!r}")
    _fail_stale(study)
    while (done := len(finished_trials(study))) < trials:
        asked, jobs = [], []
        for slot in range(done, min(done + batch, trials)):
            study.sampler = slot_sampler(seed, slot, n_startup_trials)
            trial = study.ask()
            jobs.append(ask(trial))
            asked.append(trial)
        results = evaluate_jobs(jobs)
        for slot, trial, (value, attrs) in zip(range(done, done + len(asked)), asked, results,
                                               strict=True):
            for key, attr in attrs.items():
                trial.set_user_attr(key, attr)
            study.tell(trial, value)
            if on_told is not None:
                on_told(slot, trial, value)
    return study


def share(client, *values) -> list:
    """``values`` sent to every worker of ``client``'s cluster once, as futures to pass to
    :func:`map_jobs` batch after batch (the caller holds them, so the cluster keeps the data);
    with no client, the values themselves."""
    if client is None:
        return list(values)
    # hash=False: a key of its own for every call. Keyed by the value's hash, a tuner run again
    # on the same cluster after one was interrupted re-scattered the same keys while the
    # scheduler was still releasing the interrupted run's, which then took the new data with
    # them (Dask's "lost dependencies", seen in tests/experiments/test_tuning.py's resume test)
    return [client.scatter(value, broadcast=True, hash=False) for value in values]


def map_jobs(client, function, jobs, *shared) -> list:
    """``[function(job, *shared) for job in jobs]``, on ``client``'s cluster (each job a task;
    ``shared`` as :func:`share` returned it) or, with no client, in this process."""
    if client is None:
        return [function(job, *shared) for job in jobs]
    futures = [client.submit(function, job, *shared, pure=False) for job in jobs]
    return client.gather(futures)


def spec_evaluator(client, score):
    """``evaluate_jobs`` for trials whose job is ``(trial, specs)``: every spec of the batch
    runs on ``client``'s cluster at once (:func:`emran.sweep.engine.evaluate`) and
    ``score(trial, rows) -> value`` turns a trial's rows (in its specs' order) into its
    objective."""
    def evaluate_jobs(jobs):
        rows = evaluate(client, [spec for _, specs in jobs for spec in specs])
        values, start = [], 0
        for trial, specs in jobs:
            values.append((score(trial, rows[start:start + len(specs)]), {}))
            start += len(specs)
        return values
    return evaluate_jobs
