"""numba-compiled hot path: one call per ``predict_one`` / ``learn_one``.

The same maths as the pure functions of ``rbf``, ``growth``, ``pruning`` and ``kalman``
(tested against them on random streams), written as loops over the flat state buffers of
``_state`` so that a step needs no Python objects. Equation numbers as in those modules.
"""

import math

import numpy as np
from numba import njit

from emran.network._state import (
    C_ADAPTIVE,
    C_LETA,
    C_LMS,
    C_LV,
    C_M,
    C_N,
    C_PRUNING,
    C_RMS,
    C_SCHEDULE,
    C_WINNER,
    C_XI,
    CAPACITY,
    CFG_F,
    D_DECAY,
    D_MAX,
    D_MIN,
    DELTA,
    E1,
    E2,
    E3,
    GAMMA,
    LR,
    N_ERRORS,
    N_NEURONS,
    N_Q,
    N_R,
    N_SEEN,
    OFF_BIAS,
    OFF_CENTERS,
    OFF_COUNTS,
    OFF_ERR,
    OFF_P0,
    OFF_PB,
    OFF_PF,
    OFF_Q,
    OFF_R,
    OFF_WEIGHTS,
    OFF_WIDTHS,
    P0,
    Q_FLOOR,
    R_FLOOR,
    W_FLOOR,
)


@njit(cache=True)
def _all_finite(a):
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def _scaled(x, cfg_f):
    xs = np.empty(x.shape[0])
    for j in range(x.shape[0]):
        xs[j] = x[j] / cfg_f[CFG_F + j]
    return xs


@njit(cache=True)
def _forward(xs, fs, ist, n, L, phi, d2, y_hat):
    """(1), (3): y_hat, and phi_z, d_z^2 of every neuron."""
    m = xs.shape[0]
    ob, ow, oc, os = ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS]
    for i in range(n):
        y_hat[i] = fs[ob + i]
    for z in range(L):
        s = 0.0
        for j in range(m):
            t = xs[j] - fs[oc + z * m + j]
            s += t * t
        d2[z] = s
        beta = fs[os + z]
        p = math.exp(-s / (beta * beta))  # (3)
        phi[z] = p
        for i in range(n):
            y_hat[i] += p * fs[ow + z * n + i]  # (1)


@njit(cache=True)
def predict(x, fs, ist, cfg_f, out):
    """y_hat of (1) into ``out``; False (and nothing written) if x is not finite."""
    if not _all_finite(x):
        return False
    L = ist[N_NEURONS]
    _forward(_scaled(x, cfg_f), fs, ist, out.shape[0], L, np.empty(L), np.empty(L), out)
    return True


