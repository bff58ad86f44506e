"""Online training of the controller's network (the paper's section IV-B protocol).

An empty network learns online while the NN-SMC that uses it drives the arm along training
references, one payload per reference (:data:`TRAINING_PAYLOADS`); ``reproduce``, the tuning,
the benchmarks and the sweeps all train this way.
"""

from __future__ import annotations

import numpy as np

from emran.control import DelayResidualEstimator
from emran.study import controllers as ctl
from emran.study.closed_loop import DT

__all__ = ["TRAINING_PAYLOADS", "new_estimator", "train_online", "training_payloads"]

TRAINING_PAYLOADS = (1.0, 2.0, 0.0)
"""kg per training reference, repeated so that the last one is without payload (the test
starts there); chosen by :mod:`emran.experiments.tuning` over (0, 1, 2) and (0,)."""


def new_estimator(adaptive: bool = True, seed: int = 0, config=None, residual: bool = False):
    """An empty network (:func:`~emran.study.controllers.new_network`); with ``residual``
    wrapped to learn what the time-delay estimate leaves (``TDE+NN-SMC``)."""
    net = ctl.new_network(adaptive, seed, config)
    return DelayResidualEstimator(net, ctl.N_OUTPUTS) if residual else net


def training_payloads(n: int, protocol=TRAINING_PAYLOADS) -> list[float]:
    """The payload (kg) of each of ``n`` training references: ``protocol`` repeated, aligned
    so that the last reference gets ``protocol[-1]`` (the payload the test starts from).

    >>> training_payloads(4, (0.0, 1.0, 2.0))
    [2.0, 0.0, 1.0, 2.0]
    >>> training_payloads(2, (2.0, 0.0))
    [2.0, 0.0]
    """
    return [float(protocol[(i - n) % len(protocol)]) for i in range(n)]


def train_online(estimator, model, bounds, run, references,
                 payloads=TRAINING_PAYLOADS) -> np.ndarray:
    """``estimator`` learns online while the NN-SMC (sector ``bounds``) that uses it drives
    the arm along each of ``references`` in turn, with the payload protocol ``payloads``
    (:func:`training_payloads`).

    ``run(controller, reference, payload)`` simulates one training run with ``payload`` kg and
    returns its :class:`emran.sim.SimulationResult`. Returns the neuron counts over all runs,
    (sum of the references' samples,).
    """
    neurons = []
    for ref, payload in zip(references, training_payloads(len(references), payloads),
                            strict=True):
        controller = ctl.sliding_mode(model, bounds, DT, estimator=estimator)
        neurons.append(run(controller, ref, payload).n_neurons)
    return np.concatenate(neurons)
