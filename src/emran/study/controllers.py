"""The controllers compared by the experiments, each built the same way for every scenario.

- ``NN-SMC``: the paper's controller, the sliding mode law (27)-(32) with an AEKF-EMRAN estimate
  of n(k) inside the sector (``AEKF-EMRAN SMC`` in Table V is the same controller);
- ``EKF-EMRAN SMC``: the same with the EMRAN trained by a plain EKF (fixed noise statistics);
- ``SMC``: the same law with no estimator (the paper's standard DT-SMC);
- ``TDE-SMC``: the same law with the time-delay estimate n_hat(k) = n(k-1), the strongest simple
  baseline (PAPER-NOTES section 3);
- ``TDE+NN-SMC``: an ablation, n_hat(k) = n(k-1) + h(chi(k)), the AEKF-EMRAN
  learning what the time-delay estimate leaves;
- ``PID``: Table IV's gains (PAPER-NOTES 10); ``PID (retuned)``: the same structure retuned for
  our arm by the rule of :func:`best_pid_scale`.

Every sliding mode controller uses the same sector, computed from the nominal model and the
scenario's uncertainty set (``sector_bounds``), and the same Table II Lambda, alpha and theta.
"""

from __future__ import annotations

import numpy as np

from emran.control import BoundaryLayerSMC, PIDController, SlidingModeController, TimeDelayEstimator
from emran.control.boundary_layer import uncertainty_gain
from emran.network import EMRAN, EMRANConfig
from emran.study.closed_loop import DT

__all__ = ["PID_GAIN_SCALES", "PID_TUNING_SEED", "SLIDING_MODE_NAMES", "best_pid_scale",
           "boundary_layer", "network_config", "new_network", "pid", "shared_controller",
           "sliding_mode", "time_delay"]

N_INPUTS, N_OUTPUTS = 6, 2
"""The network maps chi(k) of (33) (q2, q3, u_n2, u_n3, n2, n3) to n_hat(k) (n2, n3)."""


AEKF_CHANGES = {"distance_threshold": 1.2, "error_threshold": 1.2e-2, "rms_threshold": 9e-3,
                "process_noise_floor": 1e-4, "measurement_noise0": 2.5e-5}
"""The AEKF-EMRAN's departures from Table I chosen by :mod:`emran.experiments.tuning`."""
EKF_CHANGES = {"distance_threshold": 0.6, "error_threshold": 4e-3, "rms_threshold": 3e-3,
               "prune_threshold": 1e-2}
"""The EKF-EMRAN's departures from Table I chosen by the same procedure and budget."""


