"""The compiled closed loop for sweeps: plant, sensors and sliding mode law in one numba loop.

:func:`simulate` runs the arm sample by sample in Python, calling a compiled kernel for each
part (the controller's law, the nominal model, the plant's RK4, the sensors); most of a run's
time is the Python between them. :func:`simulate_compiled` runs the same kernels, in the same
order, inside one compiled loop, for the analytic plant and the sliding mode law without an
estimator (``SMC``) or with the time-delay estimate (``TDE-SMC``): the same arithmetic, so the
same samples (``tests/test_study_compiled.py`` checks every sample against :func:`simulate`).
The sensor noise is drawn beforehand from the plant's generator in the blocks the plant draws
it in, so the stream is the same.

The NN-SMC's learner (``emran.network._kernels``) is not fused: its state is managed by
:class:`~emran.EMRAN` in Python; those runs take :func:`simulate`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from emran.control import SlidingModeController, TimeDelayEstimator
from emran.control.kernels import (
    N_HIST,
    N_ROWS,
    ROW_CHI,
    ROW_N,
    ROW_N_HAT,
    ROW_U_OUT,
    surface_into,
    switching_into,
)
from emran.robots import AnalyticPlant
from emran.robots.analytic import integrate_into
from emran.robots.lumped import lumped_parameters
from emran.robots.nominal import drift_and_input_into
from emran.robots.plant import saturate_into
from emran.robots.sensors import NOISE_BLOCK, SensorModel, readings_into
from emran.sim import SimulationResult

__all__ = ["CompiledFallback", "compilations", "compiled_supported", "simulate_compiled"]


class CompiledFallback(RuntimeError):
    """The run reached a sample where the law falls back (a fault): the compiled loop does not
    implement the fallbacks, so the caller runs :func:`emran.sim.simulate` instead."""


def compilations() -> int:
    """How many signatures of the compiled loop this process compiled rather than loaded from
    numba's on-disk cache (the workers of a sweep should load them all)."""
    return int(sum(_loop.stats.cache_misses.values()))


def compiled_supported(plant_kind: str, controller) -> bool:
    """Whether :func:`simulate_compiled` runs ``controller`` on the plant ``plant_kind``."""
    return (plant_kind == "analytic" and type(controller) is SlidingModeController
            and (controller.estimator is None
                 or type(controller.estimator) is TimeDelayEstimator)
            and controller.n_joints == 2 and hasattr(controller.model, "theta"))


@njit(cache=True, error_model="numpy")
def _loop(n_steps, q_rows, qd_rows, dt, theta_free, theta_payload, payload_step, drop_step,
          gain, n_sub, amp, omega, phase, coulomb, smoothing, inductance, locked, plant_limit,
          noise_std,
          resolution, draws, offsets, theta_nominal, Lambda, alpha, g_norm, rho_s, gains,
          outside_paper, limit, delay_estimate, q_log, qd_log, qm_log, qdm_log, u_log,
          sigma_log, inside_log, n_log, n_hat_log):
    """The loop of :func:`emran.sim.simulate` over the kernels; returns the first sample at
    which the law would fall back (a fault, :data:`emran.control.smc.FAULTS`), n_steps if none.
    """
    x = np.zeros(6)
    x[0], x[1] = q_rows[0, 0], q_rows[0, 1]
    meas = np.empty((2, 2))
    readings_into(x[:2], x[2:4], noise_std, resolution, draws, 0, offsets, meas)
    history = np.zeros((N_HIST, 2))
    g_prev = np.zeros((2, 2))
    out = np.empty((N_ROWS, 2))
    f = np.empty(2)
    g = np.empty((2, 2))
    n_hat = np.zeros(2)
    applied = np.empty(2)
    started = False
    h = dt / n_sub
    for k in range(n_steps):
        qm = meas[0].copy()
        qdm = meas[1].copy()
        if not drift_and_input_into(theta_nominal, qm, qdm, f, g):
            return k
        code, sigma_norm = surface_into(qm, qdm, q_rows[k:k + 3], qd_rows[k:k + 3], f, g,
                                        history, g_prev, started, Lambda, alpha, dt, g_norm,
                                        out)
        if code:
            return k
        inside = sigma_norm <= rho_s
        if delay_estimate:
            # TimeDelayEstimator: n_hat(k) = the last n entries of chi(k), n(k-1)
            n_hat[0], n_hat[1] = out[ROW_CHI + 2, 0], out[ROW_CHI + 2, 1]
        switching_code = switching_into(qdm, f, g, n_hat, inside, sigma_norm, rho_s, gains,
                                        outside_paper, dt, limit, out, history, g_prev)
        started = True
        for j in range(2):
            q_log[k, j] = x[j]
            qd_log[k, j] = x[2 + j]
            qm_log[k, j] = qm[j]
            qdm_log[k, j] = qdm[j]
            u_log[k, j] = out[ROW_U_OUT, j]
            n_log[k, j] = out[ROW_N, j]
            n_hat_log[k, j] = out[ROW_N_HAT, j]
        sigma_log[k] = sigma_norm
        inside_log[k] = inside
        code, _ = switching_code
        if code:
            return k
        if not saturate_into(out[ROW_U_OUT], plant_limit, applied):
            return k
        # the amplifier scales the held command (its gain is out of the motor's theta)
        for j in range(2):
            applied[j] *= gain
        theta = theta_payload if payload_step <= k < drop_step else theta_free
        integrate_into(theta, x, applied, k * dt, h, n_sub, amp, omega, phase, coulomb,
                       smoothing, inductance, locked)
        readings_into(x[:2], x[2:4], noise_std, resolution, draws, k + 1, offsets, meas)
    return n_steps


