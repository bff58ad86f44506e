"""The closed loop: reference -> sensors -> estimator -> controller -> plant.

One sample k of :func:`simulate` (the paper's sampling period T, 10 ms on the ERICC arm):

1. the sensors give q_s(k), qdot_s(k) (what the plant's ``step`` returned last);
2. the controller maps them and the reference at k, k+1, k+2 to a voltage u(k) (its estimator, if
   any, learns (chi(k-1), n(k-1)) and predicts n_hat(k) inside that call, PAPER-NOTES 6);
3. the plant holds u(k) over the sample and returns the next measurement.

Plants and controllers are plain objects with explicit parameters (python-control's habit); this
module knows them only through these protocols:

- plant: ``reset(q, qd) -> Measurement``, ``step(u) -> Measurement``, ``state -> (q, qd)`` (the
  truth, for metrics only), ``dt``;
- controller: ``reset()``, ``step(q, qd, q_ref, qd_ref) -> u`` with (3, n) reference windows, and
  optionally ``last`` (per-step diagnostics) and ``estimator``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emran.files import written_whole
from emran.metrics import estimation_residuals

__all__ = ["SimulationResult", "network_of", "simulate"]


@dataclass(frozen=True)
class SimulationResult:
    """What one closed-loop run recorded, sample by sample (N samples, n joints).

    Attributes
    ----------
    time : (N,) s.
    q, qd : (N, n) the true joint positions (rad) and velocities (rad/s), for metrics.
    q_measured, qd_measured : (N, n) what the sensors gave the controller.
    q_ref, qd_ref : (N, n) the reference q_d(k) and its velocity.
    u : (N, n) the voltages the controller commanded (saturated at its limit).
    sigma_tilde : (N,) ||sigma~(k)|| of (32), NaN for controllers without a sliding surface.
    inside : (N,) bool, ||sigma~(k)|| <= rho_s (the network's sector), False where not defined.
    n : (N, n) the measured uncertainty n(k-1) of (25) available at k, NaN where not defined.
    n_hat : (N, n) the estimate n_hat(k), NaN where not defined.
    n_neurons : (N,) hidden neurons of the estimator after step k, -1 without a network.
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_measured: np.ndarray
    qd_measured: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    u: np.ndarray
    sigma_tilde: np.ndarray
    inside: np.ndarray
    n: np.ndarray
    n_hat: np.ndarray
    n_neurons: np.ndarray

    @property
    def dt(self) -> float:
        return float(self.time[1] - self.time[0]) if len(self.time) > 1 else float("nan")

    @property
    def tracking_error(self) -> np.ndarray:
        """(N, n) true position minus reference, pi(k) of (27), in rad."""
        return self.q - self.q_ref

    @property
    def residuals(self) -> np.ndarray:
        """(N - 1, n) the estimator's residuals e(k) = n(k) - n_hat(k), aligned as
        :func:`emran.metrics.estimation_residuals` explains (a sliding mode controller's run only).
        """
        return estimation_residuals(self.n, self.n_hat)

    def columns(self) -> dict[str, np.ndarray]:
        """Every recorded series as named 1-D columns (joints numbered from 2, as in the paper)."""
        cols: dict[str, np.ndarray] = {"time": self.time}
        for name in ("q", "qd", "q_measured", "qd_measured", "q_ref", "qd_ref", "u", "n", "n_hat"):
            values = getattr(self, name)
            for j in range(values.shape[1]):
                cols[f"{name}_{j + 2}"] = values[:, j]
        cols["sigma_tilde"] = self.sigma_tilde
        cols["inside"] = self.inside.astype(np.int8)
        cols["n_neurons"] = self.n_neurons
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write every series to ``path`` whole (one row per sample, a header row of column
        names)."""
        path = Path(path)
        cols = self.columns()
        with written_whole(path, newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(cols)
            writer.writerows(zip(*(c.tolist() for c in cols.values()), strict=True))
        return path

    def plot(self, axes=None):
        """Tracking errors (deg), voltages and ||sigma~|| against time; returns the figure."""
        import matplotlib.pyplot as plt

        if axes is None:
            fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
        else:
            fig = axes[0].figure
        n_joints = self.q.shape[1]
        for j in range(n_joints):
            axes[0].plot(self.time, np.degrees(self.tracking_error[:, j]), label=f"joint {j + 2}")
            axes[1].plot(self.time, self.u[:, j], label=f"joint {j + 2}")
        axes[0].set_ylabel("tracking error [deg]")
        axes[1].set_ylabel("voltage [V]")
        axes[2].plot(self.time, self.sigma_tilde)
        axes[2].set_ylabel(r"$\|\tilde\sigma\|$")
        axes[2].set_xlabel("time [s]")
        for ax in axes[:2]:
            ax.legend(loc="upper right")
        return fig


def network_of(controller):
    """The innermost estimator that counts neurons (an EMRAN behind adapters), or None."""
    estimator = getattr(controller, "estimator", None)
    while estimator is not None and not hasattr(estimator, "n_neurons"):
        estimator = getattr(estimator, "estimator", None)
    return estimator


REFERENCE_FIELDS = ("q", "qd", "q_ahead", "qd_ahead", "time", "dt")


def _checked_run(plant, controller, reference, duration, reset_controller) -> int:
    """The number of samples to run, after checking every argument of :func:`simulate`:
    TypeError for an object of the wrong kind, ValueError for a wrong value, each naming the
    argument, so that a bad reference is found before the first sample, not when it is reached.
    """
    for name in ("reset", "step", "state", "dt"):
        if not hasattr(plant, name):
            raise TypeError(f"plant must have reset(), step(u), state and dt; "
                            f"{type(plant).__name__} has no {name}")
    if not callable(getattr(controller, "step", None)):
        raise TypeError(f"controller must have step(q, qd, q_ref, qd_ref); "
                        f"got {type(controller).__name__}")
    if reset_controller and not callable(getattr(controller, "reset", None)):
        raise TypeError("controller must have reset() when reset_controller is True")
    if not isinstance(reset_controller, bool | np.bool_):
        raise TypeError(f"reset_controller must be True or False, got {reset_controller!r}")
    missing = [name for name in REFERENCE_FIELDS if not hasattr(reference, name)]
    if missing:
        raise TypeError(f"reference must be an emran.trajectory.Reference (q, qd, q_ahead, "
                        f"qd_ahead, time, dt); {type(reference).__name__} has no {missing[0]}")
    q, qd = np.asarray(reference.q), np.asarray(reference.qd)
    if q.ndim != 2 or q.shape[0] < 1 or qd.shape != q.shape:
        raise ValueError(f"reference: q and qd must have one common shape (N, n), got "
                         f"{q.shape} and {qd.shape}")
    n_plant = getattr(plant, "n_joints", q.shape[1])
    if q.shape[1] != n_plant:
        raise ValueError(f"reference: it has {q.shape[1]} joints, the plant has {n_plant}")
    for name in REFERENCE_FIELDS[:4]:
        values = np.asarray(getattr(reference, name), dtype=float)
        if not np.isfinite(values).all():
            first = np.argwhere(~np.isfinite(values))[0]
            raise ValueError(f"reference: {name} is not finite at sample {int(first[0])}")
    if not np.isclose(plant.dt, reference.dt):
        raise ValueError(f"reference: dt {reference.dt} differs from the plant's dt {plant.dt}")
    n_total = q.shape[0]
    if duration is None:
        return n_total
    if isinstance(duration, bool) or not isinstance(duration, int | float | np.integer
                                                    | np.floating):
        raise TypeError(f"duration must be a number of seconds or None, got {duration!r}")
    if not (np.isfinite(duration) and 0 < round(duration / reference.dt) <= n_total):
        raise ValueError(
            f"duration: expected 0 < duration <= {n_total * reference.dt} s, got {duration}")
    return int(round(duration / reference.dt))


def simulate(plant, controller, reference, duration: float | None = None,
             reset_controller: bool = True) -> SimulationResult:
    """Run the closed loop over ``reference`` and record it.

    Parameters
    ----------
    plant : the arm (``reset``, ``step``, ``state``, ``dt``).
    controller : ``step(q, qd, q_ref, qd_ref) -> u``.
    reference : an :class:`emran.trajectory.Reference` (``q``, ``qd``, ``q_ahead``, ``qd_ahead``,
        ``time``, ``dt``); the controller sees the rows k, k+1, k+2 of ``Reference.window(k)``.
    duration : seconds to run; default the whole reference.
    reset_controller : call ``controller.reset()`` first. Pass False to keep what a controller's
        estimator has learned *and* its memory of the previous sample; an estimator keeps what it
        learned through a reset anyway.

    Returns
    -------
    SimulationResult
        The recorded run; the arm starts at rest on the reference's first sample.

    Every argument is checked before anything runs (:func:`_checked_run`).
    """
    n_steps = _checked_run(plant, controller, reference, duration, reset_controller)
    n_joints = reference.q.shape[1]

    def series(fill=np.nan):
        return np.full((n_steps, n_joints), fill)

    q, qd, q_meas, qd_meas, u_log = series(), series(), series(), series(), series()
    n_log, n_hat_log = series(), series()
    sigma_log = np.full(n_steps, np.nan)
    inside_log = np.zeros(n_steps, dtype=bool)
    neurons_log = np.full(n_steps, -1, dtype=np.int64)

    if reset_controller:
        controller.reset()
    network = network_of(controller)
    # the windows (3, n) of reference.window(k) as views: rows k .. k+2 of the reference and the
    # two samples past its end
    q_rows = np.concatenate((reference.q, reference.q_ahead))
    qd_rows = np.concatenate((reference.qd, reference.qd_ahead))
    q_rows.setflags(write=False)
    qd_rows.setflags(write=False)
    control, advance = controller.step, plant.step
    meas = plant.reset(reference.q[0], np.zeros(n_joints))
    for k in range(n_steps):
        u = control(meas.q, meas.qd, q_rows[k : k + 3], qd_rows[k : k + 3])
        q[k], qd[k] = plant.state
        q_meas[k], qd_meas[k], u_log[k] = meas.q, meas.qd, u
        last = getattr(controller, "last", None)
        if last is not None and hasattr(last, "sigma_tilde_norm"):
            sigma_log[k] = last.sigma_tilde_norm
            inside_log[k] = last.inside
            n_log[k], n_hat_log[k] = last.n, last.n_hat
        if network is not None:
            neurons_log[k] = network.n_neurons
        meas = advance(u)

    return SimulationResult(
        time=reference.time[:n_steps].copy(), q=q, qd=qd, q_measured=q_meas, qd_measured=qd_meas,
        q_ref=reference.q[:n_steps].copy(), qd_ref=reference.qd[:n_steps].copy(), u=u_log,
        sigma_tilde=sigma_log, inside=inside_log, n=n_log, n_hat=n_hat_log, n_neurons=neurons_log)
