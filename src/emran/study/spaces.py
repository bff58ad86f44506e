"""The tuning spaces of the built-in controllers, and how a trial's flat parameters become a
controller's settings (the schema of :mod:`emran.study.settings`).

The tuner (:mod:`emran.experiments.tuning`) searches these spaces with the same budget for
every controller; the registry (:mod:`emran.study.registry`) declares each built-in controller
with its space from here. A space maps a parameter to ``(low, high, log)`` (a float) or a
:class:`Choice`; :func:`suggest_space` asks an Optuna trial for one point of it.
"""

from __future__ import annotations

from dataclasses import dataclass

from emran.study import controllers as ctl
from emran.study.names import (
    BOUNDARY_LAYER_SMC,
    COMPUTED_TORQUE,
    EKF_EMRAN_SMC,
    NN_SMC,
    PID,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
)

__all__ = ["ADAPTIVE_SPACE", "FILTER_SPACE", "GUARDED", "HELD_AT_PRIOR", "NESTS", "NETWORKED",
           "NETWORK_SPACE", "PRIOR_SPACE", "SLIDING_SPACE", "SPACES", "Choice", "nested_params",
           "settings_from", "suggest_space"]

NETWORKED = {NN_SMC: True, EKF_EMRAN_SMC: False, TDE_NN_SMC: True}
"""The controllers with a network, and whether its filter is the AEKF (adaptive)."""

SLIDING_SPACE = {"lambda_2": (0.5, 0.99, False), "lambda_3": (0.5, 0.99, False),
                 "alpha": (0.5, 0.99, False), "theta_2": (0.01, 0.99, True),
                 "theta_3": (0.01, 0.99, True)}
"""(low, high, log) per parameter; Table II (0.92, 0.91, 0.95, 0.1624, 0.5019) is inside."""
NETWORK_SPACE = {"distance_threshold": (0.1, 3.0, True), "threshold_factor": (1.0, 100.0, True),
                 "process_noise": (1e-6, 1e-2, True), "measurement_noise0": (1e-6, 1e-2, True),
                 "p0": (0.01, 1.0, True), "overlap": (0.2, 1.5, False),
                 "prune_threshold": (1e-3, 3e-2, True)}
"""E3; E1 = 4e-4 and E2 = 3e-4 times one factor (both compare errors of n with the same noise);
the AEKF's process-noise floor or the EKF's constant q; sigma_v^2(0); p0; gamma; delta. Table I
(0.3, 1, -, 1e-3, 0.2, 0.4, 3e-3) is inside, but for its process-noise floor 0 (PAPER-NOTES 5)."""


@dataclass(frozen=True)
class Choice:
    """A categorical parameter of a space: one of ``options`` (None allowed: "off")."""

    options: tuple


FILTER_SPACE = {"gate_probability": Choice((None, 0.99, 0.999, 0.9999)),
                "max_neurons": Choice((5, 10, 20)),
                "linear_tail": Choice((False, True))}
"""How every network learns, beside Table I's thresholds: the innovation gate (PAPER-NOTES 16;
None is off), a cap on the neurons (always one in the loop: a controller's step must take a
bounded time, and a growing network's does not; the paper's holds about 12 and the target is
at most 20, PAPER-NOTES 25) and the linear tail
(PAPER-NOTES 19: with it the network can hold the time-delay estimate, linear in the pattern
(33)). An entry named after a field of :class:`~emran.network.EMRANConfig` goes to the settings
as it is, so a new option of the learner is one more :class:`Choice` here."""
ADAPTIVE_SPACE = {"noise_estimator": Choice(("windowed", "vb")),
                  "noise_forgetting": (0.9, 0.999, False), "drift_gain": (0.005, 0.2, True)}
"""The AEKF's noise estimator, (20)-(21) or the variational-Bayes one (PAPER-NOTES 16), and the
two parameters of "vb" that set how fast it moves (rho, about 10-1000 samples of memory, and
eta); they are drawn for every trial (TPE models each parameter on its own) and used only with
"vb". Only the adaptive networks have them: the EKF's noise statistics are constant."""
GUARDED = True
"""Every tuned network's output is kept to what it knows (:class:`~emran.control.
GuardedEstimator`: within the range of the targets it learned, the prior while its gate
rejects the data): fixed, not searched, from the mechanism of PAPER-NOTES 21 (outside its data
an RBF network's output is its units' artefact; PAPER-NOTES 25)."""
PRIOR_SPACE = {"prior": Choice(ctl.PRIORS)}
"""The prior mean of the network's estimate (:data:`~emran.study.controllers.PRIORS`): zero,
as the paper, or the time-delay map n(k-1), so that the network starts as TDE-SMC and learns
what it adds (PAPER-NOTES 24). Only the NN-SMC and the EKF-EMRAN SMC choose it: the
TDE+NN-SMC's prior is the time-delay map by definition."""
SPACES = {
    **{name: {**NETWORK_SPACE, **FILTER_SPACE, **(ADAPTIVE_SPACE if adaptive else {}),
              **({} if name == TDE_NN_SMC else PRIOR_SPACE), **SLIDING_SPACE}
       for name, adaptive in NETWORKED.items()},
    SMC: SLIDING_SPACE, TDE_SMC: SLIDING_SPACE,
    BOUNDARY_LAYER_SMC: {"lambda_c_2": (1.0, 100.0, True), "lambda_c_3": (1.0, 100.0, True),
                           "layer_gain": (1.0, 1000.0, True)},
    PID: {"kp_2": (5.0, 2000.0, True), "kp_3": (5.0, 2000.0, True),
            "ki_2": (0.1, 1000.0, True), "ki_3": (0.1, 1000.0, True),
            "kd_2": (0.01, 50.0, True), "kd_3": (0.01, 50.0, True)},
    COMPUTED_TORQUE: {"kp_2": (1.0, 1e4, True), "kp_3": (1.0, 1e4, True),
                        "kd_2": (0.1, 200.0, True), "kd_3": (0.1, 200.0, True)},
}


