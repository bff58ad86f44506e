"""The nominal model the controller is designed with, and the SMC bounds of Remark 3.1 / (32)."""

import itertools
import math
from dataclasses import dataclass

import numpy as np

from emran.robots import dynamics as D
from emran.robots._fast import drift_and_input_into
from emran.robots._validation import N_JOINTS, check_scalar, per_joint
from emran.robots.lumped import lumped_parameters
from emran.robots.uncertainty import Uncertainty


@dataclass(frozen=True)
class ModelBounds:
    """The constants of Remark 3.1 and (32), over an explicit workspace and uncertainty set.

    Attributes
    ----------
    g_min : smallest singular value of g + Delta g ((rad/s^2)/V).
    g_M : largest ||g||_2 of the nominal g ((rad/s^2)/V).
    rho_f : bound on ||Delta f|| (rad/s^2), margins included.
    rho_g : bound on ||Delta g||_2 ((rad/s^2)/V).
    rho_s : (rho_f + rho_g sqrt(n) U_M) / g_min (V), the sector of (31)-(32); sqrt(n) U_M bounds
        ||u|| when each joint saturates at U_M (PAPER-NOTES 9).
    voltage_limit : U_M (V).
    rho_f_margin : the part of rho_f that covers discretisation and sensor noise (rad/s^2).
    """

    g_min: float
    g_M: float
    rho_f: float
    rho_g: float
    rho_s: float
    voltage_limit: float
    rho_f_margin: float = 0.0