@njit(cache=True)
def _gather(xs, r, fs, ist, cfg_i, L, phi, d2):
    """(w, P+, H, neurons) of this step's parameters: (17) winner only, (10) otherwise."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    if cfg_i[C_WINNER]:
        neurons = np.empty(1 if r >= 0 else 0, dtype=np.int64)
        if r >= 0:
            neurons[0] = r
    else:
        neurons = np.arange(L)
    nu = n + neurons.shape[0] * b
    w = np.empty(nu)
    H = np.zeros((nu, n))
    P = np.zeros((nu, nu))
    ob, ow, oc, os = ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS]
    for i in range(n):
        w[i] = fs[ob + i]
        H[i, i] = 1.0  # dy/dlambda_0 = I
    for jz in range(neurons.shape[0]):
        z = neurons[jz]
        row = n + jz * b
        beta, p = fs[os + z], phi[z]
        for i in range(n):
            w[row + i] = fs[ow + z * n + i]
            H[row + i, i] = p  # dy/dlambda_z = phi_z I
        for j in range(m):
            w[row + n + j] = fs[oc + z * m + j]
            coef = 2.0 * p / (beta * beta) * (xs[j] - fs[oc + z * m + j])
            for i in range(n):
                H[row + n + j, i] = coef * fs[ow + z * n + i]  # dy/dc_z
        w[row + n + m] = beta
        for i in range(n):
            H[row + n + m, i] = fs[ow + z * n + i] * (2.0 * p * d2[z] / beta**3)  # dy/dbeta_z
    if cfg_i[C_WINNER]:
        o0 = ist[OFF_P0]
        for i in range(n):
            for k in range(n):
                P[i, k] = fs[o0 + i * n + k]
        if r >= 0:  # P* = blockdiag(P_lambda0, P_r), PAPER-NOTES 13
            o1 = ist[OFF_PB] + r * b * b
            for i in range(b):
                for k in range(b):
                    P[n + i, n + k] = fs[o1 + i * b + k]
    else:
        of, stride = ist[OFF_PF], n + ist[CAPACITY] * b
        for i in range(nu):
            for k in range(nu):
                P[i, k] = fs[of + i * stride + k]
    return w, P, H, neurons


@njit(cache=True)
def _scatter(w, P, neurons, fs, ist, cfg_f, cfg_i, write_P):
    """Write the updated (sub)vector back (widths floored) and, if asked, its covariance."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    ob, ow, oc, os = ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS]
    for i in range(n):
        fs[ob + i] = w[i]
    for jz in range(neurons.shape[0]):
        z, row = neurons[jz], n + jz * b
        for i in range(n):
            fs[ow + z * n + i] = w[row + i]
        for j in range(m):
            fs[oc + z * m + j] = w[row + n + j]
        fs[os + z] = max(w[row + n + m], cfg_f[W_FLOOR])
    if not write_P:
        return
    nu = w.shape[0]
    if cfg_i[C_WINNER]:
        o0 = ist[OFF_P0]
        for i in range(n):
            for k in range(n):
                fs[o0 + i * n + k] = P[i, k]  # cross terms dropped, PAPER-NOTES 13
        if neurons.shape[0] == 1:
            o1 = ist[OFF_PB] + neurons[0] * b * b
            for i in range(b):
                for k in range(b):
                    fs[o1 + i * b + k] = P[n + i, n + k]
    else:
        of, stride = ist[OFF_PF], n + ist[CAPACITY] * b
        for i in range(nu):
            for k in range(nu):
                fs[of + i * stride + k] = P[i, k]


@njit(cache=True)
def _ring_mean(fs, start, rows, cols, c):
    s = 0.0
    for j in range(rows):
        s += fs[start + j * cols + c]
    return s / rows


