"""Layout of the learner's state in two flat buffers shared by the numpy reference
and the C step.

All floating-point state lives in one float64 buffer and all integer state in one int64
buffer, so the compiled step takes a handful of arguments; the :class:`EMRAN` object holds
numpy views into the same memory. ``C`` is the neuron capacity, ``b = n + m + 1`` the
parameters per neuron.

float buffer, in order: the linear part, lambda_0 (n) followed, with the tail (PAPER-NOTES 19),
by A (n, mt) row by row, ``l = n (1 + mt)`` floats in all (``l = n`` without it; mt = m, or m +
m (m + 1) / 2 with the quadratic tail, PAPER-NOTES 38); weights (C, n), centers (C, m), widths
(C), P_lambda0 (l, l), the linear part's covariance, and per-neuron blocks (C, b, b) in winner
mode, or the full P (l + C b, l + C b) in full mode; with the joint output-weight filter
(PAPER-NOTES 22) P_lambda0 is the output block (l + C n, l + C n) over [lambda_0, A, lambda_1,
..., lambda_C] and the per-neuron blocks hold [c_z, beta_z] only, (C, m + 1, m + 1); the ring
buffers of (5) (M), of R (l_v, n), of q (l_eta); the state of the "vb" noise estimator
(VB_SIZE(n): alpha, beta (n), the last whitened innovation u (n), the running moments c0, c1 and
q; see ``kalman``); with relative thresholds, the running input statistics (STATS_SIZE(m):
samples counted, mean (m), variance (m); see ``growth.update_input_statistics``); the float
configuration vector (the C step's scratch is its own).

int buffer: the header below, the consecutive-low counters of pruning (C), then the int
configuration vector. Keeping the configuration inside the buffers keeps the compiled
step's argument list (and so its call overhead) short.
"""

import math

import numpy as np

# header of the int buffer
N_NEURONS, N_SEEN, N_ERRORS, N_R, N_Q, CAPACITY = 0, 1, 2, 3, 4, 5
OFF_BIAS, OFF_WEIGHTS, OFF_CENTERS, OFF_WIDTHS, OFF_P0, OFF_PB, OFF_PF = 6, 7, 8, 9, 10, 11, 12
# slot 17 held the numba kernels' scratch offset: the C step has scratch of its own
OFF_ERR, OFF_R, OFF_Q, OFF_CFGF, OFF_COUNTS, OFF_CFGI = 13, 14, 15, 16, 18, 19
OFF_VB, N_GATED, N_GATE_RUN = 20, 21, 22  # the "vb" state; gated samples, consecutive ones
OFF_STATS = 23  # the running input statistics of the relative thresholds (PAPER-NOTES 20)
HEADER = 24

# the "vb" estimator's segment: alpha, then beta (n), u (n), then c0, c1, q
VB_ITERATIONS = 2  # fixed-point iterations of the "vb" estimate of R per step


def vb_size(n):
    """Floats of the "vb" estimator's state: alpha, beta (n), u (n), c0, c1, q."""
    return 2 * n + 4


def stats_size(m, relative):
    """Floats of the running input statistics: count, mean (m), variance (m); 0 without
    relative thresholds."""
    return 1 + 2 * m if relative else 0

# float configuration vector
(E1, E2, E3, D_MAX, D_MIN, D_DECAY, DELTA, GAMMA, P0, R0, Q0, R_FLOOR, Q_FLOOR, W_FLOOR,
 LR, RHO_V, DRIFT_GAIN, DRIFT_SMOOTH, GATE, Q_MIN, Q_MAX, STATS_WEIGHT, Q_RATIO) = range(23)
CFG_F = 23  # followed by the m input scales

# int configuration vector
(C_N, C_M, C_RMS, C_XI, C_LV, C_LETA, C_WINNER, C_ADAPTIVE, C_LMS, C_PRUNING,
 C_SCHEDULE, C_VB, C_GATED, C_PATIENCE, C_RELATIVE, C_JOINT, C_TAIL_BLOCKS) = range(17)
CFG_I = 17


def linear_size(n, tail):
    """Floats of the linear part: lambda_0 (n), and A (n, mt) with a tail of width ``tail`` = mt
    (0: none)."""
    return n * (1 + int(tail))


def output_block_size(n, m, capacity, tail, joint):
    """Side of the stored P_lambda0: the linear part's l, or l + C n with the joint
    output-weight filter (PAPER-NOTES 22)."""
    return linear_size(n, tail) + (capacity * n if joint else 0)


def unit_block_size(n, m, joint):
    """Side of a neuron's stored block in winner mode: n + m + 1 ([lambda_z, c_z, beta_z]), or
    m + 1 ([c_z, beta_z]) with the joint output-weight filter (PAPER-NOTES 22)."""
    return m + 1 if joint else n + m + 1


SEGMENT_SLOTS = {"linear": OFF_BIAS, "weights": OFF_WEIGHTS, "centers": OFF_CENTERS,
                 "widths": OFF_WIDTHS, "P0": OFF_P0, "Pb": OFF_PB, "Pf": OFF_PF,
                 "err_ring": OFF_ERR, "r_ring": OFF_R, "q_ring": OFF_Q, "vb": OFF_VB,
                 "stats": OFF_STATS, "cfg_f": OFF_CFGF}
