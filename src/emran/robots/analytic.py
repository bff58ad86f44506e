"""The true arm integrated from its equations: RK4 under a zero-order hold, compiled with numba.

The kernel re-states the formulas of ``dynamics`` in scalar form (numba cannot broadcast them);
``tests/robots/test_robots_dynamics.py`` checks it against those pure functions on random states.
"""

import math

import numpy as np
from numba import njit

from emran.robots import lumped as L
from emran.robots._validation import N_JOINTS, check_scalar
from emran.robots.dynamics import inertia_matrix
from emran.robots.lumped import lumped_parameters
from emran.robots.plant import SampledPlant

#: Coulomb friction tau_c sgn(qd) is smoothed to tau_c tanh(qd / v_s) so that RK4 sees a
#: Lipschitz right-hand side; v_s = 0.005 rad/s (0.3 deg/s) is below any tracking speed of interest.
COULOMB_SMOOTHING = 0.005

_B11, _BC, _J2, _ARM2, _CPL, _G1, _G2 = L.B11, L.B_COS, L.J2, L.ARM2, L.COUPLING, L.G1, L.G2
_GAIN, _VISC, _EMF, _KT, _RES, _KV = 7, 9, 11, 13, 15, 17


@njit(cache=True, error_model="numpy", inline="always")
def friction_torque(qd, coulomb, excess, velocity, smoothing):
    """Friction beyond the viscous term at speed ``qd``, N m (PAPER-NOTES 28).

    tau_f = (F_c + (F_s - F_c) exp(-(qd / v_s)^2)) tanh(qd / v_smooth): the Stribeck curve of
    Armstrong-Helouvry, Dupont and Canudas de Wit (Automatica 30(7), 1994, eq. (2), delta = 2),
    with sgn(qd) smoothed as the Coulomb term (:data:`COULOMB_SMOOTHING`). ``excess`` 0 gives the
    Coulomb term alone, F_c tanh(qd / v_smooth).
    """
    level = coulomb
    if excess != 0.0:
        ratio = qd / velocity
        level += excess * math.exp(-ratio * ratio)
    return level * math.tanh(qd / smoothing)


# error_model="numpy": no zero-division checks in the hot loop (det B > 0, R_a > 0, checked
# inductances); inline: the RK4 stages call it 4 n_sub times per sample
@njit(cache=True, error_model="numpy", inline="always")
def derivative_into(
    theta, x, v_cmd, t, amp, omega, phase, coulomb, stribeck, smoothing, inductance, locked, dx
):
    """Write dx/dt (6,) of x = [q (2), qd (2), armature current (2)] into ``dx``.

    The held command is v_cmd (2,); the applied voltage v_cmd + d(t), with
    d(t) = sum_k amp_k sin(omega_k t + phase_k). A joint with inductance > 0 is driven by its
    current, tau = k_r k_t i, L di/dt = v - R i - k_r k_v qd; otherwise
    tau = (k_r k_t / R) v - k_r^2 k_t k_v / R qd (PAPER-NOTES 12). A locked joint (1.0) stays
    still, held by a brake.
    """
    tau0 = 0.0
    tau1 = 0.0
    for j in range(2):
        v = v_cmd[j]
        for k in range(omega.shape[0]):
            v += amp[k, j] * math.sin(omega[k] * t + phase[k, j])
        qd = x[2 + j]
        if inductance[j] > 0.0:
            dx[4 + j] = (v - theta[_RES + j] * x[4 + j] - theta[_KV + j] * qd) / inductance[j]
            tau = theta[_KT + j] * x[4 + j]
        else:
            dx[4 + j] = 0.0
            tau = theta[_GAIN + j] * v - theta[_EMF + j] * qd
        tau -= theta[_VISC + j] * qd + friction_torque(
            qd, coulomb[j], stribeck[0, j], stribeck[1, j], smoothing
        )
        if j == 0:
            tau0 = tau
        else:
            tau1 = tau
    c3, s3 = math.cos(x[1]), math.sin(x[1])
    b11 = theta[_B11] + 2.0 * theta[_BC] * c3
    b12 = theta[_J2] + theta[_BC] * c3 + theta[_CPL]
    b22 = theta[_J2] + theta[_ARM2]
    h = -theta[_BC] * s3
    g2 = theta[_G2] * math.cos(x[0] + x[1])
    # (22) B qdd = tau - C qd - G, with C from the Christoffel symbols
    r1 = tau0 - h * (2.0 * x[2] * x[3] + x[3] * x[3]) - theta[_G1] * math.cos(x[0]) - g2
    r2 = tau1 + h * x[2] * x[2] - g2
    if locked[0] > 0.0 and locked[1] > 0.0:
        a1, a2 = 0.0, 0.0
    elif locked[0] > 0.0:
        a1, a2 = 0.0, r2 / b22
    elif locked[1] > 0.0:
        a1, a2 = r1 / b11, 0.0
    else:
        det = b11 * b22 - b12 * b12
        a1 = (b22 * r1 - b12 * r2) / det
        a2 = (b11 * r2 - b12 * r1) / det
    dx[0], dx[1], dx[2], dx[3] = x[2], x[3], a1, a2


