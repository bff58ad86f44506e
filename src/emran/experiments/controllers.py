"""The controllers compared by the experiments, each built the same way for every scenario.

- ``NN-SMC``: the paper's controller, the sliding mode law (27)-(32) with an AEKF-EMRAN estimate
  of n(k) inside the sector (``AEKF-EMRAN SMC`` in Table V is the same controller);
- ``EKF-EMRAN SMC``: the same with the EMRAN trained by a plain EKF (fixed noise statistics);
- ``SMC``: the same law with no estimator (the paper's standard DT-SMC);
- ``TDE-SMC``: the same law with the time-delay estimate n_hat(k) = n(k-1), the strongest simple
  baseline (PAPER-NOTES section 3);
- ``PID``: Table IV's gains (PAPER-NOTES 10); ``PID (retuned)``: the same structure retuned for
  our arm by the rule of :func:`best_pid_scale`.

Every sliding mode controller uses the same sector, computed from the nominal model and the
scenario's uncertainty set (``sector_bounds``), and the same Table II Lambda, alpha and theta.
"""

from __future__ import annotations

import numpy as np

from emran.control import PIDController, SlidingModeController, TimeDelayEstimator
from emran.network import EMRAN, EMRANConfig

__all__ = ["PID_GAIN_SCALES", "best_pid_scale", "network_config", "new_network", "pid",
           "sliding_mode", "time_delay"]

N_INPUTS, N_OUTPUTS = 6, 2
"""The network maps chi(k) of (33) (q2, q3, u_n2, u_n3, n2, n3) to n_hat(k) (n2, n3)."""


def network_config(adaptive: bool = True) -> EMRANConfig:
    """Table I's EMRAN, with the AEKF (the paper's EMRANAEKF) or a plain EKF (Table V)."""
    return EMRANConfig.paper(adaptive=adaptive)


def new_network(adaptive: bool = True, seed: int = 0, config: EMRANConfig | None = None) -> EMRAN:
    """An empty EMRAN for the controller's estimate of n(k).

    ``config`` replaces :func:`network_config` (the tuning of
    :mod:`emran.experiments.tuning` tries candidates this way); ``adaptive`` is then ignored.
    """
    config = network_config(adaptive) if config is None else config
    return EMRAN(N_INPUTS, N_OUTPUTS, config=config, seed=seed)


def sliding_mode(model, bounds, dt, estimator=None, **options) -> SlidingModeController:
    """The sliding mode law on ``model`` with the sector of ``bounds`` (Table II otherwise)."""
    return SlidingModeController.from_bounds(model, bounds, dt, estimator=estimator, **options)


def time_delay(model, bounds, dt) -> SlidingModeController:
    """TDE-SMC: the sliding mode law with n_hat(k) = n(k-1)."""
    return sliding_mode(model, bounds, dt, estimator=TimeDelayEstimator(N_OUTPUTS))


PID_GAIN_SCALES = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
"""Common factors on Table IV's gains tried by :func:`retune_pid`."""


def pid(dt, voltage_limit, scale: float = 1.0) -> PIDController:
    """Table IV's PID with every gain multiplied by ``scale`` (1 = the paper's gains)."""
    paper = PIDController.paper(dt, voltage_limit)
    return PIDController(kp=scale * paper.kp, ki=scale * paper.ki, kd=scale * paper.kd, dt=dt,
                         voltage_limit=voltage_limit)


def best_pid_scale(tried: dict) -> float:
    """The retuning rule for the PID, fixed before any comparison was made.

    Table IV's gains were tuned for the ERICC arm, whose motors, gears and amplifier are not ours.
    Keeping their ratios, all three are multiplied by each factor of :data:`PID_GAIN_SCALES` and
    the closed loop is run on a *training* reference (never the test reference); ``tried`` maps
    each factor to the (2,) IAE it reached, or None where the loop went unstable. The factor of
    smallest summed IAE is kept.

    >>> best_pid_scale({1.0: [4.0, 4.0], 2.0: [1.0, 2.0], 4.0: None})
    2.0
    """
    usable = {s: float(np.sum(v)) for s, v in tried.items()
              if v is not None and np.all(np.isfinite(v))}
    if not usable:
        raise ValueError("tried: no gain factor gave a stable loop")
    return min(usable, key=usable.get)