@njit(cache=True)
def _ekf(xs, e, r, fs, ist, cfg_f, cfg_i, L, phi, d2):
    """(A)EKF step in predict/update form (PAPER-NOTES 5), see ``kalman``."""
    n = cfg_i[C_N]
    w, P, H, neurons = _gather(xs, r, fs, ist, cfg_i, L, phi, d2)
    nu = w.shape[0]
    lv, leta = cfg_i[C_LV], cfg_i[C_LETA]
    orr, oq = ist[OFF_R], ist[OFF_Q]
    q = _ring_mean(fs, oq, leta, 1, 0)  # this step's q: last step's window mean
    Pm = P.copy()
    for j in range(nu):
        Pm[j, j] += q  # P- = P+ + q I
    U = np.zeros((nu, n))  # P- H
    for j in range(nu):
        for k in range(nu):
            pjk = Pm[j, k]
            for i in range(n):
                U[j, i] += pjk * H[k, i]
    if cfg_i[C_ADAPTIVE]:
        slot = ist[N_R] % lv
        for i in range(n):
            hph = 0.0
            for j in range(nu):
                hph += H[j, i] * U[j, i]
            fs[orr + slot * n + i] = max(e[i] * e[i] - hph, cfg_f[R_FLOOR])  # (21) one-stage
        ist[N_R] += 1
    R = np.empty(n)
    for i in range(n):
        R[i] = _ring_mean(fs, orr, lv, n, i)  # (21) window mean
    if cfg_i[C_ADAPTIVE]:
        qsum = 0.0
        for i in range(n):
            hph, hh = 0.0, 0.0
            for j in range(nu):
                t = 0.0
                for k in range(nu):
                    t += P[j, k] * H[k, i]
                hph += H[j, i] * t  # H_i^T P+ H_i
                hh += H[j, i] * H[j, i]
            qsum += max((e[i] * e[i] - hph - R[i]) / hh, cfg_f[Q_FLOOR])  # (20) one-stage
        fs[oq + ist[N_Q] % leta] = qsum / n
        ist[N_Q] += 1
    S = np.empty((n, n))  # (12) S = R + H^T P- H
    for i in range(n):
        for k in range(n):
            s = R[i] if i == k else 0.0
            for j in range(nu):
                s += H[j, i] * U[j, k]
            S[i, k] = s
    Lc = np.zeros((n, n))  # S = Lc Lc^T
    for j in range(n):
        s = S[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        if not s > 0.0:
            raise ArithmeticError("innovation covariance S is not positive definite")
        Lc[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = S[i, j]
            for k in range(j):
                t -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = t / Lc[j, j]
    V = np.empty((n, nu))  # Lc^-1 (P- H)^T
    a = np.empty(n)  # Lc^-1 e
    for i in range(n):
        t = e[i]
        for k in range(i):
            t -= Lc[i, k] * a[k]
        a[i] = t / Lc[i, i]
        for j in range(nu):
            t = U[j, i]
            for k in range(i):
                t -= Lc[i, k] * V[k, j]
            V[i, j] = t / Lc[i, i]
    for j in range(nu):
        t = 0.0
        for i in range(n):
            t += V[i, j] * a[i]
        w[j] += t  # (11) w += K e
    for j in range(nu):
        for k in range(j, nu):
            t = 0.0
            for i in range(n):
                t += V[i, j] * V[i, k]
            P[j, k] = Pm[j, k] - t  # (13) P+ = P- - P- H S^-1 H^T P-, kept symmetric
            P[k, j] = P[j, k]
    _scatter(w, P, neurons, fs, ist, cfg_f, cfg_i, True)


@njit(cache=True)
def _lms(xs, e, r, fs, ist, cfg_f, cfg_i, L, phi, d2):
    """Platt's LMS step w += alpha H e, widths fixed."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    w, P, H, neurons = _gather(xs, r, fs, ist, cfg_i, L, phi, d2)
    for jz in range(neurons.shape[0]):
        for i in range(n):
            H[n + jz * b + n + m, i] = 0.0
    for j in range(w.shape[0]):
        t = 0.0
        for i in range(n):
            t += H[j, i] * e[i]
        w[j] += cfg_f[LR] * t
    _scatter(w, P, neurons, fs, ist, cfg_f, cfg_i, False)


@njit(cache=True)
def _grow(xs, e, r, d, E3, fs, ist, cfg_f, cfg_i, L):
    """Allocate neuron L by (7)-(9) and enlarge P by (14)."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    ow, oc, os = ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS]
    reach = d if r >= 0 else E3  # first neuron: gamma E3, PAPER-NOTES 7
    for i in range(n):
        fs[ow + L * n + i] = e[i]  # (7)
    for j in range(m):
        fs[oc + L * m + j] = xs[j]  # (8)
    fs[os + L] = max(cfg_f[GAMMA] * reach, cfg_f[W_FLOOR])  # (9)
    ist[ist[OFF_COUNTS] + L] = 0
    if cfg_i[C_WINNER]:
        o1 = ist[OFF_PB] + L * b * b
        for i in range(b):
            for k in range(b):
                fs[o1 + i * b + k] = cfg_f[P0] if i == k else 0.0  # (14), own block
    else:
        of, stride, nu = ist[OFF_PF], n + ist[CAPACITY] * b, n + L * b
        for i in range(nu + b):
            for k in range(nu, nu + b):
                v = cfg_f[P0] if i == k else 0.0  # (14)
                fs[of + i * stride + k] = v
                fs[of + k * stride + i] = v
    ist[N_NEURONS] = L + 1


@njit(cache=True)
def _prune(xs, fs, ist, cfg_f, cfg_i):
    """(15) and the consecutive-low counters; removes neurons low for xi observations."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    L = ist[N_NEURONS]
    if L == 0:
        return 0
    phi, d2 = np.empty(L), np.empty(L)
    _forward(xs, fs, ist, n, L, phi, d2, np.empty(n))
    ow, oc, os, ocnt = ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS], ist[OFF_COUNTS]
    peak = np.zeros(n)
    for z in range(L):
        for i in range(n):
            peak[i] = max(peak[i], abs(fs[ow + z * n + i] * phi[z]))  # |o_zi| of (2)
    gone = 0
    for z in range(L):
        low = True
        for i in range(n):
            o = abs(fs[ow + z * n + i] * phi[z])
            val = o / peak[i] if peak[i] > 0.0 else 0.0  # (15), PAPER-NOTES 3
            if not val < cfg_f[DELTA]:
                low = False
        ist[ocnt + z] = ist[ocnt + z] + 1 if low else 0
        if ist[ocnt + z] >= cfg_i[C_XI]:
            gone += 1
    if gone == 0:
        return 0
    winner = cfg_i[C_WINNER]
    stride = n + ist[CAPACITY] * b
    keep = np.empty(n + (L - gone) * b, dtype=np.int64)  # kept positions in w of (10)
    for i in range(n):
        keep[i] = i
    dst = 0
    for z in range(L):
        if ist[ocnt + z] >= cfg_i[C_XI]:
            continue
        for i in range(b):
            keep[n + dst * b + i] = n + z * b + i
        if dst != z:
            for i in range(n):
                fs[ow + dst * n + i] = fs[ow + z * n + i]
            for j in range(m):
                fs[oc + dst * m + j] = fs[oc + z * m + j]
            fs[os + dst] = fs[os + z]
            ist[ocnt + dst] = ist[ocnt + z]
            if winner:
                src, tgt = ist[OFF_PB] + z * b * b, ist[OFF_PB] + dst * b * b
                for i in range(b * b):
                    fs[tgt + i] = fs[src + i]
        dst += 1
    if not winner:  # in place: keep is increasing, so no entry is read after it is written
        of = ist[OFF_PF]
        for i in range(keep.shape[0]):
            for k in range(keep.shape[0]):
                fs[of + i * stride + k] = fs[of + keep[i] * stride + keep[k]]
    ist[N_NEURONS] = L - gone
    return gone


@njit(cache=True)
def learn(x, y, fs, ist, cfg_f, cfg_i, out):
    """One observation; ``out`` receives [y_hat, e]. Returns grew + 2 * pruned, or -1 / -2
    (nothing changed) when x / y is not finite."""
    if not _all_finite(x):
        return -1
    if not _all_finite(y):
        return -2
    n = cfg_i[C_N]
    L = ist[N_NEURONS]
    xs = _scaled(x, cfg_f)
    phi, d2 = np.empty(L), np.empty(L)
    y_hat = out[:n]
    e = out[n:]
    _forward(xs, fs, ist, n, L, phi, d2, y_hat)  # (1)
    e2 = 0.0
    for i in range(n):
        e[i] = y[i] - y_hat[i]
        e2 += e[i] * e[i]
    M, oe = cfg_i[C_RMS], ist[OFF_ERR]
    fs[oe + ist[N_ERRORS] % M] = e2
    ist[N_ERRORS] += 1
    cnt = min(ist[N_ERRORS], M)
    s = 0.0
    for j in range(cnt):
        s += fs[oe + j]
    e_rms = math.sqrt(s / cnt)  # (5)
    r, best = -1, np.inf
    for z in range(L):
        if d2[z] < best:
            r, best = z, d2[z]
    d = math.sqrt(best) if r >= 0 else np.inf  # (6), r is also the winner
    k = ist[N_SEEN]
    if cfg_i[C_SCHEDULE]:
        E3k = max(cfg_f[D_MAX] * cfg_f[D_DECAY] ** float(k), cfg_f[D_MIN])
    else:
        E3k = cfg_f[E3]
    ist[N_SEEN] = k + 1
    grew = L < ist[CAPACITY] and math.sqrt(e2) > cfg_f[E1] and e_rms > cfg_f[E2] and d > E3k
    if grew:
        _grow(xs, e, r, d, E3k, fs, ist, cfg_f, cfg_i, L)  # (4)-(9), (14)
    elif cfg_i[C_LMS]:
        _lms(xs, e, r, fs, ist, cfg_f, cfg_i, L, phi, d2)
    else:
        _ekf(xs, e, r, fs, ist, cfg_f, cfg_i, L, phi, d2)  # (11)-(13) or (16)-(19)
    pruned = _prune(xs, fs, ist, cfg_f, cfg_i) if cfg_i[C_PRUNING] else 0
    return (1 if grew else 0) + 2 * pruned