@njit(cache=True)
def derivative(theta, x, v_cmd, t, amp, omega, phase, coulomb, stribeck, smoothing, inductance,
               locked):
    """dx/dt (6,) as a new array (see :func:`derivative_into`)."""
    dx = np.empty(6)
    derivative_into(
        theta, x, v_cmd, t, amp, omega, phase, coulomb, stribeck, smoothing, inductance, locked,
        dx
    )
    return dx


@njit(cache=True, error_model="numpy")
def integrate_into(
    theta, x, v_cmd, t0, h, n_sub, amp, omega, phase, coulomb, stribeck, smoothing, inductance,
    locked
):
    """Classical RK4, ``n_sub`` substeps of length ``h`` from time t0, updating x (6,) in place."""
    stage = np.empty(6)
    k = np.empty((4, 6))
    weights = (0.0, 0.5, 0.5, 1.0)
    t = t0
    for _ in range(n_sub):
        for s in range(4):
            for i in range(6):
                stage[i] = x[i] + weights[s] * h * k[s - 1, i] if s > 0 else x[i]
            derivative_into(
                theta,
                stage,
                v_cmd,
                t + weights[s] * h,
                amp,
                omega,
                phase,
                coulomb,
                stribeck,
                smoothing,
                inductance,
                locked,
                k[s],
            )
        for i in range(6):
            x[i] += (h / 6.0) * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
        t += h


@njit(cache=True)
def integrate(
    theta, x, v_cmd, t0, h, n_sub, amp, omega, phase, coulomb, stribeck, smoothing, inductance,
    locked
):
    """The new x (6,) after :func:`integrate_into` from a copy of ``x``."""
    x = x.copy()
    integrate_into(
        theta, x, v_cmd, t0, h, n_sub, amp, omega, phase, coulomb, stribeck, smoothing,
        inductance, locked
    )
    return x


def default_substeps(theta, uncertainty, dt, smoothing):
    """RK4 substeps per sample: 1 ms or less, resolving L_a / R_a and the Coulomb smoothing.

    h <= L_a / R_a / 2 keeps the electrical mode accurate; h <= v_s b_min / tau_c keeps the smoothed
    Coulomb friction's slope (tau_c / v_s over the smallest joint inertia b_min) inside RK4's
    stability region with room.
    """
    h = 1e-3
    inductance = np.asarray(uncertainty.armature_inductance)
    for j in range(N_JOINTS):
        if inductance[j] > 0.0:
            h = min(h, 0.5 * inductance[j] / theta[_RES + j])
    coulomb = np.asarray(uncertainty.friction_bound())
    if coulomb.max() > 0.0:
        elbow = np.linspace(-math.pi, math.pi, 73)
        q = np.stack([np.zeros_like(elbow), elbow], -1)
        b_min = float(np.linalg.eigvalsh(inertia_matrix(theta, q)).min())
        h = min(h, smoothing * b_min / coulomb.max())
    return max(1, math.ceil(dt / h - 1e-9))