def network_config(adaptive: bool = True) -> EMRANConfig:
    """The closed-loop EMRAN: the AEKF (the paper's EMRANAEKF) or a plain EKF (Table V), with
    Table I's settings retuned for our arm by :func:`emran.experiments.tuning.tune`.

    Table I was chosen "by trial and error" on the ERICC arm (section IV-B). On ours n(k) is
    dominated by differenced tachometer noise (std about 5e-3 rad/s per sample, PAPER-NOTES
    section 3), ten times Table I's E1 = 4e-4: with Table I the network grew on noise (up to
    41 neurons) and the AEKF's process noise collapsed to about 1.7e-5, so it stopped adapting.
    :meth:`EMRANConfig.paper` stays Table I; this function is what the experiments use.

    **Procedure** (fixed before it was run; details in :mod:`emran.experiments.tuning`): one
    pass of coordinate search from Table I, the same 9 coordinates and 20 candidates for the
    AEKF and the EKF; each candidate trains a fresh network online under the NN-SMC on three
    30-s training references (seed 100) with the candidate's payload protocol, then copies of it
    control the arm along a held-out 30-s training reference (seed 200) in the three scenarios,
    still learning. Objective: sum over the six scenario x joint cells of IAE / IAE(TDE-SMC on
    the same run), times 1 + 0.1 per neuron above 20 (largest count in training and
    validation). The test reference is never used.

    **Grid** (first value = Table I or the untuned protocol): training payloads (0, 1, 2) |
    (0,) | (1, 2, 0) kg; ``input_scale`` raw | commensurate (q / 0.5 rad, u_n / 0.05 V,
    n / 5e-3, PAPER-NOTES 14) | posture-weighted (u_n / 0.5 V, n / 5e-2); E3 0.3 | 0.6 | 1.2;
    (E1, E2) x 1 | 10 | 30; the process-noise coordinate (AEKF: floor of the one-stage q_hat,
    PAPER-NOTES 5; EKF: the constant q) 0 (AEKF) or 8e-3 (EKF) | 1e-5 | 1e-4 | 1e-3; sigma_v^2(0)
    1e-3 | 1e-4 | 2.5e-5; p0 0.2 | 0.02 | 1; gamma 0.4 | 0.8 | 1.2; (delta, xi) (3e-3, 100) |
    (1e-2, 100) | (3e-3, 400).

    **Chosen** (J = 6 would be TDE-SMC's level; lower is better):

    - AEKF (:data:`AEKF_CHANGES`), J 29.7 -> 7.73, at most 11 neurons: E3 = 1.2 (raw units,
      PAPER-NOTES 14: both input scalings grew to the safety cap of 60 neurons and were far
      worse), E1 = 1.2e-2 and E2 = 9e-3 (Table I x 30, above the noise of n), a process-noise
      floor of 1e-4 (PAPER-NOTES 5: Table I's floor 0 let q collapse; the floor keeps the filter
      adapting), sigma_v^2(0) = 2.5e-5 (the variance of n when it is tachometer noise).
    - EKF (:data:`EKF_CHANGES`), J 9.32 -> 7.90, at most 9 neurons: E3 = 0.6, E1 = 4e-3 and
      E2 = 3e-3 (Table I x 10), delta = 1e-2; its constant q = 8e-3 and R = 1e-3 of Table I
      were kept (every smaller q was worse: a high-gain filter that follows n).
    - Training protocol, chosen the same way by both: payloads 1, 2, 0 kg, so that the last
      training reference is without payload (:data:`emran.study.training.TRAINING_PAYLOADS`).

    Differences of a few per cent in J are within the noise of a single validation seed.
    Neither variant reached TDE-SMC's level on the validation runs (J = 6).

    Examples
    --------
    >>> network_config().distance_threshold, network_config(False).adaptive
    (1.2, False)
    >>> network_config().max_neurons is None
    True
    """
    return EMRANConfig.paper(adaptive=adaptive, **(AEKF_CHANGES if adaptive else EKF_CHANGES))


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


def boundary_layer(model, bounds, dt, slope: float, layer_gain: float) -> BoundaryLayerSMC:
    """The boundary-layer SMC with surface slope Lambda_c = ``slope`` (1/s) and the gain K of
    the uncertainty bound of (32), its layer phi = K / ``layer_gain`` (the linear gain on s
    inside the layer, 1/s)."""
    gain = uncertainty_gain(bounds, model.n_joints)
    return BoundaryLayerSMC.from_bounds(model, bounds, dt, lambda_c=slope,
                                        boundary_layer=gain / layer_gain)


PID_TUNING_SEED = 10_000
"""Seed of the training reference the PID is retuned on (distinct from every test seed)."""
PID_GAIN_SCALES = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
"""Common factors on Table IV's gains tried by the retuning rule (:func:`best_pid_scale`)."""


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


SLIDING_MODE_NAMES = ("SMC", "NN-SMC", "EKF-EMRAN SMC", "NN-SMC (cold start)", "TDE+NN-SMC")
"""The controllers that are the sliding mode law of (33) with a given estimator (none: SMC)."""


def shared_controller(name: str, model, bounds, voltage_limit: float, estimator=None,
                      pid_scale: float | None = None):
    """A fresh controller ``name`` of those ``reproduce``, the benchmarks and the sweeps run.

    One of :data:`SLIDING_MODE_NAMES` (the sliding mode law in sector ``bounds`` with
    ``estimator``), ``"TDE-SMC"``, ``"PID"`` (Table IV) or ``"PID (retuned)"`` (Table IV's
    gains times ``pid_scale``).

    >>> from emran.robots import ArmParameters, NominalModel
    >>> params = ArmParameters.ericc_like()
    >>> shared_controller("PID", NominalModel(params), None, params.voltage_limit).kp.shape
    (2,)
    """
    if name in SLIDING_MODE_NAMES:
        if (estimator is None) != (name == "SMC"):
            raise ValueError(f"estimator: {name!r} needs " + ("none" if name == "SMC" else "one"))
        return sliding_mode(model, bounds, DT, estimator=estimator)
    if name == "TDE-SMC":
        return time_delay(model, bounds, DT)
    if name == "PID":
        return pid(DT, voltage_limit)
    if name == "PID (retuned)":
        if pid_scale is None:
            raise ValueError("pid_scale: required for 'PID (retuned)'")
        return pid(DT, voltage_limit, pid_scale)
    raise ValueError(f"name: unknown controller {name!r}")
