"""numba-compiled hot path: one call per ``predict_one`` / ``learn_one``.

The same maths as the pure functions of ``rbf``, ``growth``, ``pruning`` and ``kalman``
(tested against them on random streams), written as loops over views of the flat state
buffers of ``_state``; temporaries live in the buffer's scratch area, so a step allocates
nothing. The helpers of the step are inlined into the two entry points (numba IR inlining,
same arithmetic; measured ~0.5 us a step faster than separate calls, at a longer first
compile). Equation numbers as in those modules.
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
    CFG_I,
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
    OFF_CFGF,
    OFF_CFGI,
    OFF_COUNTS,
    OFF_ERR,
    OFF_P0,
    OFF_PB,
    OFF_PF,
    OFF_Q,
    OFF_R,
    OFF_WEIGHTS,
    OFF_WIDTHS,
    OFF_WORK,
    P0,
    Q_FLOOR,
    R_FLOOR,
    W_FLOOR,
)


@njit(cache=True, error_model="numpy", inline="always")
def _all_finite(a):
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _net(fs, ist, n, m):
    """Views (bias, weights, centers, widths) over the whole capacity."""
    C = ist[CAPACITY]
    ob, ow, oc, os = ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS]
    return (fs[ob : ob + n], fs[ow : ow + C * n].reshape((C, n)),
            fs[oc : oc + C * m].reshape((C, m)), fs[os : os + C])


@njit(cache=True, error_model="numpy", inline="always")
def _activation(xs, center, width):
    """(phi_z, d_z^2) of (3)."""
    s = 0.0
    for j in range(xs.shape[0]):
        t = xs[j] - center[j]
        s += t * t
    return math.exp(-s / (width * width)), s  # (3)


@njit(cache=True, error_model="numpy", inline="always")
def _forward(xs, bias, W, Cn, S, L, phi, d2, y_hat):
    """(1): y_hat, and phi_z, d_z^2 of every neuron."""
    for z in range(L):
        phi[z], d2[z] = _activation(xs, Cn[z], S[z])
    for i in range(bias.shape[0]):
        t = bias[i]  # a local sum: numba cannot rule out that y_hat aliases W
        for z in range(L):
            t += phi[z] * W[z, i]  # (1)
        y_hat[i] = t


@njit(cache=True, error_model="numpy")
def predict(x, fs, ist, out):
    """y_hat of (1) into ``out``; False (and nothing written) if x is not finite."""
    if not _all_finite(x):
        return False
    # flat offsets, not the 2-D views of _net: a reshape costs about as much as this loop
    n, m, L = out.shape[0], x.shape[0], ist[N_NEURONS]
    ob, ow, oc, os, sc = (ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS],
                          ist[OFF_CFGF] + CFG_F)
    for i in range(n):
        out[i] = fs[ob + i]
    for z in range(L):
        s = 0.0
        for j in range(m):
            t = x[j] / fs[sc + j] - fs[oc + z * m + j]
            s += t * t
        beta = fs[os + z]
        p = math.exp(-s / (beta * beta))  # (3)
        for i in range(n):
            out[i] += p * fs[ow + z * n + i]  # (1)
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _ekf(xs, e, z0, nz, fs, ist, cfg_f, cfg_i, net, phi, d2, work):
    """(A)EKF step in predict/update form (PAPER-NOTES 5) on neurons z0 .. z0+nz-1 and
    lambda_0; ``work`` is scratch. LMS instead when the config says so."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    nu = n + nz * b
    bias, W, Cn, S = net
    o = 0
    w = work[o : o + nu]
    o += nu
    H = work[o : o + nu * n].reshape((nu, n))
    o += nu * n
    H[:, :] = 0.0
    for i in range(n):
        w[i] = bias[i]
        H[i, i] = 1.0  # dy/dlambda_0 = I
    for jz in range(nz):
        z, row = z0 + jz, n + jz * b
        beta, p = S[z], phi[z]
        for i in range(n):
            w[row + i] = W[z, i]
            H[row + i, i] = p  # dy/dlambda_z = phi_z I
        for j in range(m):
            w[row + n + j] = Cn[z, j]
            coef = 2.0 * p / (beta * beta) * (xs[j] - Cn[z, j])
            for i in range(n):
                H[row + n + j, i] = coef * W[z, i]  # dy/dc_z
        w[row + n + m] = beta
        for i in range(n):
            H[row + n + m, i] = W[z, i] * (2.0 * p * d2[z] / beta**3)  # dy/dbeta_z
    if cfg_i[C_LMS]:
        for jz in range(nz):
            for i in range(n):
                H[n + jz * b + n + m, i] = 0.0  # Platt's RAN keeps the widths fixed
        for j in range(nu):
            t = 0.0
            for i in range(n):
                t += H[j, i] * e[i]
            w[j] += cfg_f[LR] * t  # LMS: w += alpha H e
    else:
        P = work[o : o + nu * nu].reshape((nu, nu))  # contiguous copy of this step's P+
        o += nu * nu
        if cfg_i[C_WINNER]:  # P* = blockdiag(P_lambda0, P_r), PAPER-NOTES 13
            P[:, :] = 0.0
            _copy_block(fs, ist[OFF_P0], n, P, 0, True)
            if nz == 1:
                _copy_block(fs, ist[OFF_PB] + z0 * b * b, b, P, n, True)
        else:
            _copy_full(fs, ist[OFF_PF], n + ist[CAPACITY] * b, P, True)
        o = _filter(w, P, H, e, fs, ist, cfg_f, cfg_i, work, o)
        if cfg_i[C_WINNER]:
            _copy_block(fs, ist[OFF_P0], n, P, 0, False)  # cross terms dropped, PAPER-NOTES 13
            if nz == 1:
                _copy_block(fs, ist[OFF_PB] + z0 * b * b, b, P, n, False)
        else:
            _copy_full(fs, ist[OFF_PF], n + ist[CAPACITY] * b, P, False)
    for i in range(n):
        bias[i] = w[i]
    for jz in range(nz):
        z, row = z0 + jz, n + jz * b
        for i in range(n):
            W[z, i] = w[row + i]
        for j in range(m):
            Cn[z, j] = w[row + n + j]
        S[z] = max(w[row + n + m], cfg_f[W_FLOOR])


