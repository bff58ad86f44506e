"""The noise models, the ``noise`` slot: R and q held (the EKF), estimated by the paper's
AEKF windows (20)-(21), or by the "vb" estimator (PAPER-NOTES 16); each owns its reference
step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from emran.network import kalman as kf
from emran.network._state import N_Q, N_R
from emran.network.parts.settings import Part


@dataclass(frozen=True)
class WindowedNoise(Part):
    """The paper's AEKF: R (21) and q (20) as sliding means of one-stage estimates over
    l_v = ``measurement_window`` and l_eta = ``process_window`` samples (PAPER-NOTES 4, 5),
    each one-stage estimate kept above its floor."""

    measurement_noise0: float = 1e-3
    process_noise0: float = 8e-3
    measurement_window: int = 50
    process_window: int = 50
    measurement_floor: float = 1e-8
    process_floor: float = 0.0
    slot: ClassVar[str] = "noise"
    kind: ClassVar[str] = "windowed"
    SETTING: ClassVar[dict[str, str]] = {
        "measurement_noise0": "measurement_noise0", "process_noise0": "process_noise0",
        "measurement_window": "measurement_noise_window",
        "process_window": "process_noise_window",
        "measurement_floor": "measurement_noise_floor", "process_floor": "process_noise_floor"}
    MODE: ClassVar[dict[str, object]] = {"adaptive": True, "noise_estimator": "windowed"}
    STATE: ClassVar[tuple[str, ...]] = ("measurement_noise_window", "process_noise_window")

    # the numpy reference of this part's step; ``state`` is the learner's named views
    # (``_state.views``), ``counters`` its int buffer
    def held(self, state):
        """The diagonal of R held now: the windows' means (21)."""
        return kf.window_mean(state["r_ring"])

    def held_process(self, state):
        """The q held now: the process-noise window's mean (20)."""
        return float(kf.window_mean(state["q_ring"]))

    def estimate(self, state, counters, e, H, P_prior, P_post, q, q_bounds):
        """This step's R: the one-stage estimates pushed into the windows, R their mean (21),
        and q of the next step (20) (PAPER-NOTES 5, steps 1 and 2)."""
        r_hat = kf.measurement_noise_one_stage(e, H, P_prior, self.measurement_floor)
        counters[N_R] = kf.push(state["r_ring"], counters[N_R], r_hat)  # (21)
        R = kf.window_mean(state["r_ring"])
        q_hat = kf.process_noise_one_stage(e, H, P_post, R, self.process_floor)
        counters[N_Q] = kf.push(state["q_ring"], counters[N_Q], q_hat)  # (20)
        return R


@dataclass(frozen=True)
class FixedNoise(Part):
    """The EKF: R = sigma_v^2(0) I and q = sigma_eta^2(0) held (no estimator).

    The windows of (20)-(21) still hold them, ``measurement_window`` copies of R and
    ``process_window`` of q, and R is their mean, as in the AEKF; the window lengths change
    only the last bits of that mean."""

    measurement_noise: float = WindowedNoise.measurement_noise0
    process_noise: float = WindowedNoise.process_noise0
    measurement_window: int = WindowedNoise.measurement_window
    process_window: int = WindowedNoise.process_window
    slot: ClassVar[str] = "noise"
    kind: ClassVar[str] = "fixed"
    SETTING: ClassVar[dict[str, str]] = {
        "measurement_noise": "measurement_noise0", "process_noise": "process_noise0",
        "measurement_window": "measurement_noise_window",
        "process_window": "process_noise_window"}
    MODE: ClassVar[dict[str, object]] = {"adaptive": False}
    STATE: ClassVar[tuple[str, ...]] = ("measurement_noise_window", "process_noise_window")

    held = WindowedNoise.held
    held_process = WindowedNoise.held_process

    def estimate(self, state, counters, e, H, P_prior, P_post, q, q_bounds):
        """This step's R: the one held (the windows are never written)."""
        return kf.window_mean(state["r_ring"])


@dataclass(frozen=True)
class VariationalNoise(Part):
    """The "vb" estimator (docs/adaptive-filter.md, PAPER-NOTES 16): R by the
    variational-Bayes adaptive filter with forgetting rho, q from a whiteness test on the
    innovations (gain eta, smoothing lambda), kept in [max(floor, 1e-12 p0), p0] and, with a
    ``ratio`` kappa^2, below kappa^2 mean(R) (PAPER-NOTES 23)."""

    measurement_noise0: float = WindowedNoise.measurement_noise0
    process_noise0: float = WindowedNoise.process_noise0
    forgetting: float = 0.99
    drift_gain: float = 0.05
    drift_smoothing: float = 0.02
    ratio: float | None = None
    measurement_floor: float = WindowedNoise.measurement_floor
    process_floor: float = WindowedNoise.process_floor
    slot: ClassVar[str] = "noise"
    kind: ClassVar[str] = "vb"
    SETTING: ClassVar[dict[str, str]] = {
        "measurement_noise0": "measurement_noise0", "process_noise0": "process_noise0",
        "forgetting": "noise_forgetting", "drift_gain": "drift_gain",
        "drift_smoothing": "drift_smoothing", "ratio": "process_noise_ratio",
        "measurement_floor": "measurement_noise_floor", "process_floor": "process_noise_floor"}
    MODE: ClassVar[dict[str, object]] = {"adaptive": True, "noise_estimator": "vb"}
    STATE: ClassVar[tuple[str, ...]] = ("vb_state",)

    def held(self, state):
        """The diagonal of R held now: beta / alpha of the inverse-gamma statistics."""
        vb, n = state["vb"], state["bias"].shape[0]
        return np.maximum(vb[1 : 1 + n] / vb[0], self.measurement_floor)

    def held_process(self, state):
        """The q held now, the drift test's."""
        return float(state["vb"][-1])

    def estimate(self, state, counters, e, H, P_prior, P_post, q, q_bounds):
        """This step's R by the variational-Bayes filter, and the next step's q by the
        whiteness test on the innovation whitened by S = R + H^T P- H, kept in ``q_bounds``
        and, with a ``ratio``, below ratio mean(R) (docs/adaptive-filter.md, PAPER-NOTES 16,
        23). The state is [alpha, beta (n), u (n), c0, c1, q]."""
        vb, n = state["vb"], state["bias"].shape[0]
        A = H.T @ P_prior @ H
        alpha, beta, R = kf.vb_measurement_noise(e, A, vb[0], vb[1 : 1 + n], self.forgetting,
                                                 self.measurement_floor)
        if not np.isfinite(R).all():  # an overflowed estimate: refused before S
            return R
        q_min, q_max = q_bounds
        ceiling = q_max if self.ratio is None else min(q_max, self.ratio * float(np.sum(R)) / n)
        u = kf.whitened_innovation(e, np.diag(R) + A)
        c0, c1, q_next = kf.drift_test(u, vb[1 + n : 1 + 2 * n], vb[1 + 2 * n], vb[2 + 2 * n],
                                       q, self.drift_gain, self.drift_smoothing, q_min, ceiling)
        vb[0], vb[1 : 1 + n], vb[1 + n : 1 + 2 * n] = alpha, beta, u
        vb[1 + 2 * n], vb[2 + 2 * n], vb[3 + 2 * n] = c0, c1, q_next
        return R
