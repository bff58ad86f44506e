"""The nominal model (22)-(24) of an n-joint :class:`Robot`, computed by Pinocchio.

B(q) by the composite rigid body algorithm (CRBA, with the reflected rotor inertias as Pinocchio's
joint ``armature``), C(q, qd) qd + G(q) by the recursive Newton-Euler algorithm, and

    f(q, qd) = -B^-1 (C qd + F_v qd + G),   g(q) = B^-1 diag(input_gain)        (24)

with F_v the viscous friction plus the back-EMF (PAPER-NOTES 12) and ``input_gain`` the torque per
unit of command (k_r k_a k_t / R_a for a DC motor, 1 for a torque-controlled joint). The truth
plant (:class:`~emran.robots.RobotPlant`) is MuJoCo: the two never share dynamics code.
"""

from __future__ import annotations

import math
import os
import tempfile

import numpy as np
from numba import njit

from emran.extras import require
from emran.robots.nominal import ModelBounds, noise_margin
from emran.robots.uncertainty import Uncertainty

pin = require("pinocchio", "the n-joint robots' nominal model")


def build_pinocchio_model(robot):
    """The ``pin.Model`` of ``robot``'s description, its armature set from the actuation."""
    if robot.format == "urdf":
        model = pin.buildModelFromXML(robot.text)
    else:
        # Pinocchio's MJCF parser reads files only
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "robot.xml")
            with open(path, "w") as fh:
                fh.write(robot.text)
            model = pin.buildModelFromMJCF(path)
    names = tuple(model.names[i] for i in range(1, model.njoints))
    if names != robot.joints or model.nv != robot.n_joints or model.nq != robot.n_joints:
        raise ValueError(f"robot: Pinocchio finds the joints {names} (nv = {model.nv}), the robot "
                         f"names {robot.joints}; the controlled joints must be the description's "
                         "only moving joints, in kinematic order")
    model.armature = np.array(robot.actuation.armature, dtype=float)
    return model


def perturbed_model(model, robot, uncertainty, payload_on):
    """A copy of ``model`` with ``uncertainty``'s mass and inertia errors and, if ``payload_on``,
    its payload as a point mass at the flange.

    The errors scale the mass and the inertia about the centre of mass of everything joint j moves
    rigidly (Pinocchio's composite body of joint j); MuJoCo scales each of those bodies, which
    gives the same mass and centre of mass and, for a composite of several bodies, a slightly
    different inertia. Used by :meth:`PinocchioModel.bounds` to bound the truth.
    """
    truth = model.copy()
    for j in range(robot.n_joints):
        inertia = truth.inertias[j + 1]
        truth.inertias[j + 1] = pin.Inertia(
            inertia.mass * (1.0 + uncertainty.mass_error[j]), inertia.lever,
            inertia.inertia * (1.0 + uncertainty.inertia_error[j]))
    if payload_on and uncertainty.payload_mass > 0.0:
        frame = truth.frames[truth.getFrameId(robot.flange)]
        point = pin.Inertia(uncertainty.payload_mass, frame.placement.translation,
                            np.zeros((3, 3)))
        truth.inertias[frame.parentJoint] = truth.inertias[frame.parentJoint] + point
    return truth


@njit(cache=True)
def drift_and_input_into(b_inv, bias, damping, gain, q, qd, f, g):
    """(24) from Pinocchio's B^-1 (n, n) and C qd + G (n,) into ``f`` (n,), ``g`` (n, n);
    False, nothing written, if q or qd is not finite (numpy's per-call overhead would be most of
    a 6-joint step; ``tests/robots/test_robots_pinocchio.py`` checks it against :meth:`f`,
    :meth:`g`)."""
    n = q.shape[0]
    for i in range(n):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            return False
    for i in range(n):
        acc = 0.0
        for j in range(n):
            # (24) f = -B^-1 (C qd + F_v qd + G), g = B^-1 diag(input_gain)
            acc += b_inv[i, j] * (bias[j] + damping[j] * qd[j])
            g[i, j] = b_inv[i, j] * gain[j]
        f[i] = -acc
    return True