@njit(cache=True, error_model="numpy", inline="always")
def _copy_block(fs, start, size, P, at, into_P):
    """Copy a (size, size) block stored at fs[start:] into P[at:, at:] (or back)."""
    for i in range(size):
        for k in range(size):
            if into_P:
                P[at + i, at + k] = fs[start + i * size + k]
            else:
                fs[start + i * size + k] = P[at + i, at + k]


@njit(cache=True, error_model="numpy", inline="always")
def _copy_full(fs, start, stride, P, into_P):
    """Copy the leading (nu, nu) part of the full P stored with row stride ``stride``."""
    nu = P.shape[0]
    for i in range(nu):
        for k in range(nu):
            if into_P:
                P[i, k] = fs[start + i * stride + k]
            else:
                fs[start + i * stride + k] = P[i, k]


@njit(cache=True, error_model="numpy", inline="always")
def _ring_mean(ring):
    s = 0.0
    for v in ring:
        s += v
    return s / ring.shape[0]


@njit(cache=True, error_model="numpy", inline="always")
def _filter(w, P, H, e, fs, ist, cfg_f, cfg_i, work, o):
    """In place: w += K e, P <- P+ from the posterior P of the last step (see ``kalman``)."""
    nu, n = H.shape
    lv, leta = cfg_i[C_LV], cfg_i[C_LETA]
    r_ring = fs[ist[OFF_R] : ist[OFF_R] + lv * n].reshape((lv, n))
    q_ring = fs[ist[OFF_Q] : ist[OFF_Q] + leta]
    q = _ring_mean(q_ring)  # this step's q: last step's window mean
    U = work[o : o + nu * n].reshape((nu, n))  # P+ H, then P- H = P+ H + q H
    o += nu * n
    for j in range(nu):
        for i in range(n):
            # a local sum: U shares ``work`` with H, so accumulating in U[j, i] would make
            # every term wait for the previous store
            t = 0.0
            for k in range(nu):
                t += P[j, k] * H[k, i]
            U[j, i] = t
    R = work[o : o + n]
    o += n
    if cfg_i[C_ADAPTIVE]:
        slot = ist[N_R] % lv
        for i in range(n):
            hph, hh = 0.0, 0.0
            for j in range(nu):
                hph += H[j, i] * U[j, i]
                hh += H[j, i] * H[j, i]
            R[i] = hph  # H_i^T P+ H_i, kept for (20)
            # (21) one-stage r_hat_i = max(e_i^2 - H_i^T P- H_i, floor)
            r_ring[slot, i] = max(e[i] * e[i] - (hph + q * hh), cfg_f[R_FLOOR])
        ist[N_R] += 1
    qsum = 0.0
    for i in range(n):
        hph = R[i]
        s, hh = 0.0, 0.0
        for j in range(lv):
            s += r_ring[j, i]
        R[i] = s / lv  # (21) window mean
        if cfg_i[C_ADAPTIVE]:
            for j in range(nu):
                hh += H[j, i] * H[j, i]
            qsum += max((e[i] * e[i] - hph - R[i]) / hh, cfg_f[Q_FLOOR])  # (20) one-stage
    if cfg_i[C_ADAPTIVE]:
        q_ring[ist[N_Q] % leta] = qsum / n  # the q of the next step
        ist[N_Q] += 1
    for j in range(nu):
        for i in range(n):
            U[j, i] += q * H[j, i]  # P- H with P- = P+ + q I
    Sm = work[o : o + n * n].reshape((n, n))  # (12) S = R + H^T P- H
    o += n * n
    for i in range(n):
        for k in range(n):
            s = R[i] if i == k else 0.0
            for j in range(nu):
                s += H[j, i] * U[j, k]
            Sm[i, k] = s
    Lc = work[o : o + n * n].reshape((n, n))  # S = Lc Lc^T
    o += n * n
    for j in range(n):
        s = Sm[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        if not s > 0.0:
            raise ArithmeticError("innovation covariance S is not positive definite")
        Lc[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = Sm[i, j]
            for k in range(j):
                t -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = t / Lc[j, j]
    V = work[o : o + n * nu].reshape((n, nu))  # Lc^-1 (P- H)^T
    o += n * nu
    a = work[o : o + n]  # Lc^-1 e
    o += n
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
        w[j] += t  # (11) w += K e with K = P- H S^-1 = V^T Lc^-1
    for j in range(nu):
        for k in range(j, nu):
            t = 0.0
            for i in range(n):
                t += V[i, j] * V[i, k]
            pjk = P[j, k] + (q if j == k else 0.0) - t  # (13) P+ = P- - P- H S^-1 H^T P-
            P[j, k] = pjk
            P[k, j] = pjk  # symmetric by construction
    return o


@njit(cache=True, error_model="numpy")
def _grow(xs, e, reach, fs, ist, cfg_f, cfg_i, net, L):
    """Allocate neuron L by (7)-(9) and enlarge P by (14)."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    bias, W, Cn, S = net
    for i in range(n):
        W[L, i] = e[i]  # (7)
    for j in range(m):
        Cn[L, j] = xs[j]  # (8)
    S[L] = max(cfg_f[GAMMA] * reach, cfg_f[W_FLOOR])  # (9)
    ist[ist[OFF_COUNTS] + L] = 0
    if cfg_i[C_WINNER]:
        o1 = ist[OFF_PB] + L * b * b
        Pz = fs[o1 : o1 + b * b].reshape((b, b))
        Pz[:, :] = 0.0
        for i in range(b):
            Pz[i, i] = cfg_f[P0]  # (14), the neuron's own block
    else:
        NU, nu = n + ist[CAPACITY] * b, n + L * b
        P = fs[ist[OFF_PF] : ist[OFF_PF] + NU * NU].reshape((NU, NU))
        P[: nu + b, nu : nu + b] = 0.0
        P[nu : nu + b, : nu + b] = 0.0
        for i in range(nu, nu + b):
            P[i, i] = cfg_f[P0]  # (14)
    ist[N_NEURONS] = L + 1


@njit(cache=True, error_model="numpy", inline="always")
def _prune(fs, ist, cfg_f, cfg_i, net, phi, peak):
    """(15) and the consecutive-low counters; removes neurons low for xi observations."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    b = n + m + 1
    L = ist[N_NEURONS]
    bias, W, Cn, S = net
    counts = ist[ist[OFF_COUNTS] : ist[OFF_COUNTS] + L]
    for i in range(n):
        t = 0.0
        for z in range(L):
            t = max(t, abs(W[z, i] * phi[z]))  # |o_zi| of (2)
        peak[i] = t
    gone = 0
    for z in range(L):
        low = True
        for i in range(n):
            val = abs(W[z, i] * phi[z]) / peak[i] if peak[i] > 0.0 else 0.0  # (15)
            if not val < cfg_f[DELTA]:
                low = False
        counts[z] = counts[z] + 1 if low else 0
        if counts[z] >= cfg_i[C_XI]:
            gone += 1
    if gone == 0:
        return 0
    winner = cfg_i[C_WINNER]
    keep = np.empty(n + (L - gone) * b, dtype=np.int64)  # kept positions in w of (10)
    for i in range(n):
        keep[i] = i
    dst = 0
    for z in range(L):
        if counts[z] >= cfg_i[C_XI]:
            continue
        for i in range(b):
            keep[n + dst * b + i] = n + z * b + i
        if dst != z:
            for i in range(n):
                W[dst, i] = W[z, i]
            for j in range(m):
                Cn[dst, j] = Cn[z, j]
            S[dst], counts[dst] = S[z], counts[z]
            if winner:
                src, tgt = ist[OFF_PB] + z * b * b, ist[OFF_PB] + dst * b * b
                for i in range(b * b):
                    fs[tgt + i] = fs[src + i]
        dst += 1
    if not winner:  # in place: keep is increasing, so no entry is read after it is written
        NU = n + ist[CAPACITY] * b
        P = fs[ist[OFF_PF] : ist[OFF_PF] + NU * NU].reshape((NU, NU))
        for i in range(keep.shape[0]):
            for k in range(keep.shape[0]):
                P[i, k] = P[keep[i], keep[k]]
    ist[N_NEURONS] = L - gone
    return gone


@njit(cache=True, error_model="numpy")
def learn(x, y, fs, ist, out):
    """One observation; ``out`` (2, n) receives the rows y_hat, e. Returns
    grew + 2 pruned + 2^32 L, or -1 / -2 (nothing changed) when x / y is not finite."""
    if not _all_finite(x):
        return -1
    if not _all_finite(y):
        return -2
    cfg_i = ist[ist[OFF_CFGI] : ist[OFF_CFGI] + CFG_I]
    cfg_f = fs[ist[OFF_CFGF] : ist[OFF_CFGF] + CFG_F + x.shape[0]]
    n, m = cfg_i[C_N], cfg_i[C_M]
    L, C = ist[N_NEURONS], ist[CAPACITY]
    o = ist[OFF_WORK]
    xs = fs[o : o + m]
    phi = fs[o + m : o + m + C]
    d2 = fs[o + m + C : o + m + 2 * C]
    peak = fs[o + m + 2 * C : o + m + 2 * C + n]
    work = fs[o + m + 2 * C + n :]
    for j in range(m):
        xs[j] = x[j] / cfg_f[CFG_F + j]
    net = _net(fs, ist, n, m)
    bias, W, Cn, S = net
    y_hat = out[0]
    e = out[1]
    _forward(xs, bias, W, Cn, S, L, phi, d2, y_hat)  # (1)
    e2 = 0.0
    for i in range(n):
        e[i] = y[i] - y_hat[i]
        e2 += e[i] * e[i]
    M, oe = cfg_i[C_RMS], ist[OFF_ERR]
    fs[oe + ist[N_ERRORS] % M] = e2
    ist[N_ERRORS] += 1
    cnt = min(ist[N_ERRORS], M)
    e_rms = math.sqrt(_ring_mean(fs[oe : oe + cnt]))  # (5)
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
    grew = L < C and math.sqrt(e2) > cfg_f[E1] and e_rms > cfg_f[E2] and d > E3k
    if grew:
        _grow(xs, e, d if r >= 0 else E3k, fs, ist, cfg_f, cfg_i, net, L)  # (4)-(9), (14)
        z0, nz = L, 1  # the only neuron whose activation changed
    elif cfg_i[C_WINNER]:
        z0, nz = max(r, 0), 1 if r >= 0 else 0
        _ekf(xs, e, z0, nz, fs, ist, cfg_f, cfg_i, net, phi, d2, work)  # (16)-(19)
    else:
        z0, nz = 0, L
        _ekf(xs, e, z0, nz, fs, ist, cfg_f, cfg_i, net, phi, d2, work)  # (11)-(13)
    pruned = 0
    if cfg_i[C_PRUNING] and ist[N_NEURONS] > 0:
        for z in range(z0, z0 + nz):  # the others' parameters, hence phi_z, did not change
            phi[z], d2[z] = _activation(xs, Cn[z], S[z])
        pruned = _prune(fs, ist, cfg_f, cfg_i, net, phi, peak)
    return (1 if grew else 0) + 2 * pruned + (ist[N_NEURONS] << 32)
