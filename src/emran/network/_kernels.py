"""numba-compiled hot path: one call per ``predict_one`` / ``learn_one``.

The same maths as the pure functions of ``rbf``, ``growth``, ``pruning`` and ``kalman``
(tested against them on random streams), written as loops over views of the flat state
buffers of ``_state``; temporaries live in the buffer's scratch area, so a step allocates
nothing. The helpers of the step are inlined into the two entry points (numba IR inlining,
same arithmetic; measured ~0.5 us a step faster than separate calls, at a longer first
compile). Equation numbers as in those modules.

Every kernel is compiled without numba's reference-counting runtime (``_nrt=False``): a view
of the buffers (``fs[a:b]``, ``_matrix``) otherwise increments and decrements its parent's
reference count, an atomic operation in a runtime call, some hundred times a step - most of a
12-neuron step's time (BENCHMARKS.md "Learner speed"). The views are borrowed from buffers the
caller holds for the whole call, and no kernel allocates (scratch lives in the work area), so
no count is needed. ``_nrt`` is numba's option of that name (numba/core/options.py); a numba
without it fails at import, not silently.
"""

import math

import numpy as np
from numba import config as numba_config
from numba import njit, types
from numba.core import cgutils
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from emran.network._state import (
    C_ADAPTIVE,
    C_GATED,
    C_JOINT,
    C_LETA,
    C_LMS,
    C_LV,
    C_M,
    C_N,
    C_PATIENCE,
    C_PRUNING,
    C_RELATIVE,
    C_RMS,
    C_SCHEDULE,
    C_TAIL_BLOCKS,
    C_VB,
    C_WINNER,
    C_XI,
    CAPACITY,
    CFG_F,
    CFG_I,
    D_DECAY,
    D_MAX,
    D_MIN,
    DELTA,
    DRIFT_GAIN,
    DRIFT_SMOOTH,
    E1,
    E2,
    E3,
    GAMMA,
    GATE,
    LR,
    N_ERRORS,
    N_GATE_RUN,
    N_GATED,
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
    OFF_STATS,
    OFF_VB,
    OFF_WEIGHTS,
    OFF_WIDTHS,
    OFF_WORK,
    P0,
    Q_FLOOR,
    Q_MAX,
    Q_MIN,
    Q_RATIO,
    R_FLOOR,
    RHO_V,
    STATS_WEIGHT,
    VB_ITERATIONS,
    W_FLOOR,
)


@intrinsic
def _matrix(typingctx, a, rows, cols):
    """The 1-D C-contiguous ``a`` seen as a (rows, cols) C-contiguous matrix (no copy).

    ``a.reshape((rows, cols))`` does the same through a C helper that costs about 60-70 ns a
    call (nine calls a learning step, a third of it at 12 neurons); this only fills the view's
    shape and strides. The caller guarantees a.size == rows * cols (every use slices exactly
    that many floats out of a buffer whose segments are sized by ``_state``)."""
    if not (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C"):
        return None
    matrix = a.copy(ndim=2, layout="C")

    def codegen(context, builder, sig, args):
        src = make_array(sig.args[0])(context, builder, args[0])
        view = make_array(matrix)(context, builder)
        r = context.cast(builder, args[1], sig.args[1], types.intp)
        c = context.cast(builder, args[2], sig.args[2], types.intp)
        item = src.itemsize
        populate_array(view, data=src.data, shape=cgutils.pack_array(builder, [r, c]),
                       strides=cgutils.pack_array(builder, [builder.mul(c, item), item]),
                       itemsize=item, meminfo=src.meminfo, parent=src.parent)
        return impl_ret_borrowed(context, builder, matrix, view._getvalue())

    return matrix(a, rows, cols), codegen


if numba_config.DISABLE_JIT:  # an intrinsic has no Python form (tools/mutate_kernels.py runs
    def _matrix(a, rows, cols):  # the kernels as Python): the same view by reshape
        return a.reshape((rows, cols))


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _all_finite(a):
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _linear_size(ist):
    """l: lambda_0's n floats, and A's n m with the linear tail (PAPER-NOTES 19)."""
    return ist[OFF_WEIGHTS] - ist[OFF_BIAS]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _net(fs, ist, n, m):
    """Views (linear part [lambda_0, A], weights, centers, widths) over the whole capacity."""
    C = ist[CAPACITY]
    ob, ow, oc, os = ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS]
    return (fs[ob:ow], _matrix(fs[ow : ow + C * n], C, n),
            _matrix(fs[oc : oc + C * m], C, m), fs[os : os + C])


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _linear(xs, lin, n, i):
    """Output i of the linear part: lambda_0i, plus A_i xs with the tail (PAPER-NOTES 19)."""
    t = lin[i]
    if lin.shape[0] > n:
        m = xs.shape[0]
        for j in range(m):
            t += lin[n + i * m + j] * xs[j]  # (1) with the tail: + A x
    return t


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _activation(xs, center, width):
    """(phi_z, d_z^2) of (3)."""
    s = 0.0
    for j in range(xs.shape[0]):
        t = xs[j] - center[j]
        s += t * t
    return math.exp(-s / (width * width)), s  # (3)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _forward(xs, lin, W, Cn, S, L, phi, d2, y_hat):
    """(1): y_hat, and phi_z, d_z^2 of every neuron."""
    for z in range(L):
        phi[z], d2[z] = _activation(xs, Cn[z], S[z])
    n = y_hat.shape[0]
    for i in range(n):
        t = _linear(xs, lin, n, i)  # a local sum: numba cannot rule out that y_hat aliases W
        for z in range(L):
            t += phi[z] * W[z, i]  # (1)
        y_hat[i] = t


