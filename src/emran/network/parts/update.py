"""The parameter updates, the ``update`` slot: which parameters a step changes and the shape
of their covariance. EMRAN's winner update (16)-(19) with a block per neuron (PAPER-NOTES 13)
or with the output weights in one block (PAPER-NOTES 22), MRAN's full update (10)-(13), or
Platt's LMS; each owns the numpy reference of its covariance bookkeeping.

The reference methods take the learner's named views ``v`` (``emran.network._state.views``),
its :class:`Dims` and L, the neurons held; they write ``v`` in place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from emran.network import growth as gr
from emran.network import pruning as pr
from emran.network import rbf
from emran.network.parts.settings import Part


class Dims(NamedTuple):
    """A learner's sizes: m inputs, n outputs, nl floats of the linear part (n, or n (1 + mt)
    with the tail, PAPER-NOTES 19) and the tail's width mt (0: no tail; m, or
    m + m (m + 1) / 2 for the quadratic tail of PAPER-NOTES 38)."""

    m: int
    n: int
    nl: int
    tail: int

    @property
    def block(self):
        """b = n + m + 1, the parameters [lambda_z, c_z, beta_z] of a neuron."""
        return rbf.block_size(self.m, self.n)


def _unit_starts(d, L):
    """Where each neuron's block [lambda_z, c_z, beta_z] starts in w of (10), (L, 1)."""
    return d.nl + d.block * np.arange(L)[:, None]


def _output_weight_rows(d, L):
    """Where the output weights sit in w of (10): lambda_0 and A (the linear part), then each
    neuron's lambda_z, the first n of its block."""
    return np.r_[np.arange(d.nl), (_unit_starts(d, L) + np.arange(d.n)).ravel()]


def _active(v, L):
    return v["bias"], v["weights"][:L], v["centers"][:L], v["widths"][:L]


def _tail_of(v, d):
    return v["tail"] if d.tail else None


@dataclass(frozen=True)
class WinnerUpdate(Part):
    """EMRAN (16)-(19): the filter updates lambda_0 (and the tail) and the neuron nearest the
    input, with a block-diagonal P (PAPER-NOTES 13)."""

    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "winner"
    FILTERED: ClassVar[bool] = True  # a step is the (A)EKF's (the learner's _ekf_numpy)
    MODE: ClassVar[dict[str, object]] = {"winner_only": True, "update_rule": "ekf",
                                         "joint_output_weights": False}
    STATE: ClassVar[tuple[str, ...]] = ("P_lambda0", "P_blocks")

    def output_size(self, d, L):
        """Side of the output block P_lambda0 at L neurons: the linear part's."""
        return d.nl

    def output_rows(self, d, L):
        """Where the output block's parameters sit in w of (10)."""
        return np.arange(d.nl)

    def own_rows(self, d, L):
        """Where each neuron's own block sits in w of (10), (L, block side)."""
        return _unit_starts(d, L) + np.arange(d.block)

    def covariance(self, v, d, L):
        """P over w of (10), block-diagonal: the output block, then each neuron's own."""
        nu = d.nl + L * d.block
        P = np.zeros((nu, nu))
        out = self.output_rows(d, L)
        P[np.ix_(out, out)] = v["P0"][: out.size, : out.size]
        for z, own in enumerate(self.own_rows(d, L)):
            P[np.ix_(own, own)] = v["Pb"][z]
        return P

    def forget(self, v, d, L, amount):
        """Widen the variances of every output weight by ``amount``."""
        rows = np.arange(self.output_size(d, L))
        v["P0"][rows, rows] += amount
        outputs = np.arange(d.n)  # each neuron's block starts with its lambda_z
        v["Pb"][:L, outputs, outputs] += amount

    def enlarge(self, v, d, L, p0):
        """(14): the new neuron L gets its own block p0 I."""
        bz = v["Pb"].shape[1]
        v["Pb"][L] = gr.enlarge_covariance(np.zeros((0, 0)), bz, p0)  # (14), its own block

    def subproblem(self, v, d, xs, r, L):
        """(w*, P*, H*) of (17): lambda_0 (and A) and the winner r's parameters; the linear part
        alone before any neuron (r < 0)."""
        if r < 0:
            return (v["linear"].copy(), v["P0"][: d.nl, : d.nl].copy(),
                    rbf.linear_gradient(xs, d.n, d.tail))
        w, H = self._winner_parameters(v, d, xs, r, L)
        no = self.output_size(d, L)
        P = np.zeros((w.shape[0], w.shape[0]))
        # P* = blockdiag(P_lambda0, P_r), PAPER-NOTES 13 (P_lambda0 covers A too, PAPER-NOTES 19,
        # and every lambda_z with the joint block, PAPER-NOTES 22)
        P[:no, :no], P[no:, no:] = v["P0"][:no, :no], v["Pb"][r]
        return w, P, H

    def _winner_parameters(self, v, d, xs, r, L):
        bias, W, C, S = _active(v, L)
        w = rbf.pack_parameters(bias, W[r : r + 1], C[r : r + 1], S[r : r + 1],
                                _tail_of(v, d))  # (17)
        H = rbf.parameter_gradient(xs, W[r : r + 1], C[r : r + 1], S[r : r + 1], d.tail)
        return w, H

    def store(self, v, d, w, r, L, width_floor):
        """Write the updated w* back, keeping widths above the floor."""
        bias, W, C, S, A = rbf.unpack_parameters(w, d.m, d.n, d.tail)
        S = np.maximum(S, width_floor)
        v["bias"][:] = bias
        if A is not None:
            v["tail"][:] = A
        if r >= 0:
            v["weights"][r], v["centers"][r], v["widths"][r] = W[0], C[0], S[0]

    def commit(self, v, d, P_post, r, L, per_output):
        """Keep P+'s blocks: the output block (one block per output with ``per_output``,
        PAPER-NOTES 31) and the winner's own, the cross terms dropped (PAPER-NOTES 13)."""
        no = self.output_size(d, L)
        v["P0"][:no, :no] = P_post[:no, :no]
        if per_output:
            v["P0"][:no, :no] *= rbf.same_output(d.n, d.tail)
        if r >= 0:
            v["Pb"][r] = P_post[no:, no:]

    def remove(self, v, d, gone, keep, L):
        """Pruning: the gone neurons' blocks."""
        v["Pb"][: keep.size] = v["Pb"][keep]


