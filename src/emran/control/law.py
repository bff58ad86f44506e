"""The sliding mode law (25), (28)-(33) of one sample, written once: ``emran_law_surface`` and
``emran_law_switching`` of the C library (``emran/export/c/emran_smc.c``, the law ``emran
export`` ships, inside ``emran_smc_step``), which :class:`~emran.control.SlidingModeController`
calls through the extension (:func:`surface`, :func:`switching`).

- :func:`surface`: (28), (30), (29), (32), (25), (33) of sample k into the rows of ``out``;
  returns (code, ||sigma~(k)||).
- :func:`switching`: (31) with the estimate n_hat(k) and u = sat(u_eq + u_n); writes the
  rest of ``out`` and makes the sample the history of the next; returns (code, saturated).

``out`` is (:data:`LAW_ROWS`, n) with the rows ``ROW_*`` (chi(k) of (33) the last three),
``history`` (:data:`HIST_ROWS`, n) the previous sample's rows ``HIST_*``, ``g_prev`` g(k-1),
``scratch`` :func:`scratch` (n); the codes are the C library's (0 or a negative ``E_*``, with
nothing written but ``out`` on a refusal). The per-formula reference is the functions below,
one per equation; an install without the extension (no C compiler) runs them, composed in
:func:`reference_surface` and :func:`reference_switching`, which the tests compare the C with.
"""

import math

import numpy as np

from emran import clib

__all__ = ["E_F", "E_G", "E_NHAT", "E_SINGULAR", "E_SURFACE", "E_UEQ", "E_UN", "HIST_ROWS",
           "LAW_ROWS", "MODEL_CODES", "cancelling_term", "equivalent_control", "in_sector",
           "measured_uncertainty", "normalised_surface", "reaching_term", "reference_surface",
           "reference_switching", "scratch", "sliding_surface", "sliding_variable", "surface",
           "switching"]

# rows of a step's block (emran.h's EMRAN_ROW_*), n values each; chi(k) is the last three
ROW_S, ROW_SIGMA, ROW_SIGMA_TILDE, ROW_N, ROW_N_HAT = 0, 1, 2, 3, 4
ROW_U_EQ, ROW_U_N, ROW_U, ROW_U_OUT, ROW_CHI = 5, 6, 7, 8, 9
LAW_ROWS = ROW_CHI + 3
# rows of the history (EMRAN_HIST_*): the previous sample's qd, f, u (applied), s, u_n
HIST_QD, HIST_F, HIST_U, HIST_S, HIST_U_N = 0, 1, 2, 3, 4
HIST_ROWS = 5
# the C library's codes (emran.h)
E_F, E_G, E_SINGULAR, E_NHAT, E_SURFACE, E_UEQ, E_UN = -15, -16, -17, -18, -19, -20, -21
MODEL_CODES = (E_F, E_G, E_SINGULAR)
"""The surface's refusals that the nominal model caused: f or g not finite, g singular."""


def in_sector(sigma_tilde_norm, rho_s):
    """Whether sigma~(k) lies in the sector of (32), the only place the estimate is used."""
    # (32) ||sigma~(k)|| <= rho_s
    return sigma_tilde_norm <= rho_s


def sliding_variable(q, qd, q_ref_now, q_ref_next, Lambda, dt):
    """s(k) of (28), shape (n,)."""
    # (28) s(k) = (I - Lambda) q_s(k) + T qdot_s(k) - q_d(k+1) + Lambda q_d(k)
    return q - Lambda @ q + dt * qd - q_ref_next + Lambda @ q_ref_now


def sliding_surface(s, s_prev, alpha):
    """sigma(k) of (29), shape (n,)."""
    # (29) sigma(k) = s(k) - alpha s(k-1)
    return s - alpha * s_prev


def normalised_surface(sigma, dt, g_norm):
    """sigma~(k) of (32) with g_norm = g_M + rho_g, shape (n,)."""
    # (32) sigma~(k) = sigma(k) / (T^2 (g_M + rho_g))
    return sigma / (dt * dt * g_norm)


def equivalent_control(q, qd, q_ref_next, q_ref_after, s, f, g, Lambda, alpha, dt):
    """u_eq(k) of (30), solved with g (never inverted), shape (n,)."""
    # (30) T^2 g u_eq = -(I - Lambda) q_s - T (2I - Lambda) qdot_s - T^2 f
    #                   - Lambda q_d(k+1) + q_d(k+2) + alpha s(k)
    rhs = (Lambda @ q - q - dt * (2.0 * qd - Lambda @ qd) - dt * dt * f
           - Lambda @ q_ref_next + q_ref_after + alpha * s)
    return np.linalg.solve(g, rhs / (dt * dt))