@njit(cache=True, error_model="numpy", _nrt=False)
def predict(x, fs, ist, out):
    """y_hat of (1) into ``out``; False (and nothing written) if x is not finite."""
    if not _all_finite(x):
        return False
    # flat offsets: one pass over the neurons needs no 2-D views
    n, m, L = out.shape[0], x.shape[0], ist[N_NEURONS]
    ob, ow, oc, os, sc = (ist[OFF_BIAS], ist[OFF_WEIGHTS], ist[OFF_CENTERS], ist[OFF_WIDTHS],
                          ist[OFF_CFGF] + CFG_F)
    for i in range(n):
        t = fs[ob + i]
        if ow - ob > n:
            for j in range(m):
                t += fs[ob + n + i * m + j] * (x[j] / fs[sc + j])  # (1) with the tail: + A x
        out[i] = t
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _unit_block(cfg_i):
    """A neuron's own block in winner mode: [lambda_z, c_z, beta_z], or [c_z, beta_z] with the
    joint output-weight filter (PAPER-NOTES 22)."""
    return cfg_i[C_M] + 1 if cfg_i[C_JOINT] else cfg_i[C_N] + cfg_i[C_M] + 1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _build(xs, z0, nz, L_out, cfg_i, net, phi, d2, work):
    """w and H of (12) for the linear part, the output weights lambda_z of neurons 0 .. L_out-1
    (the joint output block, PAPER-NOTES 22; L_out = 0 without it) and the own blocks of
    neurons z0 .. z0+nz-1 ([lambda_z, c_z, beta_z], or [c_z, beta_z] with the joint block),
    into work[:nu], work[nu:]."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    bu = _unit_block(cfg_i)
    own = bu - m - 1  # output weights in a unit's own block: n, or 0 with the joint block
    lin, W, Cn, S = net
    nl = lin.shape[0]
    no = nl + L_out * n
    nu = no + nz * bu
    w = work[0:nu]
    H = _matrix(work[nu : nu + nu * n], nu, n)
    H[:, :] = 0.0
    for k in range(nl):
        w[k] = lin[k]
    for i in range(n):
        H[i, i] = 1.0  # dy/dlambda_0 = I
    if nl > n:
        for i in range(n):
            for j in range(m):
                H[n + i * m + j, i] = xs[j]  # dy_i/dA_ij = x_j (PAPER-NOTES 19)
    for z in range(L_out):
        for i in range(n):
            w[nl + z * n + i] = W[z, i]
            H[nl + z * n + i, i] = phi[z]  # dy/dlambda_z = phi_z I, every z (PAPER-NOTES 22)
    for jz in range(nz):
        z, row = z0 + jz, no + jz * bu
        beta, p = S[z], phi[z]
        for i in range(own):
            w[row + i] = W[z, i]
            H[row + i, i] = p  # dy/dlambda_z = phi_z I
        rc = row + own  # the unit's c_z
        for j in range(m):
            w[rc + j] = Cn[z, j]
            coef = 2.0 * p / (beta * beta) * (xs[j] - Cn[z, j])
            for i in range(n):
                H[rc + j, i] = coef * W[z, i]  # dy/dc_z
        w[rc + m] = beta
        for i in range(n):
            H[rc + m, i] = W[z, i] * (2.0 * p * d2[z] / beta**3)  # dy/dbeta_z
    return w, H


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _output_stride(ist, cfg_i):
    """Side of the stored P_lambda0: l, or l + C n with the joint block (PAPER-NOTES 22)."""
    return _linear_size(ist) + (ist[CAPACITY] * cfg_i[C_N] if cfg_i[C_JOINT] else 0)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _load_covariance(z0, nz, no, fs, ist, cfg_i, P, into_P):
    """P+ of the subproblem: blockdiag(P_lambda0, P_r) in winner mode (PAPER-NOTES 13), with
    P_lambda0's leading ``no`` rows (the linear part, and every lambda_z with the joint block,
    PAPER-NOTES 22), the leading block of the full P otherwise; ``into_P=False`` writes P back
    (cross terms of the winner mode dropped)."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    if cfg_i[C_WINNER]:
        bu = _unit_block(cfg_i)
        # only the diagonal blocks are written: the cross blocks of P* are zero, and no
        # reader (``_filter``, ``_gate_statistic``) looks at them
        # the per-output tail blocks (PAPER-NOTES 31) are read and updated where they are
        # stored (``_tail_covariance``), not copied
        if not cfg_i[C_TAIL_BLOCKS]:
            _copy_square(fs, ist[OFF_P0], _output_stride(ist, cfg_i), no, P, 0, into_P)
        if nz == 1:
            _copy_square(fs, ist[OFF_PB] + z0 * bu * bu, bu, bu, P, no, into_P)
    else:
        _copy_square(fs, ist[OFF_PF], _linear_size(ist) + ist[CAPACITY] * (n + m + 1),
                     P.shape[0], P, 0, into_P)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _ekf(xs, e, z0, nz, L_out, fs, ist, cfg_f, cfg_i, net, phi, d2, work):
    """(A)EKF step in predict/update form (PAPER-NOTES 5) on neurons z0 .. z0+nz-1 and
    lambda_0 (and the output weights of neurons 0 .. L_out-1, the joint block of PAPER-NOTES
    22); ``work`` is scratch. LMS instead when the config says so. Returns False, with the
    state unchanged, when S is not positive definite or the update is not finite."""
    n, m = cfg_i[C_N], cfg_i[C_M]
    bu = _unit_block(cfg_i)
    own = bu - m - 1  # output weights in a unit's own block (0 with the joint block)
    lin, W, Cn, S = net
    nl = lin.shape[0]
    no = nl + L_out * n
    nu = no + nz * bu
    w, H = _build(xs, z0, nz, L_out, cfg_i, net, phi, d2, work)
    o = nu + nu * n
    if cfg_i[C_LMS]:
        for jz in range(nz):
            for i in range(n):
                H[nl + jz * bu + n + m, i] = 0.0  # Platt's RAN keeps the widths fixed
        for j in range(nu):
            t = 0.0
            for i in range(n):
                t += H[j, i] * e[i]
            w[j] += cfg_f[LR] * t  # LMS: w += alpha H e
    else:
        P = _matrix(work[o : o + nu * nu], nu, nu)  # contiguous copy of this step's P+
        o += nu * nu
        _load_covariance(z0, nz, no, fs, ist, cfg_i, P, True)
        split = no if cfg_i[C_WINNER] else nu  # P's first diagonal block (PAPER-NOTES 13)
        if not _filter(w, P, H, e, split, fs, ist, cfg_f, cfg_i, work, o):
            return False
        _load_covariance(z0, nz, no, fs, ist, cfg_i, P, False)
    for k in range(nl):
        lin[k] = w[k]
    for z in range(L_out):
        for i in range(n):
            W[z, i] = w[nl + z * n + i]
    for jz in range(nz):
        z, row = z0 + jz, no + jz * bu
        for i in range(own):
            W[z, i] = w[row + i]
        for j in range(m):
            Cn[z, j] = w[row + own + j]
        S[z] = max(w[row + own + m], cfg_f[W_FLOOR])
    return True


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _copy_square(fs, start, stride, size, P, at, into_P):
    """Copy the leading (size, size) part of a matrix stored at fs[start:] with row stride
    ``stride`` into P[at:, at:] (or back)."""
    for i in range(size):
        for k in range(size):
            if into_P:
                P[at + i, at + k] = fs[start + i * stride + k]
            else:
                fs[start + i * stride + k] = P[at + i, at + k]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _tail_output(j, n, m):
    """The output whose linear part holds parameter j of [lambda_0, A] (A row-major, n m)."""
    return j if j < n else (j - n) // m


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _tail_start(i, n, m):
    """Index of A_i's first entry in [lambda_0, A]: output i's block is lambda_0i (index i)
    and A_i (``_tail_start`` .. + m - 1), PAPER-NOTES 31."""
    return n + i * m


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _tail_covariance(fs, ist):
    """The stored covariance of the linear part, (l, l): with ``tail_per_output`` its blocks
    are read and updated in place (PAPER-NOTES 31)."""
    nl = _linear_size(ist)
    return _matrix(fs[ist[OFF_P0] : ist[OFF_P0] + nl * nl], nl, nl)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _covariance_gradient(P, Pt, H, split, nl, per_output, m, q, U):
    """U = P H + q H for P = blockdiag(P[:split, :split], P[split:, split:]) (PAPER-NOTES 13),
    summing over each row's diagonal block only; with ``per_output`` the first block is
    itself n blocks, output i's over [lambda_0i, A_i], read from the stored ``Pt``
    (PAPER-NOTES 31), whose rows of H are zero outside column i. The other entries of P are
    never read."""
    nu, n = H.shape
    j0 = nl if per_output else 0  # rows below j0 are the per-output tail blocks'
    for j in range(j0):
        i = _tail_output(j, n, m)
        for c in range(n):
            U[j, c] = 0.0  # (P H)[j, c] = 0 and H[j, c] = 0 for c != i
        a0 = _tail_start(i, n, m)
        t = q * H[j, i] + Pt[j, i] * H[i, i]
        for k in range(a0, a0 + m):
            t += Pt[j, k] * H[k, i]
        U[j, i] = t
    for j in range(j0, nu):
        lo, hi = (0, split) if j < split else (split, nu)  # j's diagonal block of P
        for c in range(n):
            # a local sum: U shares ``work`` with H, so accumulating in U[j, c] would make
            # every term wait for the previous store
            t = q * H[j, c]
            for k in range(lo, hi):
                t += P[j, k] * H[k, c]
            U[j, c] = t


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _window_sum(a, start, count, stride):
    """sum_j a[start + j stride], j < count, added in index order: a window's sum (the rings
    of (5), (20), (21)). The order is the portable C's (``emran.export``), whose learner
    state must equal this one's to rounding."""
    s = 0.0
    for j in range(count):
        s += a[start + j * stride]
    return s


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _ring_mean(ring):
    return _window_sum(ring, 0, ring.shape[0], 1) / ring.shape[0]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _cholesky(Sm, Lc):
    """Sm = Lc Lc^T with Lc lower triangular; False if Sm is not positive definite."""
    n = Sm.shape[0]
    for j in range(n):
        s = Sm[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        if not s > 0.0:
            return False
        Lc[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = Sm[i, j]
            for k in range(j):
                t -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = t / Lc[j, j]
    return True


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _forward_solve(Lc, v, out):
    """out = Lc^-1 v."""
    for i in range(v.shape[0]):
        t = v[i]
        for k in range(i):
            t -= Lc[i, k] * out[k]
        out[i] = t / Lc[i, i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _cho_solve(Lc, v, out):
    """out = (Lc Lc^T)^-1 v."""
    n = v.shape[0]
    _forward_solve(Lc, v, out)
    for i in range(n - 1, -1, -1):
        t = out[i]
        for k in range(i + 1, n):
            t -= Lc[k, i] * out[k]
        out[i] = t / Lc[i, i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _vb_noise(e, A, vb, rho, floor, R, beta, Sm, Lc, x, y):
    """The "vb" estimate of R (see ``kalman.vb_measurement_noise``) into R, the new beta into
    ``beta``; returns the new alpha, or -1 if S is not positive definite. A = H^T P- H."""
    n = e.shape[0]
    alpha_prior = rho * (vb[0] - 1.0) + 1.0  # alpha- = rho (alpha - 1) + 1
    alpha = alpha_prior + 0.5  # alpha = alpha- + 1/2
    for i in range(n):
        R[i] = max(rho * vb[1 + i] / alpha_prior, floor)  # R = beta- / alpha-
    for _ in range(VB_ITERATIONS):
        for i in range(n):
            for k in range(n):
                Sm[i, k] = A[i, k] + (R[i] if i == k else 0.0)  # S = R + H^T P- H
        if not _cholesky(Sm, Lc):
            return -1.0
        _cho_solve(Lc, e, x)  # S^-1 e
        for i in range(n):
            _cho_solve(Lc, A[i], y)  # S^-1 A_i (A is symmetric)
            a_post = A[i, i]
            for k in range(n):
                a_post -= A[i, k] * y[k]  # (H^T P+ H)_ii = (A - A S^-1 A)_ii
            e_post = R[i] * x[i]  # posterior residual y - h(w+) = R S^-1 e
            beta[i] = rho * vb[1 + i] + 0.5 * (e_post * e_post + a_post)  # beta = beta- + ...
        for i in range(n):
            R[i] = max(beta[i] / alpha, floor)  # R = beta / alpha
    return alpha


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _step_noise(fs, ist, cfg_i, n):
    """q of this step: the "vb" state's, else the mean of the process-noise window (20)."""
    if cfg_i[C_VB]:
        return fs[ist[OFF_VB] + 2 * n + 3]
    return _ring_mean(fs[ist[OFF_Q] : ist[OFF_Q] + cfg_i[C_LETA]])


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _filter(w, P, H, e, split, fs, ist, cfg_f, cfg_i, work, o):
    """In place: w += K e, P <- P+ from the posterior P of the last step (see ``kalman``).

    P is blockdiag(P[:split, :split], P[split:, split:]) (the winner mode's P*, PAPER-NOTES
    13; split = nu, one block, in full mode): P+ H skips the zero blocks' terms, and of P+
    only the two diagonal blocks are computed, the cross blocks being dropped by the caller.
    Returns False, with every piece of state as before the call, when S is not positive
    definite or a result is not finite (``w`` and ``P`` are scratch copies)."""
    nu, n = H.shape
    lv, leta = cfg_i[C_LV], cfg_i[C_LETA]
    vbmode = cfg_i[C_VB]
    windowed = cfg_i[C_ADAPTIVE] and not vbmode
    r_ring = _matrix(fs[ist[OFF_R] : ist[OFF_R] + lv * n], lv, n)
    q_ring = fs[ist[OFF_Q] : ist[OFF_Q] + leta]
    vb = fs[ist[OFF_VB] : ist[OFF_VB] + 2 * n + 4]
    q = _step_noise(fs, ist, cfg_i, n)  # this step's q: last step's estimate
    U = _matrix(work[o : o + nu * n], nu, n)  # P+ H, then P- H = P+ H + q H
    o += nu * n
    nl, per_output, m = _linear_size(ist), cfg_i[C_TAIL_BLOCKS], cfg_i[C_M]
    Pt = _tail_covariance(fs, ist)
    _covariance_gradient(P, Pt, H, split, nl, per_output, m, 0.0, U)
    R = work[o : o + n]
    o += n
    undo = work[o : o + n + 1]  # window slots the pushes overwrite, restored on failure
    o += n + 1
    hhs = work[o : o + n]  # H_i^T H_i, for (21) and (20)
    o += n
    finite = True
    if windowed:
        slot = ist[N_R] % lv
        for i in range(n):
            hph, hh = 0.0, 0.0
            for j in range(nu):
                hph += H[j, i] * U[j, i]
                hh += H[j, i] * H[j, i]
            R[i] = hph  # H_i^T P+ H_i, kept for (20)
            hhs[i] = hh
            undo[i] = r_ring[slot, i]
            # (21) one-stage r_hat_i = max(e_i^2 - H_i^T P- H_i, floor)
            r_ring[slot, i] = max(e[i] * e[i] - (hph + q * hh), cfg_f[R_FLOOR])
        ist[N_R] += 1
    qsum = 0.0
    if not vbmode:
        for i in range(n):
            hph = R[i]
            R[i] = _window_sum(fs, ist[OFF_R] + i, lv, n) / lv  # (21) window mean
            if windowed:
                qsum += max((e[i] * e[i] - hph - R[i]) / hhs[i], cfg_f[Q_FLOOR])  # (20)
    if windowed:
        undo[n] = q_ring[ist[N_Q] % leta]
        q_ring[ist[N_Q] % leta] = qsum / n  # the q of the next step
        ist[N_Q] += 1
        finite = math.isfinite(qsum)
    for j in range(nu):
        for i in range(n):
            U[j, i] += q * H[j, i]  # P- H with P- = P+ + q I
    alpha = 0.0
    beta = work[o : o + n]
    o += n
    if vbmode:
        A = _matrix(work[o : o + n * n], n, n)  # H^T P- H
        o += n * n
        for i in range(n):
            for k in range(n):
                A[i, k] = _gradient_product(H, U, nl, per_output, m, i, k, 0.0)
        Sv = _matrix(work[o : o + n * n], n, n)
        Lv = _matrix(work[o + n * n : o + 2 * n * n], n, n)
        alpha = _vb_noise(e, A, vb, cfg_f[RHO_V], cfg_f[R_FLOOR], R, beta, Sv, Lv,
                          work[o + 2 * n * n : o + 2 * n * n + n],
                          work[o + 2 * n * n + n : o + 2 * n * n + 2 * n])
        o += 2 * n * n + 2 * n
    Sm = _matrix(work[o : o + n * n], n, n)  # (12) S = R + H^T P- H
    o += n * n
    for i in range(n):
        finite = finite and math.isfinite(R[i])
        for k in range(n):
            Sm[i, k] = _gradient_product(H, U, nl, per_output, m, i, k,
                                         R[i] if i == k else 0.0)
    Lc = _matrix(work[o : o + n * n], n, n)  # S = Lc Lc^T
    o += n * n
    if not (finite and alpha >= 0.0 and _cholesky(Sm, Lc)):
        _undo_windows(r_ring, q_ring, undo, ist, windowed)
        return False
    V = _matrix(work[o : o + n * nu], n, nu)  # Lc^-1 (P- H)^T
    o += n * nu
    a = work[o : o + n]  # Lc^-1 e, the whitened innovation
    o += n
    j0 = nl if per_output else 0  # the per-output tail blocks take the shortcut below
    for i in range(n):
        t = e[i]
        for k in range(i):
            t -= Lc[i, k] * a[k]
        a[i] = t / Lc[i, i]
        for j in range(j0, nu):
            t = U[j, i]
            for k in range(i):
                t -= Lc[i, k] * V[k, j]
            V[i, j] = t / Lc[i, i]
    for j in range(j0, nu):
        t = 0.0
        for i in range(n):
            t += V[i, j] * a[i]
        w[j] += t  # (11) w += K e with K = P- H S^-1 = V^T Lc^-1
        finite = finite and math.isfinite(w[j])
    for j in range(j0, nu):
        for k in range(j, split if j < split else nu):  # the diagonal blocks only
            ok = _update_entry(P, V, q, j, k)
            finite = finite and ok
    if per_output:
        # Output i's block: its rows of P- H are zero but in column i, so K e and the
        # correction of (13) reduce to (S^-1 e)_i and the rank one (S^-1)_ii u u^T, with
        # u = P- H[:, i] on the block (PAPER-NOTES 31). The new blocks go to the scratch P
        # (whose tail part is otherwise unused) and replace the stored ones only once the
        # whole step is known to be finite.
        g = work[o : o + n]  # S^-1 e = Lc^-T a
        col = work[o + n : o + 2 * n]  # e_i, then Lc^-1 e_i
        o += 2 * n
        ub = work[o : o + m + 1]  # u on output i's block, contiguous
        o += m + 1
        _cho_solve(Lc, e, g)
        bad = 0.0  # v - v is 0 for a finite v and NaN otherwise
        for i in range(n):
            for k in range(n):
                col[k] = 1.0 if k == i else 0.0
            _forward_solve(Lc, col, col)  # in place: entry k is read before it is written
            sii = 0.0
            for k in range(n):
                sii += col[k] * col[k]  # (S^-1)_ii = ||Lc^-1 e_i||^2
            a0 = _tail_start(i, n, m)  # the block: lambda_0i (index i), then A_i
            for r in range(m + 1):
                ub[r] = U[_tail_index(i, r, n, m), i]
            for r in range(m + 1):
                j = _tail_index(i, r, n, m)
                w[j] += ub[r] * g[i]  # (11) on the block
                v = Pt[j, i] - sii * (ub[r] * ub[0])  # (13), u_j u_k commutes: symmetric
                P[j, i] = v
                bad += v - v
                for c in range(m):
                    v = Pt[j, a0 + c] - sii * (ub[r] * ub[1 + c])
                    P[j, a0 + c] = v
                    bad += v - v
                P[j, j] += q  # P- = P+ + q I
                bad += w[j] - w[j]
        finite = finite and bad == 0.0
    if not finite:
        _undo_windows(r_ring, q_ring, undo, ist, windowed)
        return False
    if per_output:
        for i in range(n):
            a0 = _tail_start(i, n, m)
            for r in range(m + 1):
                j = _tail_index(i, r, n, m)
                Pt[j, i] = P[j, i]
                for c in range(m):
                    Pt[j, a0 + c] = P[j, a0 + c]
    if vbmode:
        _drift_test(a, vb, q, cfg_f, n, alpha, beta)
    return True


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _tail_index(i, r, n, m):
    """Parameter r < m + 1 of output i's block of the linear part: lambda_0i, then A_i
    (PAPER-NOTES 31)."""
    return i if r == 0 else _tail_start(i, n, m) + r - 1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _gradient_product(H, U, nl, per_output, m, i, k, t):
    """t + (H^T U)[i, k] with U = P- H; with ``per_output`` a tail row of output z is zero
    in H and in U but in column z, so the tail adds to the diagonal only, over output i's
    block [lambda_0i, A_i] (PAPER-NOTES 31)."""
    nu, n = H.shape
    lo = 0
    if per_output:
        lo = nl
        if i == k:
            a0 = _tail_start(i, n, m)
            t += H[i, i] * U[i, i]
            for j in range(a0, a0 + m):
                t += H[j, i] * U[j, i]
    for j in range(lo, nu):
        t += H[j, i] * U[j, k]
    return t


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _update_entry(P, V, q, j, k):
    """(13) P+ = P- - P- H S^-1 H^T P- at (j, k) and (k, j), with P- = P+ + q I and
    V = Lc^-1 (P- H)^T; False if the entry is not finite."""
    t = 0.0
    for i in range(V.shape[0]):
        t += V[i, j] * V[i, k]
    pjk = P[j, k] + (q if j == k else 0.0) - t
    P[j, k] = pjk
    P[k, j] = pjk  # symmetric by construction
    return math.isfinite(pjk)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _undo_windows(r_ring, q_ring, undo, ist, windowed):
    """Restore the window slots and counters the windowed pushes of this step changed."""
    if not windowed:
        return
    n = r_ring.shape[1]
    ist[N_R] -= 1
    ist[N_Q] -= 1
    for i in range(n):
        r_ring[ist[N_R] % r_ring.shape[0], i] = undo[i]
    q_ring[ist[N_Q] % q_ring.shape[0]] = undo[n]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _drift_test(u, vb, q, cfg_f, n, alpha, beta):
    """Commit the "vb" state: alpha, beta, and q moved by the innovations' whiteness test
    (see ``kalman.drift_test``); ``u`` is this step's whitened innovation."""
    uu, cross = 0.0, 0.0
    for i in range(n):
        uu += u[i] * u[i]
        cross += u[i] * vb[1 + n + i]
    lam = cfg_f[DRIFT_SMOOTH]
    c0 = (1.0 - lam) * vb[1 + 2 * n] + lam * uu / n  # c0 = EW mean of u_k^T u_k / n
    c1 = (1.0 - lam) * vb[2 + 2 * n] + lam * cross / n  # c1 = EW mean of u_k^T u_k-1 / n
    corr = c1 / c0 if c0 > 0.0 else 0.0
    vb[0] = alpha
    for i in range(n):
        vb[1 + i] = beta[i]
        vb[1 + n + i] = u[i]
    vb[1 + 2 * n], vb[2 + 2 * n] = c0, c1
    r = 0.0
    for i in range(n):
        r += max(beta[i] / alpha, cfg_f[R_FLOOR])
    q_max = min(cfg_f[Q_MAX], cfg_f[Q_RATIO] * r / n)  # q <= kappa^2 mean(R), PAPER-NOTES 23
    vb[3 + 2 * n] = min(max(q * math.exp(cfg_f[DRIFT_GAIN] * corr), cfg_f[Q_MIN]),
                        q_max)  # log q += eta rho_1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _held_noise(fs, ist, cfg_f, cfg_i, i):
    """r_i of the R held before this sample: beta_i / alpha of the "vb" state (floored), else
    the mean of the measurement-noise window (21)."""
    if cfg_i[C_VB]:
        vb = fs[ist[OFF_VB] :]
        return max(vb[1 + i] / vb[0], cfg_f[R_FLOOR])
    lv = cfg_i[C_LV]
    return _window_sum(fs, ist[OFF_R] + i, lv, cfg_i[C_N]) / lv


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _relative_thresholds(fs, ist, cfg_f, cfg_i, E3k, m):
    """(E1, E2, E3) as multiples of sigma = sqrt(sum_i r_i) and of the inputs' running spread
    (see ``growth.relative_thresholds``, PAPER-NOTES 20)."""
    noise = 0.0
    for i in range(cfg_i[C_N]):
        noise += _held_noise(fs, ist, cfg_f, cfg_i, i)
    sigma = math.sqrt(noise)
    o = ist[OFF_STATS] + 1 + m
    var = 0.0
    for j in range(m):
        var += fs[o + j]
    return cfg_f[E1] * sigma, cfg_f[E2] * sigma, E3k * math.sqrt(var)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _update_input_statistics(xs, fs, ist, cfg_f):
    """Running count, mean and variance of the inputs (see
    ``growth.update_input_statistics``)."""
    m = xs.shape[0]
    o = ist[OFF_STATS]
    k = fs[o] + 1.0
    w = max(1.0 / k, cfg_f[STATS_WEIGHT])
    for j in range(m):
        d = xs[j] - fs[o + 1 + j]
        fs[o + 1 + j] += w * d  # mean += w d
        fs[o + 1 + m + j] = (1.0 - w) * (fs[o + 1 + m + j] + w * d * d)  # var
    fs[o] = k


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _gate_statistic(xs, e, z0, nz, L_out, fs, ist, cfg_f, cfg_i, net, phi, d2, work):
    """Normalised innovation e^T S^-1 e, S = R + H^T P- H of this step's subproblem with the
    R and q held before this sample; inf if S is not positive definite."""
    n = cfg_i[C_N]
    no = _linear_size(ist) + L_out * n
    nu = no + nz * _unit_block(cfg_i)
    w, H = _build(xs, z0, nz, L_out, cfg_i, net, phi, d2, work)
    o = nu + nu * n
    P = _matrix(work[o : o + nu * nu], nu, nu)
    o += nu * nu
    _load_covariance(z0, nz, no, fs, ist, cfg_i, P, True)
    q = _step_noise(fs, ist, cfg_i, n)
    U = _matrix(work[o : o + nu * n], nu, n)  # P- H
    o += nu * n
    split = no if cfg_i[C_WINNER] else nu  # P's first diagonal block, as in ``_filter``
    _covariance_gradient(P, _tail_covariance(fs, ist), H, split, _linear_size(ist),
                         cfg_i[C_TAIL_BLOCKS], cfg_i[C_M], q, U)
    Sm = _matrix(work[o : o + n * n], n, n)
    Lc = _matrix(work[o + n * n : o + 2 * n * n], n, n)
    a = work[o + 2 * n * n : o + 2 * n * n + n]
    for i in range(n):
        r = _held_noise(fs, ist, cfg_f, cfg_i, i)
        for k in range(n):
            t = r if i == k else 0.0
            for j in range(nu):
                t += H[j, i] * U[j, k]
            Sm[i, k] = t
    if not _cholesky(Sm, Lc):
        return np.inf
    _forward_solve(Lc, e, a)
    nis = 0.0
    for i in range(n):
        nis += a[i] * a[i]  # e^T S^-1 e = ||Lc^-1 e||^2
    return nis


@njit(cache=True, error_model="numpy", _nrt=False)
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
        bu = _unit_block(cfg_i)
        o1 = ist[OFF_PB] + L * bu * bu
        Pz = _matrix(fs[o1 : o1 + bu * bu], bu, bu)
        Pz[:, :] = 0.0
        for i in range(bu):
            Pz[i, i] = cfg_f[P0]  # (14), the neuron's own block
        if cfg_i[C_JOINT]:  # (14) on the output block: lambda_L joins it (PAPER-NOTES 22)
            NO = _output_stride(ist, cfg_i)
            no = _linear_size(ist) + L * n
            P = _matrix(fs[ist[OFF_P0] : ist[OFF_P0] + NO * NO], NO, NO)
            P[: no + n, no : no + n] = 0.0
            P[no : no + n, : no + n] = 0.0
            for i in range(no, no + n):
                P[i, i] = cfg_f[P0]
    else:
        nl = _linear_size(ist)
        NU, nu = nl + ist[CAPACITY] * b, nl + L * b
        P = _matrix(fs[ist[OFF_PF] : ist[OFF_PF] + NU * NU], NU, NU)
        P[: nu + b, nu : nu + b] = 0.0
        P[nu : nu + b, : nu + b] = 0.0
        for i in range(nu, nu + b):
            P[i, i] = cfg_f[P0]  # (14)
    ist[N_NEURONS] = L + 1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _prune(fs, ist, cfg_f, cfg_i, net, phi, peak, keep):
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
    nl = _linear_size(ist)
    bu = _unit_block(cfg_i)
    # P's kept rows: the positions in w of (10), or in the joint output block (its lambda_z,
    # PAPER-NOTES 22); a winner-mode P without the joint block is per neuron and moves with it
    compact = not winner or cfg_i[C_JOINT]
    bk = n if cfg_i[C_JOINT] else b
    # ``keep`` is float scratch (the step's work area, free by now: its nu^2 floats hold
    # P's nl + L bk kept indices); the kernels allocate nothing, as they run without NRT
    if compact:
        for i in range(nl):
            keep[i] = i
    dst = 0
    for z in range(L):
        if counts[z] >= cfg_i[C_XI]:
            continue
        if compact:
            for i in range(bk):
                keep[nl + dst * bk + i] = nl + z * bk + i
        if dst != z:
            for i in range(n):
                W[dst, i] = W[z, i]
            for j in range(m):
                Cn[dst, j] = Cn[z, j]
            S[dst], counts[dst] = S[z], counts[z]
            if winner:
                src, tgt = ist[OFF_PB] + z * bu * bu, ist[OFF_PB] + dst * bu * bu
                for i in range(bu * bu):
                    fs[tgt + i] = fs[src + i]
        dst += 1
    if compact:
        # in place: keep is increasing, so no entry is read after it is written
        if winner:
            NU = _output_stride(ist, cfg_i)
            P = _matrix(fs[ist[OFF_P0] : ist[OFF_P0] + NU * NU], NU, NU)
        else:
            NU = nl + ist[CAPACITY] * b
            P = _matrix(fs[ist[OFF_PF] : ist[OFF_PF] + NU * NU], NU, NU)
        nk = nl + (L - gone) * bk
        for i in range(nk):
            for k in range(nk):
                P[i, k] = P[int(keep[i]), int(keep[k])]
    ist[N_NEURONS] = L - gone
    return gone


@njit(cache=True, error_model="numpy", _nrt=False)
def learn(x, y, fs, ist, out):
    """One observation; ``out`` (2, n) receives the rows y_hat, e. Returns
    grew + 2 gated + 4 pruned + 2^32 L, or (nothing of the state changed) -1 / -2 when x / y
    is not finite, -3 when the step's S is not positive definite or its update not finite,
    -4 when ||e||^2 overflows."""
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
    lin, W, Cn, S = net
    y_hat = out[0]
    e = out[1]
    _forward(xs, lin, W, Cn, S, L, phi, d2, y_hat)  # (1)
    e2 = 0.0
    for i in range(n):
        e[i] = y[i] - y_hat[i]
        e2 += e[i] * e[i]
    if not math.isfinite(e2):
        return -4
    M, oe = cfg_i[C_RMS], ist[OFF_ERR]
    slot = oe + ist[N_ERRORS] % M
    undo_err = fs[slot]
    fs[slot] = e2
    ist[N_ERRORS] += 1
    cnt = min(ist[N_ERRORS], M)
    e_rms = math.sqrt(_ring_mean(fs[oe : oe + cnt]))  # (5)
    r, best = -1, np.inf
    for z in range(L):
        if d2[z] < best:
            r, best = z, d2[z]
    d = math.sqrt(best) if r >= 0 else np.inf  # (6), r is also the winner
    k, gate_run = ist[N_SEEN], ist[N_GATE_RUN]
    L_out = L if cfg_i[C_JOINT] and r >= 0 else 0  # the joint block's neurons, PAPER-NOTES 22
    if cfg_i[C_GATED]:
        if cfg_i[C_WINNER]:
            zg, nzg = max(r, 0), 1 if r >= 0 else 0
        else:
            zg, nzg = 0, L
        nis = _gate_statistic(xs, e, zg, nzg, L_out, fs, ist, cfg_f, cfg_i, net, phi, d2,
                              work)
        if nis > cfg_f[GATE] and ist[N_GATE_RUN] < cfg_i[C_PATIENCE]:
            fs[slot] = undo_err  # a gated sample leaves only the counters behind
            ist[N_ERRORS] -= 1
            ist[N_SEEN] = k + 1
            ist[N_GATE_RUN] += 1
            ist[N_GATED] += 1
            return 2 + (L << 32)
        ist[N_GATE_RUN] = 0
    if cfg_i[C_SCHEDULE]:
        E3k = max(cfg_f[D_MAX] * cfg_f[D_DECAY] ** float(k), cfg_f[D_MIN])
    else:
        E3k = cfg_f[E3]
    E1k, E2k = cfg_f[E1], cfg_f[E2]
    if cfg_i[C_RELATIVE]:  # PAPER-NOTES 20: from the statistics before this sample
        E1k, E2k, E3k = _relative_thresholds(fs, ist, cfg_f, cfg_i, E3k, m)
    ist[N_SEEN] = k + 1
    # E3k > 0 always holds for absolute thresholds; relative ones need a spread first
    grew = (L < C and math.sqrt(e2) > E1k and e_rms > E2k and d > E3k and E3k > 0.0)
    ok = True
    if grew:
        _grow(xs, e, d if r >= 0 else E3k, fs, ist, cfg_f, cfg_i, net, L)  # (4)-(9), (14)
        z0, nz = L, 1  # the only neuron whose activation changed
    elif cfg_i[C_WINNER]:
        z0, nz = max(r, 0), 1 if r >= 0 else 0
        ok = _ekf(xs, e, z0, nz, L_out, fs, ist, cfg_f, cfg_i, net, phi, d2, work)  # (16)-(19)
    else:
        z0, nz = 0, L
        ok = _ekf(xs, e, z0, nz, 0, fs, ist, cfg_f, cfg_i, net, phi, d2, work)  # (11)-(13)
    if not ok:
        fs[slot] = undo_err
        ist[N_ERRORS] -= 1
        ist[N_SEEN] = k
        ist[N_GATE_RUN] = gate_run
        return -3
    pruned = 0
    if cfg_i[C_PRUNING] and ist[N_NEURONS] > 0:
        for z in range(z0, z0 + nz):  # the others' parameters, hence phi_z, did not change
            phi[z], d2[z] = _activation(xs, Cn[z], S[z])
        pruned = _prune(fs, ist, cfg_f, cfg_i, net, phi, peak, work)
    if cfg_i[C_RELATIVE]:
        _update_input_statistics(xs, fs, ist, cfg_f)
    return (1 if grew else 0) + 4 * pruned + (ist[N_NEURONS] << 32)


@njit(cache=True, error_model="numpy", _nrt=False)
def learn_many(X, Y, fs, ist, start, out, codes, can_grow):
    """Rows ``start``.. of X, Y through :func:`learn` (the same arithmetic as one call a row);
    ``out[k]`` gets row k's (y_hat, e), ``codes[k]`` its result code. Stops after a row that
    fills the buffers when ``can_grow`` (they are below the learner's capacity: the caller
    enlarges them) or at a row whose
    code is negative; returns the index of the next row to learn (or of the failed row)."""
    for k in range(start, X.shape[0]):
        code = learn(X[k], Y[k], fs, ist, out[k])
        codes[k] = code
        if code < 0:
            return k
        if can_grow and (code >> 32) == ist[CAPACITY]:
            return k + 1
    return X.shape[0]


@njit(cache=True, error_model="numpy", _nrt=False)
def predict_many(X, fs, ist, out):
    """:func:`predict` of every row of X into the rows of ``out``; False if a row is not finite."""
    for k in range(X.shape[0]):
        if not predict(X[k], fs, ist, out[k]):
            return False
    return True