class NominalModel:
    """B(q) qdd + C(q, qd) qd + F_v qd + G(q) = tau with tau = (k_r k_t / R_a) v (22)-(24).

    The back-EMF is part of F_v (PAPER-NOTES 12), so the state form is qdd = f(q, qd) + g(q) u with
    u the armature voltages. Every method but :meth:`f_and_g` (one state, compiled) broadcasts
    over leading axes of q, qd (..., 2).

    Parameters
    ----------
    params : ArmParameters

    Examples
    --------
    >>> from emran.robots import ArmParameters
    >>> model = NominalModel(ArmParameters.siciliano())
    >>> model.inertia(np.zeros(2)).round(2)
    array([[250.01,  47.5 ],
           [ 47.5 , 122.5 ]])
    >>> model.g(np.zeros(2)).shape
    (2, 2)
    """

    n_joints = N_JOINTS

    def __init__(self, params):
        self.params = params
        self.theta = lumped_parameters(params)

    def inertia(self, q):
        """B(q) (..., 2, 2), symmetric positive definite."""
        return D.inertia_matrix(self.theta, D.check_joint_array(q, "q"))

    def coriolis(self, q, qd):
        """C(q, qd) (..., 2, 2), Christoffel form: dB/dt - 2C is skew-symmetric."""
        return D.coriolis_matrix(
            self.theta, D.check_joint_array(q, "q"), D.check_joint_array(qd, "qd")
        )

    def gravity(self, q):
        """G(q) (..., 2), N m."""
        return D.gravity_torque(self.theta, D.check_joint_array(q, "q"))

    def potential_energy(self, q):
        """Gravitational potential energy (...,), J; its gradient is :meth:`gravity`."""
        return D.potential_energy(self.theta, D.check_joint_array(q, "q"))

    def friction(self, qd):
        """F_v qd (..., 2), N m: viscous friction and back-EMF, k_r^2 (F_m + k_t k_v / R_a) qd."""
        return D.damping_torque(self.theta, D.check_joint_array(qd, "qd"))

    def f(self, q, qd):
        """f(q, qd) (..., 2) of (24), rad/s^2."""
        return D.drift(self.theta, D.check_joint_array(q, "q"), D.check_joint_array(qd, "qd"))

    def g(self, q):
        """g(q) (..., 2, 2) of (24), (rad/s^2)/V."""
        return D.input_matrix(self.theta, D.check_joint_array(q, "q"))

    def f_and_g(self, q, qd):
        """f(q, qd) (2,) and g(q) (2, 2) of (24) at one state, compiled: a controller's hot path.

        The same values as :meth:`f` and :meth:`g` (to rounding), for q, qd of shape (2,) only,
        in about a microsecond instead of a hundred; new arrays on each call.

        >>> from emran.robots import ArmParameters
        >>> model = NominalModel(ArmParameters.siciliano())
        >>> f, g = model.f_and_g(np.zeros(2), np.zeros(2))
        >>> bool(np.allclose(g, model.g(np.zeros(2)))), f.shape
        (True, (2,))
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if q.shape != (N_JOINTS,) or qd.shape != (N_JOINTS,):
            raise ValueError(
                f"q and qd must have shape ({N_JOINTS},), got {q.shape} and {qd.shape}"
            )
        f, g = np.empty(N_JOINTS), np.empty((N_JOINTS, N_JOINTS))
        if not drift_and_input_into(self.theta, q, qd, f, g):
            name = "q" if not np.isfinite(q).all() else "qd"
            raise ValueError(f"{name} must be finite")
        return f, g

    def bounds(
        self,
        q_min,
        q_max,
        qd_max,
        uncertainty=None,
        n_grid=15,
        dt=0.01,
        qdd_max=None,
        n_speed_grid=5,
    ):
        """g_min, g_M, rho_f, rho_g and rho_s of Remark 3.1 and (32) (PAPER-NOTES 9).

        The workspace is the box q_min <= q <= q_max, |qd| <= qd_max (per joint), sampled by an
        ``n_grid`` x ``n_grid`` grid of positions (plus q3 = 0, where B is largest, when inside)
        and an ``n_speed_grid`` x ``n_speed_grid`` grid of speeds. The uncertainty set is read as
        bounds: each relative error ranges over +-|error| (the corners of that box are evaluated,
        so the actual truth is one of them), and the payload is both absent and present unless it
        is carried from t = 0. Delta f, Delta g = truth - nominal. rho_f covers, besides the smooth
        Delta f,

        - Coulomb friction, B_true^-1 tau_c with the worst signs;
        - the voltage disturbance as g_true d, |d_j| <= sum_k |A_kj|, with the worst signs;
        - the Euler discretisation of (25), (T/2) max ||d/dt (f + g u)|| with T = ``dt``, from
          d/dt (f + g u) = f_q qd + f_qd qdd + (g_q qd) u, the Jacobians by central differences, u
          at the corners +-U_M, and qdd at the corners +-``qdd_max`` or, if that is None, qdd =
          f + g u (every motion the voltages allow: very conservative when the motor's mechanical
          time constant is near T, as for the ERICC-like arm);
        - tachometer noise and quantisation in n(k), which differences two readings:
          (3 sqrt(2) sigma_v + resolution) / T per joint (a 3-sigma bound).

        Not covered: the armature inductance (its effect depends on how fast the controller
        changes its voltage, which no workspace bound knows) and saturation (the decreasing
        condition is only claimed with saturation inactive, PAPER-NOTES 9).

        Parameters
        ----------
        q_min, q_max, qd_max : (2,) rad, rad, rad/s.
        uncertainty : Uncertainty, optional (default: none).
        n_grid, n_speed_grid : int, grid points per joint (>= 2).
        dt : float, the sample time T (s).
        qdd_max : (2,) rad/s^2 or None, the accelerations the discretisation margin allows for.

        Returns
        -------
        ModelBounds

        Examples
        --------
        >>> from emran.robots import ArmParameters, ERICC_WORKSPACE
        >>> model = NominalModel(ArmParameters.ericc_like().replace(amplifier_gain=1.0))
        >>> b = model.bounds(*ERICC_WORKSPACE, qdd_max=(1.0, 1.0))
        >>> b.rho_g, round(b.g_min, 2), b.rho_f == b.rho_f_margin
        (0.0, 10.32, True)
        """
        uncertainty = Uncertainty() if uncertainty is None else uncertainty
        q_min = np.array(per_joint(q_min, "q_min"))
        q_max = np.array(per_joint(q_max, "q_max"))
        qd_max = np.array(per_joint(qd_max, "qd_max", nonnegative=True))
        if np.any(q_max < q_min):
            raise ValueError(f"q_max must be >= q_min, got q_min={q_min}, q_max={q_max}")
        for name, value in (("n_grid", n_grid), ("n_speed_grid", n_speed_grid)):
            if int(value) != value or value < 2:
                raise ValueError(f"{name} must be an integer >= 2, got {value}")
        dt = check_scalar(dt, "dt", positive=True)
        if qdd_max is not None:
            qdd_max = np.array(per_joint(qdd_max, "qdd_max", nonnegative=True))

        q, qd = _workspace_grid(q_min, q_max, qd_max, int(n_grid), int(n_speed_grid))
        u_max = self.params.voltage_limit
        g_nom = D.input_matrix(self.theta, q)
        f_nom = D.drift(self.theta, q, qd)
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=N_JOINTS)))
        tau_c = signs * uncertainty.friction_bound()  # Coulomb, and the Stribeck peak at rest
        volts_d = signs * uncertainty.disturbance_bound()
        g_min, rho_g, rho_f = math.inf, 0.0, 0.0
        for theta in _truth_set(self.params, uncertainty):
            g_true = D.input_matrix(theta, q)
            b_true = D.inertia_matrix(theta, q)
            rho_g = max(rho_g, float(_spectral_norm(g_true - g_nom).max()))
            g_min = min(g_min, float(_singular_values(g_true)[1].min()))
            delta_f = D.drift(theta, q, qd) - f_nom
            coulomb = -D.solve_inertia(
                b_true[:, None], np.broadcast_to(tau_c, (len(q), *tau_c.shape))
            )
            disturbance = np.einsum("gij,sj->gsi", g_true, volts_d)
            worst = delta_f[:, None, None] + coulomb[:, :, None] + disturbance[:, None, :]
            rho_f = max(rho_f, float(np.linalg.norm(worst, axis=-1).max()))
        margin = _discretisation_margin(self.theta, q, qd, u_max, qdd_max, dt)
        margin += noise_margin(uncertainty, dt)
        rho_f += margin
        g_m = float(_spectral_norm(g_nom).max())
        rho_s = (rho_f + rho_g * math.sqrt(N_JOINTS) * u_max) / g_min  # (32), PAPER-NOTES 9
        return ModelBounds(g_min, g_m, rho_f, rho_g, rho_s, u_max, margin)


def _workspace_grid(q_min, q_max, qd_max, n_grid, n_speed_grid):
    """Flattened grids q (N, 2), qd (N, 2) over positions x speeds."""
    axes = [np.linspace(q_min[j], q_max[j], n_grid) for j in range(N_JOINTS)]
    if q_min[1] < 0.0 < q_max[1]:
        axes[1] = np.union1d(axes[1], [0.0])
    speeds = [np.linspace(-qd_max[j], qd_max[j], n_speed_grid) for j in range(N_JOINTS)]
    grid = np.meshgrid(*axes, *speeds, indexing="ij")
    flat = np.stack([g.ravel() for g in grid], -1)
    return flat[:, :N_JOINTS], flat[:, N_JOINTS:]


def _truth_set(params, uncertainty):
    """Base-parameter vectors of the corners of the uncertainty box (payload absent and present)."""
    magnitudes = [
        np.abs(uncertainty.mass_error),
        np.abs(uncertainty.inertia_error),
        np.abs(uncertainty.friction_error),
    ]
    choices = [sorted({-m, m}) for mags in magnitudes for m in mags]
    payloads = {uncertainty.payload_mass}
    if uncertainty.payload_time > 0.0:
        payloads.add(0.0)
    for corner in itertools.product(*choices):
        errors = np.reshape(corner, (3, N_JOINTS))
        truth = Uncertainty(mass_error=errors[0], inertia_error=errors[1], friction_error=errors[2])
        truth_params = truth.truth_parameters(params)
        for payload in sorted(payloads):
            yield lumped_parameters(truth_params, payload)


def _singular_values(m):
    """(largest, smallest) singular values of a stack of 2 x 2 matrices (..., 2, 2).

    Closed form (a batched SVD costs ~100x more here, and bounds() runs it over every truth
    corner): with s = ||m||_F^2 and d = |det m|, sigma^2 = (s +- sqrt(s^2 - 4 d^2)) / 2.
    """
    s = np.einsum("...ij,...ij->...", m, m)
    d = np.abs(m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0])
    root = np.sqrt(np.maximum(s * s - 4.0 * d * d, 0.0))
    largest = np.sqrt(0.5 * (s + root))
    # the smallest from d / largest avoids the cancellation of s - root
    smallest = np.divide(d, largest, out=np.zeros_like(d), where=largest > 0.0)
    return largest, smallest


def _spectral_norm(m):
    """||m||_2 of a stack of matrices (..., 2, 2)."""
    return _singular_values(m)[0]


def _discretisation_margin(theta, q, qd, u_max, qdd_max, dt):
    """(T/2) max ||d/dt (f + g u)||: the Euler error of (25) in rad/s^2 (see ``bounds``)."""
    eps = 1e-6

    def accel(q_, qd_, u_):
        return D.drift(theta, q_, qd_) + D.input_matrix(theta, q_) @ u_

    worst = 0.0
    for corner in itertools.product((-u_max, u_max), repeat=N_JOINTS):
        u = np.array(corner)
        # f_q qd + (g_q qd) u, one directional difference along qd
        along_qd = (accel(q + eps * qd, qd, u) - accel(q - eps * qd, qd, u)) / (2 * eps)
        if qdd_max is None:
            qdds = [accel(q, qd, u)]
        else:
            qdds = [np.array(c) * qdd_max for c in itertools.product((-1.0, 1.0), repeat=N_JOINTS)]
        for qdd in qdds:
            # f_qd qdd, the directional difference along qdd
            along_qdd = (D.drift(theta, q, qd + eps * qdd) - D.drift(theta, q, qd - eps * qdd)) / (
                2 * eps
            )
            worst = max(worst, float(np.linalg.norm(along_qd + along_qdd, axis=-1).max()))
    return 0.5 * dt * worst


def noise_margin(uncertainty, dt):
    """||(3 sqrt(2) sigma_v + resolution_v) / T||: what tachometer noise puts into n(k) / T."""
    per_joint_bound = 3.0 * math.sqrt(2.0) * np.array(uncertainty.velocity_noise) + np.array(
        uncertainty.velocity_resolution
    )
    return float(np.linalg.norm(per_joint_bound / dt))