NESTS = {NN_SMC: TDE_SMC, EKF_EMRAN_SMC: TDE_SMC, TDE_NN_SMC: TDE_SMC}
"""Which controller's space holds which as a special case (PAPER-NOTES 26): a networked
controller under the time-delay prior whose guarded network never beats that prior is TDE-SMC
(PAPER-NOTES 24, 25 (c)); the surface (Lambda, alpha, theta) has the same names in both spaces.
The nested controller is tuned first and its best trial, mapped by :func:`nested_params`, is the
first trial of the controller that nests it."""
HELD_AT_PRIOR = {"distance_threshold": 3.0, "threshold_factor": 100.0, "process_noise": 1e-6,
                 "measurement_noise0": 1e-2, "p0": 0.01, "overlap": 0.4,
                 "prune_threshold": 3e-3, "gate_probability": 0.99, "max_neurons": 5,
                 "linear_tail": False, "noise_estimator": "windowed",
                 "noise_forgetting": 0.99, "drift_gain": 0.05, "prior": "time_delay"}
"""The network part of a nested trial: the time-delay prior and the corner of the space where
the network departs least from it (the largest growth thresholds E3 and E1 = 4e-4 x 100, the
smallest process noise q and initial covariance p0, the largest sigma_v^2(0), the strictest
gate, the smallest cap, no linear tail); Table I's gamma and delta; the "vb" parameters, unused
with "windowed", at mid-range. The trial is TDE-SMC's exactly where the guard
(:data:`GUARDED`) holds the prior at every sample. It does not everywhere: with no neuron the
filter still learns the bias a0 of (1), and the guard's record rule passes that learned
constant where it beats the time-delay estimate in mean square (PAPER-NOTES 26)."""


def nested_params(name: str, inner: dict) -> dict:
    """The flat parameters of ``name``'s trial that holds the trial ``inner`` of the controller
    it nests (:data:`NESTS`): ``inner``'s shared entries (the surface) as they are, the rest
    from :data:`HELD_AT_PRIOR`; only the keys of ``name``'s space.

    >>> p = nested_params("TDE+NN-SMC", {"lambda_2": 0.9, "lambda_3": 0.8, "alpha": 0.7,
    ...                                  "theta_2": 0.2, "theta_3": 0.3})
    >>> p["lambda_2"], p["max_neurons"], "prior" in p
    (0.9, 5, False)
    """
    if name not in NESTS:
        raise ValueError(f"name: {name!r} nests no controller, expected one of {sorted(NESTS)}")
    space = SPACES[name]
    missing = set(SPACES[NESTS[name]]) - set(inner)
    if missing:
        raise ValueError(f"inner: missing {sorted(missing)} of {NESTS[name]}'s space")
    return {key: inner[key] if key in inner else HELD_AT_PRIOR[key] for key in space}


def settings_from(name: str, params: dict) -> dict:
    """A controller's settings (schema of :mod:`emran.study.settings`) from the flat
    parameters of a trial."""
    p = params
    out: dict = {}
    if name in NETWORKED or name in (SMC, TDE_SMC):
        out["sliding"] = {"lambda_": [p["lambda_2"], p["lambda_3"]], "alpha": p["alpha"],
                          "theta": [p["theta_2"], p["theta_3"]]}
    if name in NETWORKED:
        adaptive = NETWORKED[name]
        if "prior" in p:
            out["prior"] = p["prior"]
        out["guarded"] = GUARDED
        out["network"] = {
            "distance_threshold": p["distance_threshold"],
            "error_threshold": 4e-4 * p["threshold_factor"],
            "rms_threshold": 3e-4 * p["threshold_factor"],
            ("process_noise_floor" if adaptive else "process_noise0"): p["process_noise"],
            "measurement_noise0": p["measurement_noise0"], "p0": p["p0"],
            "overlap": p["overlap"], "prune_threshold": p["prune_threshold"],
            **{key: p[key] for key in FILTER_SPACE}}
        if adaptive:
            out["network"]["noise_estimator"] = p["noise_estimator"]
            if p["noise_estimator"] == "vb":
                out["network"].update(noise_forgetting=p["noise_forgetting"],
                                      drift_gain=p["drift_gain"])
    if name == BOUNDARY_LAYER_SMC:
        out = {"lambda_c": [p["lambda_c_2"], p["lambda_c_3"]], "layer_gain": p["layer_gain"]}
    if name == PID:
        out = {g: [p[f"{g}_2"], p[f"{g}_3"]] for g in ("kp", "ki", "kd")}
    if name == COMPUTED_TORQUE:
        out = {g: [p[f"{g}_2"], p[f"{g}_3"]] for g in ("kp", "kd")}
    return out


def suggest_space(trial, space: dict) -> dict:
    """The flat parameters of one trial in ``space`` ({key: (low, high, log) or
    :class:`Choice`}, as :data:`SPACES`' entries); ``emran conditions`` asks its own spaces."""
    return {key: trial.suggest_categorical(key, entry.options) if isinstance(entry, Choice)
            else trial.suggest_float(key, *entry[:2], log=entry[2])
            for key, entry in space.items()}