@dataclass(frozen=True)
class JointOutputUpdate(WinnerUpdate):
    """The winner update with one covariance block over every output weight and the linear
    part, [lambda_0, A, lambda_1, ..., lambda_L], the winner's centre and width in a block of
    their own (PAPER-NOTES 22)."""

    kind: ClassVar[str] = "joint-output"
    MODE: ClassVar[dict[str, object]] = {"winner_only": True, "update_rule": "ekf",
                                         "joint_output_weights": True}

    def output_size(self, d, L):
        return d.nl + L * d.n

    def output_rows(self, d, L):
        return _output_weight_rows(d, L)

    def own_rows(self, d, L):
        return _unit_starts(d, L) + np.arange(d.n, d.block)

    def forget(self, v, d, L, amount):
        rows = np.arange(self.output_size(d, L))
        v["P0"][rows, rows] += amount

    def enlarge(self, v, d, L, p0):
        """(14) on the output block (lambda_L joins it), and [c_L, beta_L]'s own block."""
        no = self.output_size(d, L)
        v["P0"][: no + d.n, : no + d.n] = gr.enlarge_covariance(v["P0"][:no, :no], d.n, p0)
        super().enlarge(v, d, L, p0)

    def _winner_parameters(self, v, d, xs, r, L):
        # w* = [lambda_0, A, lambda_1..L, c_r, beta_r]
        bias, W, C, S = _active(v, L)
        G = rbf.neuron_gradient(xs, W[r], C[r], S[r])
        phi = rbf.hidden_outputs(xs, C, S)
        w = np.concatenate([v["linear"], W.ravel(), C[r], S[r : r + 1]])
        H = np.vstack([rbf.linear_gradient(xs, d.n, d.tail),
                       np.kron(phi[:, None], np.eye(d.n)),  # dy/dlambda_z = phi_z I, every z
                       G[d.n:]])  # dy/dc_r, dy/dbeta_r
        return w, H

    def store(self, v, d, w, r, L, width_floor):
        if r < 0:
            return super().store(v, d, w, r, L, width_floor)
        no = self.output_size(d, L)
        v["linear"][:] = w[: d.nl]
        v["weights"][:L] = w[d.nl : no].reshape(L, d.n)
        v["centers"][r] = w[no : no + d.m]
        v["widths"][r] = max(w[no + d.m], width_floor)

    def remove(self, v, d, gone, keep, L):
        """Pruning: the gone neurons' own blocks, and their lambda_z's rows and columns of the
        output block."""
        super().remove(v, d, gone, keep, L)
        no = self.output_size(d, L)
        P = pr.remove_parameters(v["P0"][:no, :no], pr.parameter_indices(gone, d.n, d.nl))
        v["P0"][: P.shape[0], : P.shape[0]] = P