def stribeck_table(uncertainty):
    """The kernels' Stribeck argument (2, n) of ``uncertainty``: rows F_s - F_c and v_s."""
    return np.array([uncertainty.stribeck_friction, uncertainty.stribeck_velocity], dtype=float)


class AnalyticPlant(SampledPlant):
    """The true arm from its own equations, integrated in continuous time.

    Each voltage is held over the sample (zero-order hold) and the state integrated by RK4 with
    ``substeps`` steps per sample; the sensors then read it (noise, quantisation). The truth is the
    nominal arm changed by ``uncertainty``: payload (from ``payload_time``), parameter errors,
    Coulomb friction (smoothed, see ``COULOMB_SMOOTHING``), armature inductance (adds the currents
    to the state), voltage disturbance. See :class:`SampledPlant` for saturation.

    Parameters
    ----------
    params : ArmParameters (nominal)
    uncertainty : Uncertainty, default none
    dt : float, sample time (s)
    seed : int or None, for the sensor noise
    substeps : int or None, RK4 steps per sample (default from :func:`default_substeps`)
    locked : (2,) bool, joints held by a brake (bench tests)

    Examples
    --------
    >>> from emran.robots import ArmParameters
    >>> plant = AnalyticPlant(ArmParameters.ericc_like(), seed=0)
    >>> m = plant.reset([0.0, 0.0])
    >>> m = plant.step([1.0, 0.5])
    >>> m.q.shape, plant.time
    ((2,), 0.01)
    """

    def __init__(
        self, params, uncertainty=None, dt=0.01, seed=None, substeps=None, locked=(False, False)
    ):
        super().__init__(params, uncertainty, dt, seed)
        unc = self.uncertainty
        # the amplifier scales the held command and the disturbance at its input; the equations
        # below it see the armature voltage (motor alone, so also with inductance)
        self._gain = self.truth_params.amplifier_gain
        motor = self.truth_params.replace(amplifier_gain=1.0)
        self._theta_free = lumped_parameters(motor)
        self._theta_payload = lumped_parameters(motor, unc.payload_mass)
        amp, self._omega, self._phase = unc.disturbance_arrays()
        self._amp = self._gain * amp
        self._coulomb = np.array(unc.coulomb_friction)
        self._stribeck = stribeck_table(unc)
        self._inductance = np.array(unc.armature_inductance)
        self._locked = np.array(
            [1.0 if flag else 0.0 for flag in np.broadcast_to(locked, N_JOINTS)]
        )
        self.smoothing = COULOMB_SMOOTHING
        if substeps is None:
            substeps = max(
                default_substeps(theta, unc, self.dt, self.smoothing)
                for theta in (self._theta_free, self._theta_payload)
            )
        substeps = check_scalar(substeps, "substeps", positive=True)
        if int(substeps) != substeps:
            raise ValueError(f"substeps must be a positive integer, got {substeps}")
        self.substeps = int(substeps)
        self._x = np.zeros(6)

    @property
    def current(self):
        """The true armature currents (2,) in A (zero where the inductance is zero)."""
        return self._x[4:].copy()

    def _set_state(self, q, qd):
        qd = np.where(self._locked > 0.0, 0.0, qd)
        self._x = np.concatenate([q, qd, np.zeros(N_JOINTS)])
        theta = self._theta_payload if self.payload_on else self._theta_free
        # the currents start at their quasi-static values, so no start-up transient
        self._x[4:] = -theta[_KV : _KV + 2] * qd / theta[_RES : _RES + 2]

    def _true_state(self):
        return self._x[:2], self._x[2:4]

    def _advance(self, applied):
        theta = self._theta_payload if self.payload_on else self._theta_free
        integrate_into(
            theta,
            self._x,
            self._gain * applied,
            self.time,
            self.dt / self.substeps,
            self.substeps,
            self._amp,
            self._omega,
            self._phase,
            self._coulomb,
            self._stribeck,
            self.smoothing,
            self._inductance,
            self._locked,
        )
