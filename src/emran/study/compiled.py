"""The compiled closed loop for sweeps: plant, sensors and the deployed controller in one numba
loop.

:func:`simulate` runs the arm sample by sample in Python, calling a compiled kernel for each
part (the controller's law, the nominal model, the plant's RK4, the sensors, the learner's
step); most of a run's time is the Python between them. :func:`simulate_compiled` runs the
plant's and the sensors' kernels inside one compiled loop, and as the controller the C one an
exported controller runs (``emran_smc_step``, :class:`~emran.control.deployed.DeployedController`:
the law, the time-delay estimate, the network and its guard), for the analytic plant and the
sliding mode law without an estimator (``SMC``), with the time-delay estimate (``TDE-SMC``),
with an EMRAN network (``NN-SMC``) or with the time-delay estimate plus a network that learns
its residual (``TDE+NN-SMC``). The same arithmetic as :func:`simulate`'s, so the same samples
(``tests/study/test_study_compiled.py`` checks every sample against :func:`simulate`, whose
estimators and guard are the Python ones: the C's are checked against them there). The sensor
noise is drawn beforehand from the plant's generator in the blocks the plant draws it in, so
the stream is the same.

The network's state stays in the buffers of its :class:`~emran.EMRAN`, which the C controller
steps (:meth:`~emran.EMRAN.kernel_handle`, the contract of :mod:`emran.network.kernels`): it
learns in them in place, and the loop returns to Python only when a step fills the network's
capacity (:meth:`~emran.EMRAN.make_room`, then the loop resumes from the next sample), so the
network after the run is the one :func:`simulate` leaves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from emran.control import SlidingModeController
from emran.control.deployed import DeployedController, c_estimator, step_c
from emran.network import EMRAN
from emran.network.kernels import CAPACITY, N_NEURONS
from emran.robots import AnalyticPlant
from emran.robots.analytic import integrate_into, stribeck_table
from emran.robots.lumped import lumped_parameters
from emran.robots.nominal import drift_and_input_into
from emran.robots.plant import saturate_into
from emran.robots.sensors import NOISE_BLOCK, SensorModel, readings_into
from emran.sim import SimulationResult

__all__ = ["CompiledFallback", "compilations", "compiled_supported", "simulate_compiled"]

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


def compiled_supported(plant_kind: str, controller) -> bool:
    """Whether :func:`simulate_compiled` runs ``controller`` on the plant ``plant_kind``: the
    analytic 2-link plant, and a sliding mode controller the C library runs
    (:func:`~emran.control.deployed.c_estimator`) whose network, if any, steps on the C (never
    without the extension)."""
    if not (step_c is not None and plant_kind == "analytic"
            and type(controller) is SlidingModeController and controller.n_joints == 2
            and hasattr(controller.model, "theta")):
        return False
    try:
        _, _, network = c_estimator(controller, fresh_guard=False)
    except ValueError:
        return False
    return network is None or (type(network) is EMRAN and network.backend == "c")


@njit(cache=True, error_model="numpy")
def _loop(k0, n_steps, q_rows, dt, theta_free, theta_payload, payload_step, drop_step, gain,
          n_sub, amp, omega, phase, coulomb, stribeck, smoothing, inductance, locked,
          plant_limit, noise_std, resolution, draws, offsets, theta_nominal, networked, c_step,
          smc, net, ist, can_grow, x, meas, q_log, qd_log, qm_log, qdm_log, u_log, sigma_log,
          inside_log, n_log, n_hat_log, neurons_log):
    """The loop of :func:`emran.sim.simulate` over the kernels from sample ``k0``, carrying
    the plant's state in ``x`` and the readings of sample k0 in ``meas``; the controller is the
    C one (``c_step`` on ``smc``, its learner ``net`` on the int buffer ``ist``), which keeps
    its own history. Returns (k, why): (n_steps, DONE); (k, FALLBACK) at the first sample k
    where the law or the learner would fall back (a fault, :data:`emran.control.smc.FAULTS`);
    (k + 1, FULL) after a sample k whose step filled the network (the caller makes room and
    resumes at k + 1).
    """
    n = q_rows.shape[1]  # the joints: the plant's state x is (q, qd, ...)
    f = np.empty(n)
    g = np.empty((n, n))
    diag = np.empty(3 * n + 2)  # u, n(k-1), n_hat(k), ||sigma~||, inside
    applied = np.empty(n)
    h = dt / n_sub
    for k in range(k0, n_steps):
        # the readings of sample k (views: meas is rewritten only after the step's last use)
        qm, qdm = meas[0], meas[1]
        if not drift_and_input_into(theta_nominal, qm, qdm, f, g):
            return k, FALLBACK
        # the C controller through its pointer (q_rows[k:k + 3] is contiguous); any fallback
        # of the step is one simulate() takes in Python
        if c_step(smc, net, ist.ctypes.data, qm.ctypes.data, qdm.ctypes.data,
                  q_rows[k:k + 3].ctypes.data, f.ctypes.data, g.ctypes.data,
                  diag.ctypes.data) != 0:
            return k, FALLBACK
        for j in range(n):
            q_log[k, j] = x[j]
            qd_log[k, j] = x[n + j]
            qm_log[k, j] = qm[j]
            qdm_log[k, j] = qdm[j]
            u_log[k, j] = diag[j]
            n_log[k, j] = diag[n + j]
            n_hat_log[k, j] = diag[2 * n + j]
        sigma_log[k] = diag[3 * n]
        inside_log[k] = diag[3 * n + 1] != 0.0
        if networked:
            neurons_log[k] = ist[N_NEURONS]
        if not saturate_into(diag[:n], plant_limit, applied):
            return k, FALLBACK
        # the amplifier scales the held command (its gain is out of the motor's theta)
        for j in range(n):
            applied[j] *= gain
        theta = theta_payload if payload_step <= k < drop_step else theta_free
        integrate_into(theta, x, applied, k * dt, h, n_sub, amp, omega, phase, coulomb,
                       stribeck, smoothing, inductance, locked)
        readings_into(x[:n], x[n:2 * n], noise_std, resolution, draws, k + 1, offsets, meas)
        if networked and can_grow and ist[N_NEURONS] == ist[CAPACITY]:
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
    n = q_rows.shape[1]
    logs = [np.full((n_steps, n), np.nan) for _ in range(7)]
    sigma = np.full(n_steps, np.nan)
    inside = np.zeros(n_steps, dtype=np.bool_)
    neurons = np.full(n_steps, -1, dtype=np.int64)
    # the loop's carried state: as after plant.reset(); the C controller starts as after
    # controller.reset(), with the guard's record copied in
    x = np.zeros(3 * n)  # q, qd and the armature currents
    x[:n] = reference.q[0]
    meas = np.empty((2, n))
    readings_into(x[:n], x[n:2 * n], noise_std, resolution, draws, 0, offsets, meas)
    deployed = DeployedController(controller)
    network = deployed.network
    fixed = (n_steps, q_rows, float(dt), lumped_parameters(motor),
             lumped_parameters(motor, unc.payload_mass), payload_step, drop_step,
             float(gain), plant.substeps, gain * amp, omega, phase,
             np.array(unc.coulomb_friction), stribeck_table(unc), plant.smoothing,
             np.array(unc.armature_inductance), np.zeros(n), float(plant.voltage_limit),
             noise_std, resolution, draws, offsets, controller.model.theta, network is not None)

    def resume(k):
        smc, net, ist = deployed.pointers()
        # asked at every resume: after the last make_room the buffers hold the whole capacity
        can_grow = network is not None and network.buffers_can_grow
        # the C entry point is an argument, not a global: numba caches the loop then, and
        # calls it through the pointer it is given
        return _loop(k, *fixed, step_c, smc, net, ist, can_grow, x, meas, *logs[:5], sigma,
                     inside, *logs[5:], neurons)

    k, why = resume(0)
    while why == FULL:  # the step before k filled the network: learn_one's reallocation
        network.make_room()
        k, why = resume(k)
    if why == FALLBACK:
        raise CompiledFallback(f"the law falls back at sample {k}: simulate() runs it")
    deployed.guard_back()
    q, qd, q_meas, qd_meas, u, n_meas, n_hat = logs
    return SimulationResult(
        time=reference.time.copy(), q=q, qd=qd, q_measured=q_meas, qd_measured=qd_meas,
        q_ref=reference.q.copy(), qd_ref=reference.qd.copy(), u=u, sigma_tilde=sigma,
        inside=inside, n=n_meas, n_hat=n_hat, n_neurons=neurons)