@dataclass(frozen=True)
class FullUpdate(Part):
    """MRAN (10)-(13): the filter updates every parameter with the full covariance."""

    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "full"
    FILTERED: ClassVar[bool] = True
    MODE: ClassVar[dict[str, object]] = {"winner_only": False, "update_rule": "ekf",
                                         "joint_output_weights": False}
    STATE: ClassVar[tuple[str, ...]] = ("P_full",)

    def output_size(self, d, L):
        """No output block: the full P holds every parameter."""
        return 0

    def covariance(self, v, d, L):
        """P over w of (10), as held."""
        nu = d.nl + L * d.block
        return v["Pf"][:nu, :nu].copy()

    def forget(self, v, d, L, amount):
        """Widen the variances of every output weight, lambda_0, A and each lambda_z."""
        rows = _output_weight_rows(d, L)
        v["Pf"][rows, rows] += amount

    def enlarge(self, v, d, L, p0):
        """(14): P grows by p0 I for the new neuron's parameters."""
        nu, b = d.nl + L * d.block, d.block
        v["Pf"][: nu + b, : nu + b] = gr.enlarge_covariance(v["Pf"][:nu, :nu], b, p0)  # (14)

    def subproblem(self, v, d, xs, r, L):
        """(w, P, H) of (10), (12): every parameter."""
        bias, W, C, S = _active(v, L)
        nu = d.nl + L * d.block
        return (rbf.pack_parameters(bias, W, C, S, _tail_of(v, d)), v["Pf"][:nu, :nu].copy(),
                rbf.parameter_gradient(xs, W, C, S, d.tail))  # (10), (12)

    def store(self, v, d, w, r, L, width_floor):
        """Write every updated parameter back, keeping widths above the floor."""
        bias, W, C, S, A = rbf.unpack_parameters(w, d.m, d.n, d.tail)
        v["bias"][:] = bias
        if A is not None:
            v["tail"][:] = A
        v["weights"][:L], v["centers"][:L], v["widths"][:L] = W, C, np.maximum(S, width_floor)

    def commit(self, v, d, P_post, r, L, per_output):
        """Keep P+ whole."""
        v["Pf"][: P_post.shape[0], : P_post.shape[0]] = P_post

    def remove(self, v, d, gone, keep, L):
        """Pruning: the gone neurons' rows and columns of P."""
        nu = d.nl + L * d.block
        P = pr.remove_parameters(v["Pf"][:nu, :nu], pr.parameter_indices(gone, d.block, d.nl))
        v["Pf"][: P.shape[0], : P.shape[0]] = P


@dataclass(frozen=True)
class LMSUpdate(Part):
    """Platt's RAN: w += alpha H e (no filter), on every weight and centre (widths fixed), or
    with ``winner_only`` on lambda_0 and the winner's only. The covariance of the matching
    filter update (:class:`FullUpdate` or :class:`WinnerUpdate`) is kept as growth (14) and
    pruning shape it, unread."""

    learning_rate: float = 0.05
    winner_only: bool = False
    slot: ClassVar[str] = "update"
    kind: ClassVar[str] = "lms"
    FILTERED: ClassVar[bool] = False  # a step is :meth:`step`
    SETTING: ClassVar[dict[str, str]] = {"learning_rate": "learning_rate",
                                         "winner_only": "winner_only"}
    MODE: ClassVar[dict[str, object]] = {"update_rule": "lms", "joint_output_weights": False}

    @property
    def structure(self):
        """The filter update whose parameters and covariance this one keeps."""
        return WinnerUpdate() if self.winner_only else FullUpdate()

    def state(self):
        return self.structure.state()

    def output_size(self, d, L):
        return self.structure.output_size(d, L)

    def covariance(self, v, d, L):
        return self.structure.covariance(v, d, L)

    def enlarge(self, v, d, L, p0):
        self.structure.enlarge(v, d, L, p0)

    def subproblem(self, v, d, xs, r, L):
        return self.structure.subproblem(v, d, xs, r, L)

    def store(self, v, d, w, r, L, width_floor):
        self.structure.store(v, d, w, r, L, width_floor)

    def remove(self, v, d, gone, keep, L):
        self.structure.remove(v, d, gone, keep, L)

    def step(self, v, d, xs, e, r, L, width_floor):
        """The LMS step w += alpha H e, the widths' rows of H zeroed."""
        w, _, H = self.subproblem(v, d, xs, r, L)
        H[d.nl + d.block - 1 :: d.block] = 0.0  # Platt's RAN keeps the widths fixed
        self.store(v, d, w + self.learning_rate * (H @ e), r, L, width_floor)
