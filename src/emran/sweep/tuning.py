"""Tuning on the sweep's engine: an Optuna study whose trials run on a Dask cluster, stored in
a journal file that survives a restart.

:func:`optimize` asks the study for a batch of trials, turns each into run specs
(``specs_for(trial)``), runs every spec of the batch on the cluster at once
(:func:`emran.sweep.engine.evaluate`), scores each trial from its rows (``score(trial, rows)``)
and tells the study, until it holds ``trials`` finished trials. The study lives in
``JournalStorage(JournalFileBackend(path))``: a killed tuner, restarted with the same call,
reopens it and runs only the trials still missing (a trial that was running when it died is
marked failed and not counted). The sampler is seeded, so the first ``batch`` suggestions of a
fresh study are the same on every machine.
"""

from __future__ import annotations

from pathlib import Path

from emran.sweep.engine import evaluate

__all__ = ["open_study", "optimize"]


def open_study(path, name: str, seed: int = 0, direction: str = "minimize"):
    """The study ``name`` in the journal file ``path`` (created if missing), with a seeded
    TPE sampler."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    storage = JournalStorage(JournalFileBackend(str(path)))
    return optuna.create_study(study_name=name, storage=storage, load_if_exists=True,
                               direction=direction,
                               sampler=optuna.samplers.TPESampler(seed=seed))


def _finished(study) -> int:
    import optuna

    return len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))


def _fail_stale(study) -> None:
    """Mark trials left running by a tuner that died as failed (they are asked again)."""
    import optuna

    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)


def optimize(study, trials: int, specs_for, score, client, batch: int = 4):
    """Run ``study`` to ``trials`` finished trials on ``client``'s cluster (module docstring);
    returns the study.

    ``specs_for(trial) -> list[RunSpec]`` suggests the trial's parameters and names its runs;
    ``score(trial, rows) -> float`` is its objective from those runs' rows (same order).
    """
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials: expected an integer >= 1, got {trials!r}")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch: expected an integer >= 1, got {batch!r}")
    _fail_stale(study)
    while (missing := trials - _finished(study)) > 0:
        asked = [study.ask() for _ in range(min(batch, missing))]
        specs = [specs_for(trial) for trial in asked]
        rows = evaluate(client, [s for group in specs for s in group])
        start = 0
        for trial, group in zip(asked, specs, strict=True):
            study.tell(trial, score(trial, rows[start:start + len(group)]))
            start += len(group)
    return study