def _sensor_arrays(uncertainty, seed, n_readings):
    """The sensors' noise std, resolution, the offsets of each channel in a draw row, and the
    draws of ``n_readings`` readings, from the generator a plant of ``seed`` uses."""
    sensors = SensorModel(uncertainty, np.random.default_rng(seed))
    position, velocity = sensors.position, sensors.velocity
    n = position.noise_std.shape[0]
    offsets = np.array([0 if position.noisy else -1,
                        n * position.noisy if velocity.noisy else -1])
    width = n * (position.noisy + velocity.noisy)
    blocks = [sensors.rng.standard_normal((NOISE_BLOCK, width))
              for _ in range(math.ceil(n_readings / NOISE_BLOCK))]
    return (np.array([position.noise_std, velocity.noise_std]),
            np.array([position.step, velocity.step]), np.concatenate(blocks), offsets)


def simulate_compiled(params, uncertainty, seed: int, controller, reference,
                      dt: float) -> SimulationResult:
    """The :func:`emran.sim.simulate` run of ``controller`` on ``AnalyticPlant(params,
    uncertainty, dt=dt, seed=seed)`` along the whole ``reference``, in one compiled loop
    (:func:`compiled_supported` says which controllers). The controller object is only read.
    """
    if not compiled_supported("analytic", controller):
        raise ValueError("controller: the compiled loop runs the sliding mode law without an "
                         "estimator or with the time-delay estimate only")
    if not np.isclose(dt, reference.dt):
        raise ValueError(f"reference: dt {reference.dt} differs from the plant's dt {dt}")
    plant = AnalyticPlant(params, uncertainty, dt=dt, seed=seed)
    unc = plant.uncertainty
    n_steps = reference.q.shape[0]
    # the sample indices of the plant's payload switch (SampledPlant.payload_on)
    payload_step, drop_step = n_steps + 1, n_steps + 1
    if unc.payload_mass > 0.0:
        payload_step = max(0, math.ceil(unc.payload_time / dt - 1e-9))
        if unc.payload_drop_time is not None:
            drop_step = math.ceil(unc.payload_drop_time / dt - 1e-9)
    # as AnalyticPlant: the amplifier's gain A scales the command and the disturbance at its
    # input; the motor's lumped parameters are those without it
    gain = plant.truth_params.amplifier_gain
    motor = plant.truth_params.replace(amplifier_gain=1.0)
    amp, omega, phase = unc.disturbance_arrays()
    noise_std, resolution, draws, offsets = _sensor_arrays(unc, seed, n_steps + 1)
    q_rows = np.concatenate((reference.q, reference.q_ahead))
    qd_rows = np.concatenate((reference.qd, reference.qd_ahead))
    logs = [np.full((n_steps, 2), np.nan) for _ in range(7)]
    sigma = np.full(n_steps, np.nan)
    inside = np.zeros(n_steps, dtype=np.bool_)
    done = _loop(n_steps, q_rows, qd_rows, float(dt), lumped_parameters(motor),
                 lumped_parameters(motor, unc.payload_mass), payload_step, drop_step,
                 float(gain), plant.substeps, gain * amp, omega, phase,
                 np.array(unc.coulomb_friction), plant.smoothing,
                 np.array(unc.armature_inductance), np.zeros(2),
                 float(plant.voltage_limit), noise_std, resolution, draws, offsets,
                 controller.model.theta, controller.Lambda, controller.alpha,
                 controller.g_norm, controller.rho_s, controller.theta,
                 controller.outside == "paper", controller.voltage_limit,
                 controller.estimator is not None, *logs[:5], sigma, inside, *logs[5:])
    if done < n_steps:
        raise CompiledFallback(f"the law falls back at sample {done}: simulate() runs it")
    q, qd, q_meas, qd_meas, u, n_meas, n_hat = logs
    return SimulationResult(
        time=reference.time.copy(), q=q, qd=qd, q_measured=q_meas, qd_measured=qd_meas,
        q_ref=reference.q.copy(), qd_ref=reference.qd.copy(), u=u, sigma_tilde=sigma,
        inside=inside, n=n_meas, n_hat=n_hat, n_neurons=np.full(n_steps, -1))
