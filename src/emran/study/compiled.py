"""The compiled closed loop for sweeps: plant, sensors, sliding mode law and learner in one
numba loop.

:func:`simulate` runs the arm sample by sample in Python, calling a compiled kernel for each
part (the controller's law, the nominal model, the plant's RK4, the sensors, the learner's
step); most of a run's time is the Python between them. :func:`simulate_compiled` runs the
same kernels, in the same order, inside one compiled loop, for the analytic plant and the
sliding mode law without an estimator (``SMC``), with the time-delay estimate (``TDE-SMC``),
with an EMRAN network (``NN-SMC``) or with the time-delay estimate plus a network that learns
its residual (``TDE+NN-SMC``): the same arithmetic, so the same samples
(``tests/study/test_study_compiled.py`` checks every sample against :func:`simulate`). The sensor
noise is drawn beforehand from the plant's generator in the blocks the plant draws it in, so
the stream is the same.

The network's state stays in the buffers of its :class:`~emran.EMRAN`, which the loop steps
through the C library's entry points (:meth:`~emran.EMRAN.kernel_handle`, the contract of
:mod:`emran.network.kernels`: the same C as ``learn_one`` and as the exported controller's):
the loop learns in them in place, and returns to Python only when a step fills the network's
capacity (:meth:`~emran.EMRAN.make_room`, then the loop resumes from the next sample), so the
network after the run is the one :func:`simulate` leaves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from emran.control import (
    GUARD_WINDOW,
    DelayResidualEstimator,
    GuardedEstimator,
    SlidingModeController,
    TimeDelayEstimator,
    law,
)
from emran.control.law import HIST_ROWS, LAW_ROWS, ROW_CHI, ROW_N, ROW_N_HAT, ROW_U_OUT
from emran.network import EMRAN, kernels
from emran.network.kernels import CAPACITY, N_NEURONS
from emran.robots import AnalyticPlant
from emran.robots.analytic import integrate_into, stribeck_table
from emran.robots.lumped import lumped_parameters
from emran.robots.nominal import drift_and_input_into
from emran.robots.plant import saturate_into
from emran.robots.sensors import NOISE_BLOCK, SensorModel, readings_into
from emran.sim import SimulationResult, network_of

__all__ = ["CompiledFallback", "compilations", "compiled_supported", "simulate_compiled"]

# how the loop estimates n_hat(k): none, n(k-1), h(chi(k)), n(k-1) + h(chi(k))
NO_ESTIMATE, DELAY, NETWORK, DELAY_NETWORK = 0, 1, 2, 3
# why the loop returned: the run is done, the law falls back, the network needs room
DONE, FALLBACK, FULL = 0, 1, 2


class CompiledFallback(RuntimeError):
    """The run reached a sample where the law or the learner falls back (a fault): the compiled
    loop does not implement the fallbacks, so the caller runs :func:`emran.sim.simulate`
    instead (with a fresh controller: the loop has changed this one's network)."""


def compilations() -> int:
    """How many signatures of the compiled loop this process compiled rather than loaded from
    numba's on-disk cache (the workers of a sweep should load them all)."""
    return int(sum(_loop.stats.cache_misses.values()))


def _compiled_network(estimator) -> bool:
    """Whether ``estimator`` is a 6-input, 2-output EMRAN on the C backend, whose step the
    loop calls (one on the numpy reference runs in :func:`simulate`)."""
    return (type(estimator) is EMRAN and estimator.backend == "c"
            and estimator.n_inputs == 6 and estimator.n_outputs == 2)


def _unguarded(estimator):
    """(the estimator inside a :class:`~emran.control.GuardedEstimator`, the guard's state
    array), or (``estimator``, None) when it is not one."""
    if type(estimator) is GuardedEstimator and estimator.n_outputs == 2:
        return estimator.estimator, estimator.state
    return estimator, None


def _estimator_kind(estimator) -> int | None:
    """The loop's estimator code of ``estimator`` (None: the loop does not run it)."""
    if estimator is None:
        return NO_ESTIMATE
    if type(estimator) is TimeDelayEstimator:
        return DELAY
    if _compiled_network(_unguarded(estimator)[0]):
        return NETWORK
    if (type(estimator) is DelayResidualEstimator
            and _compiled_network(_unguarded(estimator.estimator)[0])):
        return DELAY_NETWORK
    return None


def _guard_state(estimator):
    """The state array of the estimator's :class:`~emran.control.GuardedEstimator` (shared:
    the loop updates it in place), or None without one."""
    if type(estimator) is DelayResidualEstimator:
        estimator = estimator.estimator
    return _unguarded(estimator)[1]


def compiled_supported(plant_kind: str, controller) -> bool:
    """Whether :func:`simulate_compiled` runs ``controller`` on the plant ``plant_kind`` (the
    loop calls the C library's step, so never without it: :mod:`emran.network.kernels`)."""
    return (kernels.learn is not None and law.surface_c is not None and plant_kind == "analytic"
            and type(controller) is SlidingModeController and controller.n_joints == 2
            and hasattr(controller.model, "theta")
            and _estimator_kind(controller.estimator) is not None)


@njit(cache=True, error_model="numpy")
def _estimate(kind, chi, chi_prev, has_pair, n_meas, c_learn, c_predict, handle, ist, target,
              learned, n_hat, guarded, guard):
    """SlidingModeController._estimate in the loop: learn (chi(k-1), n(k-1)) of (33) if
    there is a pair, then n_hat(k) into ``n_hat``; False where the controller would fall back
    (the learner refused the pair or the estimate is not finite). With ``guarded``, the
    GuardedEstimator's rules on its state ``guard`` = [m_1, m_2, gated, mean square error of
    h, of 0]: the output clipped to +-m (m widened by each target learned), 0 after a gated
    pair or while h's running mean square error is not below 0's."""
    if kind == DELAY:
        # TimeDelayEstimator: n_hat(k) = the last n entries of chi(k), n(k-1)
        n_hat[0], n_hat[1] = chi[4], chi[5]
        return True
    if kind == NO_ESTIMATE:
        return True
    for j in range(2):
        # DelayResidualEstimator learns y - n(k-2), the residual of chi(k-1)'s delayed term
        target[j] = n_meas[j] - (chi_prev[4 + j] if kind == DELAY_NETWORK else 0.0)
    if has_pair:
        code = c_learn(handle.ctypes.data, ist.ctypes.data, chi_prev.ctypes.data,
                     target.ctypes.data, learned.ctypes.data)
        if code < 0:
            return False
        if guarded:
            gated = (code & 2) != 0  # the LearnStep's gated bit
            guard[2] = 1.0 if gated else 0.0
            if not gated:
                for j in range(2):
                    guard[j] = max(guard[j], abs(target[j]))
            e2, y2 = 0.0, 0.0
            for j in range(2):  # learned[1] is the pair's error before the update
                e2 += learned[1, j] * learned[1, j]
                y2 += target[j] * target[j]
            guard[3] += (1.0 / GUARD_WINDOW) * (e2 - guard[3])
            guard[4] += (1.0 / GUARD_WINDOW) * (y2 - guard[4])
    if not c_predict(handle.ctypes.data, ist.ctypes.data, chi.ctypes.data, n_hat.ctypes.data):
        return False
    if guarded:
        for j in range(2):
            if not math.isfinite(n_hat[j]):
                return False  # the guard's check of h(chi) (a ValueError in simulate())
        trusted = guard[2] == 0.0 and guard[3] < guard[4]
        for j in range(2):
            n_hat[j] = min(max(n_hat[j], -guard[j]), guard[j]) if trusted else 0.0
    if kind == DELAY_NETWORK:
        for j in range(2):
            if not math.isfinite(n_hat[j]):
                return False  # the wrapper's check of h(chi) (a ValueError in simulate())
            n_hat[j] = chi[4 + j] + n_hat[j]
    return True


@njit(cache=True, error_model="numpy")
def _loop(k0, n_steps, q_rows, qd_rows, dt, theta_free, theta_payload, payload_step, drop_step,
          gain, n_sub, amp, omega, phase, coulomb, stribeck, smoothing, inductance, locked,
          plant_limit,
          noise_std, resolution, draws, offsets, theta_nominal, Lambda, alpha, g_norm, rho_s,
          gains, outside_paper, limit, kind, guarded, guard, c_surface, c_switching, c_learn,
          c_predict, handle, ist, can_grow, x, meas, history, g_prev, chi, flags, q_log, qd_log,
          qm_log, qdm_log, u_log, sigma_log, inside_log, n_log, n_hat_log, neurons_log):
    """The loop of :func:`emran.sim.simulate` over the kernels from sample ``k0``, carrying
    its state in ``x`` (the plant's), ``meas`` (the readings of sample k0), ``history``,
    ``g_prev``, ``chi`` (chi(k-1)) and ``flags`` (started, a pair to learn). Returns (k, why):
    (n_steps, DONE); (k, FALLBACK) at the first sample k where the law or the learner would
    fall back (a fault, :data:`emran.control.smc.FAULTS`); (k + 1, FULL) after a sample k
    whose step filled the network (the caller makes room and resumes at k + 1).
    """
    out = np.empty((LAW_ROWS, 2))
    scratch = np.empty(2 * 2 + 3 * 2)  # the law's (emran.h's EMRAN_LAW_SCRATCH(2))
    norm = np.empty(1)
    saturated = np.empty(1, dtype=np.int64)
    f = np.empty(2)
    g = np.empty((2, 2))
    n_hat = np.zeros(2)
    chi_now = np.empty(6)
    target = np.empty(2)
    learned = np.empty((2, 2))
    applied = np.empty(2)
    h = dt / n_sub
    for k in range(k0, n_steps):
        # the readings of sample k (views: meas is rewritten only after the step's last use)
        qm, qdm = meas[0], meas[1]
        if not drift_and_input_into(theta_nominal, qm, qdm, f, g):
            return k, FALLBACK
        # the C law through its pointers (emran.control.law): q_rows[k:k + 3] is contiguous
        if c_surface(2, qm.ctypes.data, qdm.ctypes.data, q_rows[k:k + 3].ctypes.data,
                     f.ctypes.data, g.ctypes.data, history.ctypes.data, g_prev.ctypes.data,
                     flags[0], Lambda.ctypes.data, alpha, dt, g_norm, out.ctypes.data,
                     norm.ctypes.data, scratch.ctypes.data) != 0:
            return k, FALLBACK
        sigma_norm = norm[0]
        inside = sigma_norm <= rho_s
        for i in range(3):  # chi(k) of (33): the rows q_s(k), u_n(k-1), n(k-1)
            chi_now[2 * i], chi_now[2 * i + 1] = out[ROW_CHI + i, 0], out[ROW_CHI + i, 1]
        learns = kind >= NETWORK and flags[1] == 1
        if not _estimate(kind, chi_now, chi, learns, out[ROW_N], c_learn, c_predict, handle,
                         ist, target, learned, n_hat, guarded, guard):
            return k, FALLBACK
        if c_switching(2, qdm.ctypes.data, f.ctypes.data, g.ctypes.data, n_hat.ctypes.data,
                       1 if inside else 0, sigma_norm, rho_s, gains.ctypes.data,
                       1 if outside_paper else 0, dt,
                       limit.ctypes.data, out.ctypes.data, history.ctypes.data,
                       g_prev.ctypes.data, saturated.ctypes.data, scratch.ctypes.data) != 0:
            return k, FALLBACK
        flags[0], flags[1] = 1, 1
        chi[:] = chi_now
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
        if kind >= NETWORK:
            neurons_log[k] = ist[N_NEURONS]
        if not saturate_into(out[ROW_U_OUT], plant_limit, applied):
            return k, FALLBACK
        # the amplifier scales the held command (its gain is out of the motor's theta)
        for j in range(2):
            applied[j] *= gain
        theta = theta_payload if payload_step <= k < drop_step else theta_free
        integrate_into(theta, x, applied, k * dt, h, n_sub, amp, omega, phase, coulomb,
                       stribeck, smoothing, inductance, locked)
        readings_into(x[:2], x[2:4], noise_std, resolution, draws, k + 1, offsets, meas)
        if learns and can_grow and ist[N_NEURONS] == ist[CAPACITY]:
            return k + 1, FULL
    return n_steps, DONE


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
    (:func:`compiled_supported` says which controllers). The controller's law is only read;
    its network, if any, learns as in :func:`simulate` (and is left in the state a
    :func:`simulate` run leaves it in). Raises :class:`CompiledFallback` at a fault, having
    changed the network: rerun with a fresh controller.
    """
    if not compiled_supported("analytic", controller):
        raise ValueError("controller: the compiled loop runs the sliding mode law without an "
                         "estimator, with the time-delay estimate or with an EMRAN network "
                         "(C backend, alone or learning the time-delay residual)")
    if not np.isclose(dt, reference.dt):
        raise ValueError(f"reference: dt {reference.dt} differs from the plant's dt {dt}")
    plant = AnalyticPlant(params, uncertainty, dt=dt, seed=seed)
    unc = plant.uncertainty
    if unc.actuator_delay:
        # the loop applies each command at once; simulate() runs the delayed plant
        raise CompiledFallback("an actuator delay: simulate() runs the delayed plant")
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
    neurons = np.full(n_steps, -1, dtype=np.int64)
    # the loop's carried state: as after plant.reset() and controller.reset()
    x = np.zeros(6)
    x[0], x[1] = reference.q[0, 0], reference.q[0, 1]
    meas = np.empty((2, 2))
    readings_into(x[:2], x[2:4], noise_std, resolution, draws, 0, offsets, meas)
    history, g_prev = np.zeros((HIST_ROWS, 2)), np.zeros((2, 2))
    chi, flags = np.zeros(6), np.zeros(2, dtype=np.int64)
    network = network_of(controller)
    fixed = (n_steps, q_rows, qd_rows, float(dt), lumped_parameters(motor),
             lumped_parameters(motor, unc.payload_mass), payload_step, drop_step,
             float(gain), plant.substeps, gain * amp, omega, phase,
             np.array(unc.coulomb_friction), stribeck_table(unc), plant.smoothing,
             np.array(unc.armature_inductance), np.zeros(2), float(plant.voltage_limit),
             noise_std, resolution, draws, offsets, controller.model.theta, controller.Lambda,
             controller.alpha, controller.g_norm, controller.rho_s, controller.theta,
             controller.outside == "paper", controller.voltage_limit,
             _estimator_kind(controller.estimator))
    guard = _guard_state(controller.estimator)
    guarded = guard is not None
    guard = guard if guarded else np.zeros(5)
    def resume(k):
        if network is None:
            handle, ist = np.zeros(1), np.zeros(max(N_NEURONS, CAPACITY) + 1, dtype=np.int64)
        else:
            handle, ist = network.kernel_handle()
        # asked at every resume: after the last make_room the buffers hold the whole capacity
        can_grow = network is not None and network.buffers_can_grow
        # the C entry points are arguments, not globals: numba caches the loop then, and
        # calls them through the pointers it is given
        return _loop(k, *fixed, guarded, guard, law.surface_c, law.switching_c, kernels.learn,
                     kernels.predict, handle, ist, can_grow, x, meas, history, g_prev, chi,
                     flags, *logs[:5], sigma, inside, *logs[5:], neurons)

    k, why = resume(0)
    while why == FULL:  # the step before k filled the network: learn_one's reallocation
        network.make_room()
        k, why = resume(k)
    if why == FALLBACK:
        raise CompiledFallback(f"the law falls back at sample {k}: simulate() runs it")
    q, qd, q_meas, qd_meas, u, n_meas, n_hat = logs
    return SimulationResult(
        time=reference.time.copy(), q=q, qd=qd, q_measured=q_meas, qd_measured=qd_meas,
        q_ref=reference.q.copy(), qd_ref=reference.qd.copy(), u=u, sigma_tilde=sigma,
        inside=inside, n=n_meas, n_hat=n_hat, n_neurons=neurons)
