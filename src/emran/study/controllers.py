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
  our arm by the rule of :func:`best_pid_scale` (the benchmarks);
- ``Computed torque`` and ``Boundary-layer SMC``: the controllers a user would pick instead.

Every sliding mode controller uses the same sector, computed from the nominal model and the
scenario's uncertainty set (``sector_bounds``); the builders at the end make each kind from its
settings (:mod:`emran.study.settings`: the paper's, or the equal-budget tuner's), and the
registry (:mod:`emran.study.registry`) holds which builds which.
"""

from __future__ import annotations

import numpy as np

from emran.control import (
    BoundaryLayerSMC,
    ComputedTorqueController,
    DelayResidualEstimator,
    GuardedEstimator,
    PIDController,
    SlidingModeController,
    TimeDelayEstimator,
)
from emran.control.boundary_layer import uncertainty_gain
from emran.network import EMRAN, EMRANConfig
from emran.study.names import (
    EKF_EMRAN_SMC,
    NN_SMC,
    NN_SMC_COLD,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
)
from emran.study.settings import TABLE4, network_config_of, shipped

__all__ = ["PID_GAIN_SCALES", "PID_TUNING_SEED", "PRIORS", "SLIDING_MODE",
           "best_pid_scale", "boundary_layer", "boundary_layer_of", "computed_torque_of",
           "estimate_of", "estimate_prior", "guarded", "learns_residual", "network_config",
           "network_in", "network_prior", "new_network", "pid", "pid_of", "scaled_gains",
           "shipped_estimate", "sliding_mode", "sliding_mode_of", "time_delay_of",
           "with_prior"]

N_INPUTS, N_OUTPUTS = 6, 2
"""The network maps chi(k) of (33) (q2, q3, u_n2, u_n3, n2, n3) to n_hat(k) (n2, n3)."""


def network_config(adaptive: bool = True) -> EMRANConfig:
    """The closed-loop EMRAN the experiments and benchmarks use: the AEKF (the paper's
    EMRANAEKF, the NN-SMC's settings) or a plain EKF (Table V, the EKF-EMRAN SMC's), with
    Table I's settings changed as the shipped run of the equal-budget tuner chose
    (:mod:`emran.experiments.tuning`, :func:`emran.study.settings.shipped`).

    Table I was chosen "by trial and error" on the ERICC arm (section IV-B). On ours n(k) is
    dominated by differenced tachometer noise (PAPER-NOTES section 3), about ten times Table I's
    E1: with Table I the network grows on noise and the AEKF's process noise collapses.
    :meth:`EMRANConfig.paper` stays Table I.

    Examples
    --------
    >>> network_config().adaptive, network_config(False).adaptive
    (True, False)
    >>> chosen = shipped()["controllers"]["NN-SMC"]["settings"]["network"]
    >>> network_config().max_neurons == chosen.get("max_neurons")
    True
    """
    name = NN_SMC if adaptive else EKF_EMRAN_SMC
    return network_config_of(shipped()["controllers"][name]["settings"], adaptive)


def new_network(adaptive: bool = True, seed: int = 0, config: EMRANConfig | None = None) -> EMRAN:
    """An empty EMRAN for the controller's estimate of n(k).

    ``config`` replaces :func:`network_config` (the tuning of
    :mod:`emran.experiments.tuning` tries candidates this way); ``adaptive`` is then ignored.
    """
    config = network_config(adaptive) if config is None else config
    return EMRAN(N_INPUTS, N_OUTPUTS, config=config, seed=seed)


PRIORS = ("zero", "time_delay")
"""The prior mean of a network's estimate of n(k), a networked controller's ``"prior"``
setting: ``"zero"`` (the paper: the network learns n from nothing) or ``"time_delay"``, the
time-delay map n(k-1) of (33), so that the network starts as TDE-SMC (PAPER-NOTES 24)."""


def network_prior(settings: dict) -> str:
    """The prior of a networked controller's settings (:data:`PRIORS`; absent: "zero").

    >>> network_prior({"network": {}}), network_prior({"prior": "time_delay"})
    ('zero', 'time_delay')
    """
    prior = settings.get("prior", "zero")
    if prior not in PRIORS:
        raise ValueError(f"settings: prior must be one of {PRIORS}, got {prior!r}")
    return prior


def learns_residual(name: str) -> bool:
    """Whether controller ``name``'s network learns what the time-delay estimate leaves by
    definition, whatever its settings: the TDE+NN-SMC's (its prior the time-delay map).

    >>> learns_residual("TDE+NN-SMC"), learns_residual("NN-SMC")
    (True, False)
    """
    return name == TDE_NN_SMC


def estimate_prior(name: str, settings: dict) -> str:
    """The prior of controller ``name``'s network: the time-delay map for a controller that
    :func:`learns_residual` by definition, the others' their settings' (:func:`network_prior`)."""
    return "time_delay" if learns_residual(name) else network_prior(settings)


def guarded(settings: dict) -> bool:
    """Whether a networked controller's settings keep its network's output to what it knows
    (``"guarded"``, :class:`~emran.control.GuardedEstimator`; absent: False, as the paper;
    PAPER-NOTES 25)."""
    guard = settings.get("guarded", False)
    if not isinstance(guard, bool):
        raise ValueError(f"settings: guarded must be true or false, got {guard!r}")
    return guard


def with_prior(network, prior: str, guard: bool = False):
    """The estimate of n(k) of ``network`` (an EMRAN of any ``n_outputs``) with prior mean
    ``prior`` (:data:`PRIORS`), with
    ``guard`` kept to what it knows (:class:`~emran.control.GuardedEstimator`: its output
    within the range of its targets, the prior while its gate rejects; PAPER-NOTES 25).

    "zero": the network itself, n_hat = h(chi). "time_delay": n_hat = n(k-1) + h(chi), the
    network learning what the time-delay estimate leaves (:class:`~emran.control.
    DelayResidualEstimator`). The two are one learner with two prior means: with the linear
    tail (PAPER-NOTES 19) the residual form is exactly the network whose tail slopes start at
    the time-delay map A0 = [0 0 I] instead of 0 (the output is linear in the tail, so the
    filter's gradients, innovations and every decision are the same, PAPER-NOTES 24); without
    the tail the map is held fixed.
    """
    if prior not in PRIORS:
        raise ValueError(f"prior: expected one of {PRIORS}, got {prior!r}")
    n = network.n_outputs  # n joints: the 2-link arm's or an n-joint robot's network
    estimate = GuardedEstimator(network, n) if guard else network
    return DelayResidualEstimator(estimate, n) if prior == "time_delay" else estimate


def estimate_of(name: str, settings: dict, network):
    """The estimate of n(k) that controller ``name``'s ``settings`` make of ``network``: its
    prior (:func:`estimate_prior`) and guard (:func:`guarded`)."""
    return with_prior(network, estimate_prior(name, settings), guarded(settings))


def shipped_estimate(network, adaptive: bool = True, residual: bool = False):
    """:func:`estimate_of` ``network`` with the shipped NN-SMC's (``adaptive``) or EKF-EMRAN
    SMC's settings, the companion of :func:`network_config`; with ``residual`` under the
    TDE+NN-SMC's time-delay prior (the benchmarks' and sweeps' TDE+NN-SMC, which take the
    NN-SMC's network)."""
    own = NN_SMC if adaptive else EKF_EMRAN_SMC
    return estimate_of(TDE_NN_SMC if residual else own,
                       shipped()["controllers"][own]["settings"], network)


def network_in(estimate):
    """The network (the estimator that counts neurons) inside ``estimate``, itself or behind
    the wrappers of :func:`with_prior`; None if there is none."""
    while estimate is not None and not hasattr(estimate, "n_neurons"):
        estimate = getattr(estimate, "estimator", None)
    return estimate


def sliding_mode(model, bounds, dt, estimator=None, **options) -> SlidingModeController:
    """The sliding mode law on ``model`` with the sector of ``bounds`` (Table II otherwise)."""
    return SlidingModeController.from_bounds(model, bounds, dt, estimator=estimator, **options)


def boundary_layer(model, bounds, dt, slope, layer_gain: float,
                   voltage_limit=None) -> BoundaryLayerSMC:
    """The boundary-layer SMC with surface slope Lambda_c = ``slope`` (1/s, per joint or one)
    and the gain K of the uncertainty bound of (32), its layer phi = K / ``layer_gain`` (the
    linear gain on s inside the layer, 1/s); ``voltage_limit`` per joint (default the
    sector's)."""
    gain = uncertainty_gain(bounds, model.n_joints)
    return BoundaryLayerSMC.from_bounds(model, bounds, dt, lambda_c=slope,
                                        boundary_layer=gain / layer_gain,
                                        voltage_limit=_limit(bounds, voltage_limit))


PID_TUNING_SEED = 10_000
"""Seed of the training reference the PID is retuned on (distinct from every test seed)."""
PID_GAIN_SCALES = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
"""Common factors on Table IV's gains tried by the retuning rule (:func:`best_pid_scale`)."""


def pid(dt, voltage_limit, scale: float = 1.0) -> PIDController:
    """Table IV's PID with every gain multiplied by ``scale`` (1 = the paper's gains)."""
    return pid_of(None, None, dt, scaled_gains(TABLE4, {"scale": scale}),
                  voltage_limit=voltage_limit)


def scaled_gains(settings: dict, values: dict) -> dict:
    """A PID's ``settings`` (kp, ki, kd) with every gain multiplied by ``values["scale"]``:
    the retuning rule's one factor (:func:`best_pid_scale`), a sweep's ``scale``.

    >>> gains = scaled_gains({"kp": [1.0, 2.0], "ki": [0.5], "kd": [3.0]}, {"scale": 2.0})
    >>> gains["kp"] == [2.0, 4.0] and gains["kd"] == [6.0]
    True
    """
    scale = values["scale"]
    return {key: [scale * g for g in settings[key]] for key in ("kp", "ki", "kd")}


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


SLIDING_MODE = (SMC, TDE_SMC, NN_SMC, EKF_EMRAN_SMC, TDE_NN_SMC, NN_SMC_COLD)
"""The controllers that are the sliding mode law (27)-(32) with some estimate of n(k)."""

# The builders of the registered kinds (:mod:`emran.study.registry`), one per kind of law, each
# ``(model, bounds, dt, settings, estimator=None, **options)``: controller ``settings`` (the
# schema of :mod:`emran.study.settings`) for a scenario of sector ``bounds``, ``estimator`` the
# network-based estimate of n(k) of the NN-SMC family; every one takes ``voltage_limit`` (per
# joint; default ``bounds.voltage_limit``, the largest), and the sliding mode law's builders its
# other options too (e.g. Table II's ``rho_s``).


def sliding_mode_of(model, bounds, dt, settings, estimator=None, **options):
    """The sliding mode law (27)-(32) with the surface of ``settings["sliding"]`` and
    ``estimator`` (None: the paper's DT-SMC)."""
    sliding = settings["sliding"]
    return sliding_mode(model, bounds, dt, estimator=estimator,
                        lambda_=tuple(sliding["lambda_"]), alpha=float(sliding["alpha"]),
                        theta=tuple(sliding["theta"]), **options)


def time_delay_of(model, bounds, dt, settings, estimator=None, **options):
    """TDE-SMC: the sliding mode law with its own n_hat(k) = n(k-1) (``estimator`` unused)."""
    return sliding_mode_of(model, bounds, dt, settings, TimeDelayEstimator(model.n_joints),
                           **options)


def pid_of(model, bounds, dt, settings, estimator=None, voltage_limit=None):
    """The PID with the gains of ``settings`` (kp, ki, kd)."""
    return PIDController(kp=settings["kp"], ki=settings["ki"], kd=settings["kd"], dt=dt,
                         voltage_limit=_limit(bounds, voltage_limit))


def computed_torque_of(model, bounds, dt, settings, estimator=None, voltage_limit=None):
    """The computed-torque PD with the gains of ``settings`` (kp, kd)."""
    return ComputedTorqueController(model, dt, _limit(bounds, voltage_limit), kp=settings["kp"],
                                    kd=settings["kd"])


def boundary_layer_of(model, bounds, dt, settings, estimator=None, voltage_limit=None):
    """The boundary-layer SMC of :func:`boundary_layer` with ``settings`` (lambda_c,
    layer_gain)."""
    return boundary_layer(model, bounds, dt, settings["lambda_c"], settings["layer_gain"],
                          voltage_limit)


def _limit(bounds, voltage_limit):
    return bounds.voltage_limit if voltage_limit is None else voltage_limit
