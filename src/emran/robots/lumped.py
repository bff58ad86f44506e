"""The arm's base parameters: the combinations of physical parameters the dynamics depend on.

Both the numpy model (``dynamics``) and the numba plant (``analytic``) read the same flat vector
``theta`` built here, so that a payload or a parameter error is applied in one place.

Layout (indices are the module constants):

==========  =================================================================================
B11         b11 less its cos q3 part:
            I_l1 + m_l1 l1^2 + k_r1^2 I_m1 + I_m2 + m_m a1^2 + J2 + M2 a1^2
B_COS       a1 S2: b11 = B11 + 2 B_COS cos q3, b12 = J2 + B_COS cos q3 (+ COUPLING),
            h = -B_COS sin q3
J2          link 3 (and payload) about its joint: I_l2 + m_l2 l2^2 + m_p a2^2
ARM2        k_r2^2 I_m2, the elbow armature: b22 = J2 + ARM2
COUPLING    k_r2 I_m2 in b12 when ``rotor_coupling`` is on, else 0
G1, G2      gravity: g_1 = G1 cos q2 + G2 cos(q2 + q3), g_2 = G2 cos(q2 + q3)
GAIN        A k_r k_t / R_a per joint (N m per commanded V; A the amplifier gain)
VISCOUS     k_r^2 F_m per joint (N m s/rad)
EMF         k_r^2 k_t k_v / R_a per joint (N m s/rad)
KT          k_r k_t per joint (N m/A), torque per armature ampere
RES         R_a per joint (ohm)
KV          k_r k_v per joint (V s/rad), back-EMF per joint speed
==========  =================================================================================

with M2 = m_l2 + m_p and S2 = m_l2 l2 + m_p a2 (the payload m_p is a point mass at the tip).
"""

import numpy as np

B11, B_COS, J2, ARM2, COUPLING, G1, G2 = range(7)
GAIN = slice(7, 9)
VISCOUS = slice(9, 11)
EMF = slice(11, 13)
KT = slice(13, 15)
RES = slice(15, 17)
KV = slice(17, 19)
SIZE = 19


def lumped_parameters(params, payload_mass=0.0):
    """Return the base-parameter vector ``theta`` (19,) of ``params`` with a tip payload (kg).

    Examples
    --------
    >>> from emran.robots import ArmParameters
    >>> theta = lumped_parameters(ArmParameters.siciliano())
    >>> float(theta[B11]), float(theta[B_COS]), float(theta[J2])
    (200.01, 25.0, 22.5)
    """
    a1, a2 = params.lengths
    l1, l2 = params.com_distances
    m1, m2 = params.link_masses
    i1, i2 = params.link_inertias
    kr = np.asarray(params.gear_ratios)
    im = np.asarray(params.rotor_inertias)
    kt = np.asarray(params.torque_constants)
    kv = np.asarray(params.back_emf_constants)
    ra = np.asarray(params.armature_resistances)
    fm = np.asarray(params.motor_friction)
    mm = params.elbow_motor_mass
    mass2 = m2 + payload_mass
    moment2 = m2 * l2 + payload_mass * a2
    inertia2 = i2 + m2 * l2**2 + payload_mass * a2**2
    theta = np.empty(SIZE)
    theta[B11] = (
        i1 + m1 * l1**2 + kr[0] ** 2 * im[0] + im[1] + mm * a1**2 + inertia2 + mass2 * a1**2
    )
    theta[B_COS] = a1 * moment2
    theta[J2] = inertia2
    theta[ARM2] = kr[1] ** 2 * im[1]
    theta[COUPLING] = kr[1] * im[1] if params.rotor_coupling else 0.0
    theta[G1] = (m1 * l1 + mm * a1 + mass2 * a1) * params.gravity
    theta[G2] = moment2 * params.gravity
    theta[GAIN] = params.amplifier_gain * kr * kt / ra
    theta[VISCOUS] = kr**2 * fm
    theta[EMF] = kr**2 * kt * kv / ra
    theta[KT] = kr * kt
    theta[RES] = ra
    theta[KV] = kr * kv
    return theta