def reaching_term(sigma_tilde_norm, rho_s, theta):
    """u_n(k) of (31) outside the sector, per-joint Theta (PAPER-NOTES 2), shape (n,)."""
    # (31) u_n = Theta (||sigma~|| - rho_s) [1/sqrt(n), ..., 1/sqrt(n)]^T
    return theta * ((sigma_tilde_norm - rho_s) / np.sqrt(theta.size))


def cancelling_term(n_hat, g, dt):
    """u_n(k) of (31) inside the sector, corrected by a factor T (PAPER-NOTES 1), shape (n,).

    The paper prints -(T^2 g)^-1 n_hat; from (34), sigma(k+1) = T^2 g u_n + T n, so
    sigma(k+1) = 0 with n replaced by n_hat needs -(T g)^-1 n_hat.
    """
    # (31), corrected: u_n = -(T g)^-1 n_hat
    return -np.linalg.solve(g, n_hat / dt)


def measured_uncertainty(qd, qd_prev, f_prev, g_prev, u_prev, dt):
    """n(k-1) from the Euler model (25) and measurements, shape (n,) (PAPER-NOTES 6)."""
    # (25) n(k-1) = qdot_s(k) - qdot_s(k-1) - T f(k-1) - T g(k-1) u(k-1)
    return qd - qd_prev - dt * (f_prev + g_prev @ u_prev)


def scratch(n_joints: int) -> np.ndarray:
    """The scratch buffer of :func:`surface` and :func:`switching` for n joints (emran.h's
    ``EMRAN_LAW_SCRATCH``)."""
    return np.empty(n_joints * n_joints + 3 * n_joints)


def reference_surface(q, qd, q_ref, f, g, history, g_prev, started, Lambda, alpha, dt, g_norm,
                      out, scratch):
    """:func:`surface` from the per-formula functions above (numpy)."""
    if not np.isfinite(f).all():
        return E_F, 0.0
    if not np.isfinite(g).all():
        return E_G, 0.0
    with np.errstate(all="ignore"):  # an overflow is the code below, not a warning
        s = sliding_variable(q, qd, q_ref[0], q_ref[1], Lambda, dt)
        if not np.isfinite(s).all():  # this sample's own terms first, as the C
            return E_SURFACE, 0.0
        try:
            u_eq = equivalent_control(q, qd, q_ref[1], q_ref[2], s, f, g, Lambda, alpha, dt)
        except np.linalg.LinAlgError:
            return E_SINGULAR, 0.0
        if not np.isfinite(u_eq).all():
            return E_UEQ, 0.0
        sigma = sliding_surface(s, history[HIST_S] if started else s, alpha)
        n_meas = (measured_uncertainty(qd, history[HIST_QD], history[HIST_F], g_prev,
                                           history[HIST_U], dt) if started else np.zeros_like(q))
        out[ROW_S], out[ROW_SIGMA], out[ROW_N], out[ROW_U_EQ] = s, sigma, n_meas, u_eq
        out[ROW_SIGMA_TILDE] = normalised_surface(sigma, dt, g_norm)
    out[ROW_CHI] = q  # (33) chi(k) = [q_s(k), u_n(k-1), n(k-1)]
    out[ROW_CHI + 1] = history[HIST_U_N] if started else 0.0
    out[ROW_CHI + 2] = n_meas
    if not np.isfinite(out[[ROW_SIGMA, ROW_SIGMA_TILDE, ROW_N]]).all():
        return E_SURFACE, 0.0
    return 0, math.hypot(*out[ROW_SIGMA_TILDE])  # hypot: no overflow in the squares


def reference_switching(qd, f, g, n_hat, inside, norm, rho_s, theta, outside_paper, dt, limit,
                        out, history, g_prev, scratch):
    """:func:`switching` from the per-formula functions above (numpy)."""
    if not np.isfinite(n_hat).all():
        return E_NHAT, False
    with np.errstate(all="ignore"):
        if inside:
            u_n = cancelling_term(n_hat, g, dt)
        elif outside_paper:
            u_n = reaching_term(norm, rho_s, theta)
        else:
            u_n = np.zeros_like(qd)
        if not np.isfinite(u_n).all():
            return E_UN, False
        raw = out[ROW_U_EQ] + u_n
    u = np.clip(raw, -limit, limit)
    out[ROW_N_HAT], out[ROW_U_N], out[ROW_U], out[ROW_U_OUT] = n_hat, u_n, u, u
    history[HIST_QD], history[HIST_F], history[HIST_U] = qd, f, u
    history[HIST_S], history[HIST_U_N] = out[ROW_S], u_n
    g_prev[...] = g
    return 0, bool((u != raw).any())


_C = clib.extension()
surface = _C.law_surface if _C is not None else reference_surface
switching = _C.law_switching if _C is not None else reference_switching