"""The int buffer's header slot that holds each float segment's offset (the kernels read it)."""


def layout(n, m, capacity, rms_window, lv, leta, winner_only, n_cfg_f, tail=0,
           relative=False, joint=False):
    """The float buffer as one table: ``(name, shape)`` of each segment, in memory order (see
    the module docstring). Sizes, offsets, views and reallocation all read it."""
    b = n + m + 1
    nl = linear_size(n, tail)
    nu = nl + capacity * b
    no, bz = output_block_size(n, m, capacity, tail, joint), unit_block_size(n, m, joint)
    return (("linear", (nl,)), ("weights", (capacity, n)), ("centers", (capacity, m)),
            ("widths", (capacity,)),
            ("P0", (no, no) if winner_only else (0, 0)),
            ("Pb", (capacity, bz, bz) if winner_only else (0, b, b)),
            ("Pf", (0, 0) if winner_only else (nu, nu)),
            ("err_ring", (rms_window,)), ("r_ring", (lv, n)), ("q_ring", (leta,)),
            ("vb", (vb_size(n),)), ("stats", (stats_size(m, relative),)),
            ("cfg_f", (n_cfg_f,)))


def allocate(segments, cfg_f, cfg_i):
    """Zeroed state buffers laid out by ``segments`` (:func:`layout`), with their offsets and
    config filled in."""
    sizes = [math.prod(shape) for _, shape in segments]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    capacity = dict(segments)["widths"][0]
    fstate = np.zeros(int(offsets[-1]))
    istate = np.zeros(HEADER + capacity + cfg_i.shape[0], dtype=np.int64)
    istate[CAPACITY] = capacity
    for (name, _), offset in zip(segments, offsets, strict=False):
        istate[SEGMENT_SLOTS[name]] = offset
    istate[OFF_COUNTS] = HEADER
    istate[OFF_CFGI] = HEADER + capacity
    at = int(istate[OFF_CFGF])
    fstate[at : at + cfg_f.shape[0]] = cfg_f
    istate[HEADER + capacity :] = cfg_i
    return fstate, istate


def view_shapes(segments, n):
    """The shape of every named view of :func:`views`: each segment's, ``bias`` (n,) and
    ``tail`` (n, mt or 0) inside ``linear``, and ``counts`` (C,) in the int buffer."""
    shapes = dict(segments)
    nl = shapes["linear"][0]
    return {**shapes, "bias": (n,), "tail": (n, (nl - n) // n), "counts": shapes["widths"]}


def views(fstate, istate, segments, n):
    """Named numpy views into the buffers (shared memory, no copies), by ``segments``: each
    segment, ``bias`` and ``tail`` (lambda_0 and A inside ``linear``) and ``counts``."""
    v = {}
    for name, shape in segments:
        start = int(istate[SEGMENT_SLOTS[name]])
        v[name] = fstate[start : start + math.prod(shape)].reshape(shape)
    shapes = view_shapes(segments, n)
    v["bias"] = v["linear"][:n]
    v["tail"] = v["linear"][n:].reshape(shapes["tail"])
    v["counts"] = istate[HEADER : HEADER + shapes["counts"][0]]
    return v


WHOLE, ROWS, OUTPUT_BLOCK, FULL_BLOCK = "whole", "rows", "output block", "full block"
FILE_ARRAYS = (
    ("bias", "bias", WHOLE), ("weights", "weights", ROWS), ("centers", "centers", ROWS),
    ("widths", "widths", ROWS), ("tail", "tail", WHOLE), ("input_stats", "stats", WHOLE),
    ("P_lambda0", "P0", OUTPUT_BLOCK), ("P_blocks", "Pb", ROWS), ("P_full", "Pf", FULL_BLOCK),
    ("error_window", "err_ring", WHOLE), ("measurement_noise_window", "r_ring", WHOLE),
    ("process_noise_window", "q_ring", WHOLE), ("low_counts", "counts", ROWS),
    ("vb_state", "vb", WHOLE))
"""Each float or per-neuron array of a learner's state as a learner file names it, the view
(:func:`views`) that holds it and the part of that view which holds L neurons' state: the
whole view, its first L rows, the leading (no, no) block of the output covariance, or the
leading (nu, nu) block of the full covariance (an empty covariance of the other strategy
stays empty). State arrays, file shapes, loading and reallocation all read this table."""


def held_part(rule, L, no, nu):
    """The index of the part of a view that holds L neurons' state (:data:`FILE_ARRAYS`), with
    ``no`` the side of the output block and ``nu`` the side of the full covariance at L."""
    return {WHOLE: (), ROWS: (slice(0, L),), OUTPUT_BLOCK: (slice(0, no),) * 2,
            FULL_BLOCK: (slice(0, nu),) * 2}[rule]


def held_shape(shape, rule, L, no, nu):
    """The shape of the part :func:`held_part` takes of a view of ``shape`` once the buffers
    hold L neurons (a view the strategy leaves empty, such as P_blocks in full mode, stays
    empty)."""
    if rule == WHOLE:
        return tuple(shape)
    if rule == ROWS:
        return (L if shape[0] else 0, *shape[1:])
    side = no if rule == OUTPUT_BLOCK else nu
    return (side, side) if shape[0] else (0, 0)
