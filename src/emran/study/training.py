"""Online training of the controller's network (the paper's section IV-B protocol).

An empty network learns online while the NN-SMC that uses it drives the arm along training
references, one payload per reference (:data:`TRAINING_PAYLOADS`); ``reproduce``, the tuning,
the benchmarks and the sweeps all train this way.
"""

from __future__ import annotations

import numpy as np

from emran.study import controllers as ctl
from emran.study.closed_loop import DT
from emran.trajectory import training_references

__all__ = ["TRAINING_PAYLOADS", "new_estimator", "train_online", "trained_estimator",
           "training_payloads"]

TRAINING_PAYLOADS = (0.0,)
"""kg per training reference: every training reference without payload (issue 8 item 7).

The earlier protocol (1, 2, 0 kg) made the warm start hurt: neurons grown on the start-up
transients of the payload runs were driven by the EKF to centres outside the data
(PAPER-NOTES 4). Measured before the change (3 seeds, the NN-SMC of the coordinate-searched
settings, 4 x 60 s training references, IAE deg*s on the test reference, no payload q2/q3 and
payload q2/q3): cold start 0.711 0.770 1.232 2.417; trained with (1, 2, 0) kg 1.018 0.977 1.584
2.694 (worse in every cell); with (0,) 0.707 0.776 1.216 2.409 (at the cold start's level:
better in three cells, +0.8 % in one); with (1, 2, 0) and no learning in each run's first 2 s
0.847 0.977 1.252 2.416. Keeping the centres inside the inputs seen would need a change in
``emran.network`` (a clip of each centre update to the running input range), which belongs to
the learner's owners; the protocol change needs none."""


def new_estimator(adaptive: bool = True, seed: int = 0, config=None, residual: bool = False):
    """An empty network (:func:`~emran.study.controllers.new_network`) as the estimate of
    n(k) it serves. Without ``config``: the shipped network as the shipped controller's
    estimate (its prior and bound, :func:`~emran.study.controllers.shipped_estimate`;
    ``residual``: under the TDE+NN-SMC's time-delay prior). With a ``config``: the network
    itself, or with ``residual`` wrapped to learn what the time-delay estimate leaves."""
    net = ctl.new_network(adaptive, seed, config)
    if config is None:
        return ctl.shipped_estimate(net, adaptive, residual)
    return ctl.with_prior(net, "time_delay" if residual else "zero")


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


def trained_estimator(model, bounds, run, seed: int, residual: bool, runs: int,
                      duration: float):
    """The shipped AEKF-EMRAN (:func:`new_estimator`, ``residual``: learning what the
    time-delay estimate leaves) after :func:`train_online` along ``runs`` training references
    of seed ``seed`` and ``duration`` s, in sector ``bounds`` (the 2-link arm's reference box;
    ``run`` as there). The protocol of ``emran reproduce``'s sweeps and of the benchmarks.
    Returns the estimator (runs = 0: an empty one, a cold start)."""
    estimator = new_estimator(True, seed, residual=residual)
    if runs > 0:
        train_online(estimator, model, bounds, run,
                     training_references(seed, n=runs, dt=DT, duration=duration))
    return estimator
