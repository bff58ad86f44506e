"""The figures that calibrate an arm against the rules of PAPER-NOTES section 2."""

import itertools
import math

import numpy as np

from emran.robots import dynamics as D
from emran.robots.lumped import GAIN, lumped_parameters
from emran.robots.parameters import ERICC_WORKSPACE

#: The paper's reference bounds (Fig. 5): 35 deg/s and 10 deg/s^2, in rad/s and rad/s^2.
REFERENCE_VELOCITY = math.radians(35.0)
REFERENCE_ACCELERATION = math.radians(10.0)


def calibration_figures(
    params,
    workspace=ERICC_WORKSPACE,
    payload_mass=2.0,
    max_velocity=REFERENCE_VELOCITY,
    max_acceleration=REFERENCE_ACCELERATION,
    n_grid=41,
):
    """How an arm measures against the calibration rules, over a grid of the workspace's positions.

    The figures are per volt at the motor: the joint amplifier (``amplifier_gain``) is left out,
    since the rules size the arm and its motors.

    Returns a dict of floats / (2,) arrays:

    - ``g_min``: min over q of the smallest singular value of the nominal g(q) ((rad/s^2)/V);
      ``g_min_payload`` the same with the payload;
    - ``hold``, ``hold_payload``: max over q of |G_j(q)| / (k_r k_t / R_a)_j / U_M per joint,
      the voltage share that holds the arm still (without, with the payload);
    - ``track_payload``: max over q, |qd_j| = V, |qdd_j| = A (all sign corners) of
      |B qdd + C qd + F_v qd + G|_j / (k_r k_t / R_a)_j / U_M, with the payload: the share the
      reference motions need;
    - ``inertia_change``, ``gravity_change``: relative change of diag B and of G at the stretched
      horizontal pose (q = 0) when the payload is added.

    >>> from emran.robots import ArmParameters
    >>> figures = calibration_figures(ArmParameters.ericc_like())
    >>> round(figures["g_min"], 1)
    10.3
    """
    q2 = np.linspace(workspace.q_min[0], workspace.q_max[0], n_grid)
    q3 = np.union1d(np.linspace(workspace.q_min[1], workspace.q_max[1], n_grid), [0.0])
    q = np.stack(np.meshgrid(q2, q3, indexing="ij"), -1).reshape(-1, 2)
    params = params.replace(amplifier_gain=1.0)  # the arm and its motors, per volt at the motor
    bare = lumped_parameters(params)
    loaded = lumped_parameters(params, payload_mass)
    volts_per_torque = 1.0 / (bare[GAIN] * params.voltage_limit)

    def smallest_gain(theta):
        return float(np.linalg.svd(D.input_matrix(theta, q), compute_uv=False)[:, -1].min())

    def holding(theta):
        return np.abs(D.gravity_torque(theta, q) * volts_per_torque).max(axis=0)

    track = np.zeros(2)
    b = D.inertia_matrix(loaded, q)
    for corner in itertools.product((-1.0, 1.0), repeat=4):
        qd = np.broadcast_to(np.array(corner[:2]) * max_velocity, q.shape)
        qdd = np.array(corner[2:]) * max_acceleration
        tau = (
            b @ qdd
            + np.einsum("nij,nj->ni", D.coriolis_matrix(loaded, q, qd), qd)
            + D.damping_torque(loaded, qd)
            + D.gravity_torque(loaded, q)
        )  # (22) with the payload
        track = np.maximum(track, np.abs(tau * volts_per_torque).max(axis=0))
    stretched = np.zeros((1, 2))
    return {
        "g_min": smallest_gain(bare),
        "g_min_payload": smallest_gain(loaded),
        "hold": holding(bare),
        "hold_payload": holding(loaded),
        "track_payload": track,
        "inertia_change": np.diag(D.inertia_matrix(loaded, stretched)[0])
        / np.diag(D.inertia_matrix(bare, stretched)[0])
        - 1.0,
        "gravity_change": D.gravity_torque(loaded, stretched[0])
        / D.gravity_torque(bare, stretched[0])
        - 1.0,
    }