def _stack(value, name, n):
    """``value`` as a finite (N, n) array and the leading shape it came with."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"{name} must have shape (..., {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr.reshape(-1, n), arr.shape[:-1]


class PinocchioModel:
    """B qdd + C qd + F_v qd + G = diag(input_gain) u for a :class:`Robot`, by Pinocchio (22)-(24).

    ``model`` (the ``pin.Model``) is the immutable description, ``data`` the work buffer beside
    it (Pinocchio's habit). Every method but :meth:`f_and_g` broadcasts over leading axes of
    q, qd (..., n).

    Parameters
    ----------
    robot : Robot

    Examples
    --------
    >>> from emran.robots import load
    >>> model = PinocchioModel(load("puma560"))
    >>> f, g = model.f_and_g(np.zeros(6), np.zeros(6))
    >>> f.shape, g.shape
    ((6,), (6, 6))
    """

    def __init__(self, robot):
        self.robot = robot
        self.model = build_pinocchio_model(robot)
        self.data = self.model.createData()
        self.n_joints = robot.n_joints
        self.input_gain = np.array(robot.actuation.input_gain)
        self.damping = (np.array(robot.actuation.viscous_damping)
                        + np.array(robot.actuation.back_emf_damping))
        self.input_limit = np.array(robot.actuation.input_limit)

    def _map(self, function, *arrays):
        """Apply ``function(q_i, ...)`` to every row of the (..., n) inputs; stack the results."""
        n = self.n_joints
        rows = [_stack(a, name, n) for a, name in zip(arrays, ("q", "qd"), strict=False)]
        lead = np.broadcast_shapes(*(shape for _, shape in rows))
        flat = [np.broadcast_to(r.reshape(*shape, n), (*lead, n)).reshape(-1, n)
                for r, shape in rows]
        out = np.array([function(*args) for args in zip(*flat, strict=True)])
        return out.reshape(*lead, *out.shape[1:])

    def _inertia(self, q):
        b = pin.crba(self.model, self.data, q)
        return np.triu(b) + np.triu(b, 1).T

    def inertia(self, q):
        """B(q) (..., n, n), symmetric positive definite, the armature included."""
        return self._map(self._inertia, q)

    def coriolis(self, q, qd):
        """C(q, qd) (..., n, n): dB/dt - 2C is skew-symmetric."""
        return self._map(lambda a, b: np.array(pin.computeCoriolisMatrix(self.model, self.data,
                                                                         a, b)), q, qd)

    def gravity(self, q):
        """G(q) (..., n), N m."""
        return self._map(lambda a: np.array(pin.computeGeneralizedGravity(self.model, self.data,
                                                                          a)), q)

    def friction(self, qd):
        """F_v qd (..., n), N m: viscous friction and back-EMF."""
        return self.damping * _stack(qd, "qd", self.n_joints)[0].reshape(np.shape(qd))

    def f(self, q, qd):
        """f(q, qd) (..., n) of (24), in rad/s^2."""
        return self._map(lambda a, b: self._f_and_g(a, b)[0], q, qd)

    def g(self, q):
        """g(q) (..., n, n) of (24), in rad/s^2 per unit of command."""
        return self._map(lambda a: self._f_and_g(a, np.zeros(self.n_joints))[1], q)

    def _f_and_g(self, q, qd):
        # (24) B^-1 by Pinocchio's O(n^2) algorithm (the full symmetric matrix in pin >= 3)
        b_inv = pin.computeMinverse(self.model, self.data, q)
        # (22) C qd + G by RNEA at zero acceleration
        bias = pin.nonLinearEffects(self.model, self.data, q, qd)
        # (24) f = -B^-1 (C qd + F_v qd + G), g = B^-1 diag(input_gain)
        return -(b_inv @ (bias + self.damping * qd)), b_inv * self.input_gain

    def f_and_g(self, q, qd):
        """f (n,) and g (n, n) of (24) at one state: the controller's hot path (new arrays).

        >>> from emran.robots import load
        >>> model = PinocchioModel(load("panda"))
        >>> q = np.array(load("panda").home)
        >>> f, g = model.f_and_g(q, np.zeros(7))
        >>> bool(np.allclose(g, model.g(q))), bool(np.allclose(f, model.f(q, np.zeros(7))))
        (True, True)
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        n = self.n_joints
        if q.shape != (n,) or qd.shape != (n,):
            raise ValueError(f"q and qd must have shape ({n},), got {q.shape} and {qd.shape}")
        # (24) B^-1 (the full symmetric matrix in pin >= 3) and (22) C qd + G by RNEA
        b_inv = pin.computeMinverse(self.model, self.data, q)
        bias = pin.nonLinearEffects(self.model, self.data, q, qd)
        f, g = np.empty(n), np.empty((n, n))
        if not drift_and_input_into(b_inv, bias, self.damping, self.input_gain, q, qd, f, g):
            raise ValueError(f"{'q' if not np.isfinite(q).all() else 'qd'} must be finite")
        return f, g

    def bounds(self, q_min, q_max, qd_max, uncertainty=None, n_samples=300, n_truths=8, dt=0.01,
               qdd_max=None, seed=0):
        """g_min, g_M, rho_f, rho_g, rho_s of Remark 3.1 and (32) for n joints, by sampling.

        The same quantities as :meth:`emran.robots.NominalModel.bounds`, over the box
        q_min <= q <= q_max, |qd| <= qd_max, evaluated on ``n_samples`` seeded workspace samples
        (uniform positions; speeds at the box's corners with random signs, where the speed terms
        peak) rather than on a grid, and with the sign corners bounded in closed form, vectorised
        over the samples (no loop over 2^(2n) corners):

        - Coulomb friction with the worst signs: ||B_true^-1 diag(tau_c) s|| <=
          ||B_true^-1 diag(tau_c)||_2 sqrt(n);
        - the disturbance: ||g_true d|| <= ||g_true diag(D)||_2 sqrt(n), D_j = sum_k |A_kj|;
        - the Euler discretisation of (25), (T/2) ||d/dt (f + g u)|| by central differences, u at
          a random corner +-U per sample and qdd at random corners +-``qdd_max`` (or f + g u);
        - sensor noise as in :func:`emran.robots.nominal.noise_margin`.

        The truth set is ``n_truths`` random corners of the parameter-error box (mass and
        inertia errors +-|error|), each with the payload absent and present (unless it is carried
        from t = 0). Sampling bounds from inside: the sample sizes trade tightness for time
        (PAPER-NOTES 17).

        Returns
        -------
        ModelBounds, with ``voltage_limit`` the largest per-joint input limit and rho_s =
        (rho_f + rho_g ||U||) / g_min, ||U|| the norm of the per-joint limits (PAPER-NOTES 9).
        """
        n = self.n_joints
        uncertainty = Uncertainty(n_joints=n) if uncertainty is None else uncertainty
        if uncertainty.n_joints != n:
            raise ValueError(f"uncertainty must have n_joints={n}, got {uncertainty.n_joints}")
        q_min, q_max, qd_max = (np.broadcast_to(np.asarray(v, dtype=float), (n,))
                                for v in (q_min, q_max, qd_max))
        if np.any(q_max < q_min) or np.any(qd_max < 0.0):
            raise ValueError("bounds need q_min <= q_max and qd_max >= 0")
        for name, value in (("n_samples", n_samples), ("n_truths", n_truths)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        rng = np.random.default_rng(seed)
        q = rng.uniform(q_min, q_max, (n_samples, n))
        qd = rng.choice((-1.0, 1.0), (n_samples, n)) * qd_max
        u_limit = self.input_limit
        u = rng.choice((-1.0, 1.0), (n_samples, n)) * u_limit

        f_nom, g_nom = self._terms(self.model, q, qd)
        payloads = {uncertainty.payload_time == 0.0, True} if uncertainty.payload_mass > 0 \
            else {False}
        coulomb = uncertainty.friction_bound()
        disturbance = uncertainty.disturbance_bound()
        g_min, rho_g, rho_f = math.inf, 0.0, 0.0
        for t in range(n_truths):
            signs = rng.choice((-1.0, 1.0), (2, n)) if t else np.ones((2, n))
            errors = uncertainty.replace(mass_error=signs[0] * np.abs(uncertainty.mass_error),
                                         inertia_error=signs[1]
                                         * np.abs(uncertainty.inertia_error))
            for payload_on in sorted(payloads):
                truth = perturbed_model(self.model, self.robot, errors, payload_on)
                f_true, g_true = self._terms(truth, q, qd)
                sv = np.linalg.svd(g_true, compute_uv=False)
                g_min = min(g_min, float(sv[:, -1].min()))
                rho_g = max(rho_g, float(np.linalg.norm(g_true - g_nom, 2, axis=(1, 2)).max()))
                b_inv = g_true / self.input_gain
                worst = (np.linalg.norm(f_true - f_nom, axis=1)
                         + math.sqrt(n) * np.linalg.norm(b_inv * coulomb, 2, axis=(1, 2))
                         + math.sqrt(n) * np.linalg.norm(g_true * disturbance, 2, axis=(1, 2)))
                rho_f = max(rho_f, float(worst.max()))
        margin = self._discretisation_margin(q, qd, u, qdd_max, dt, rng)
        margin += noise_margin(uncertainty, dt)
        rho_f += margin
        g_m = float(np.linalg.norm(g_nom, 2, axis=(1, 2)).max())
        rho_s = (rho_f + rho_g * float(np.linalg.norm(u_limit))) / g_min  # (32), PAPER-NOTES 9, 17
        return ModelBounds(g_min, g_m, rho_f, rho_g, rho_s, float(u_limit.max()), margin)

    def _terms(self, model, q, qd):
        """f (N, n) and g (N, n, n) of (24) for ``model`` (nominal or a perturbed truth)."""
        data = model.createData()
        f, g = np.empty(q.shape), np.empty((*q.shape, q.shape[1]))
        for i in range(q.shape[0]):
            b_inv = pin.computeMinverse(model, data, q[i])
            bias = pin.nonLinearEffects(model, data, q[i], qd[i])
            f[i] = -(b_inv @ (bias + self.damping * qd[i]))
            g[i] = b_inv * self.input_gain
        return f, g

    def _discretisation_margin(self, q, qd, u, qdd_max, dt, rng):
        """(T/2) max ||d/dt (f + g u)||: the Euler error of (25), rad/s^2 (see ``bounds``)."""
        eps = 1e-6

        def accel(q_, qd_):
            f, g = self._terms(self.model, q_, qd_)
            return f + np.einsum("sij,sj->si", g, u)

        now = accel(q, qd)
        if qdd_max is None:
            qdd = now
        else:
            qdd = rng.choice((-1.0, 1.0), q.shape) * np.asarray(qdd_max, dtype=float)
        # f_q qd + (g_q qd) u along qd, f_qd qdd along qdd (central differences)
        along_qd = (accel(q + eps * qd, qd) - accel(q - eps * qd, qd)) / (2 * eps)
        along_qdd = (accel(q, qd + eps * qdd) - accel(q, qd - eps * qdd)) / (2 * eps)
        return 0.5 * dt * float(np.linalg.norm(along_qd + along_qdd, axis=1).max())
