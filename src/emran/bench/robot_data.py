"""Learning a robot arm's inverse dynamics online: what a robot actually streams (issue 25).

The streams (inputs q, qd, qdd of every joint -> the torques of every joint):

- **SARCOS**: the GPML SARCOS test file (:func:`emran.bench.datasets.sarcos`), 4449 rows of a
  real 7-joint arm in the order they were recorded; every fifth row (:data:`HOLD_OUT`) is held out
  (rows of the same trajectories), the others are streamed once in file order ("recorded"),
  then once in a shuffled order (seed 0), the same rows either way.
- **Pinocchio**: the inverse dynamics tau = B(q) qdd + C(q, qd) qd + G(q) + F_v qd (Pinocchio's
  RNEA plus the description's damping) of a built-in robot along the project's own training
  references (:func:`emran.trajectory.training_references` in the robot's reference box, 4 of
  60 s, every fourth sample (:data:`SUBSAMPLE`) of T = 0.01 s), with sensor noise on every input and
  on the torque (:data:`NOISE`); and the same stream with the robot's rated payload at the
  flange from the stream's middle on (a real change of the function), scored on the rows held
  out of the second half.

Protocol, fixed before any figure was looked at:

- Every learner sees the inputs and the torques standardised by the training rows' mean and
  standard deviation (the ranges a user would declare for their arm), except the rows marked
  "raw units", which show what the learner does when it is not told (N m and rad as they are),
  or is told only each column's range ("declared ranges": the training rows' min and max).
- Test, then train, one sample at a time, one pass; the score is the normalised MSE on the
  held-out rows, the MSE of each joint divided by the variance of that joint's held-out
  torques, averaged over the joints (1 = predicting the mean; GPML's "standardised MSE").
  The prequential nMSE of the pass is beside it.
- Equal size: the networks are set at 50 hidden units (:data:`SIZE`) (EMRAN capped at it, its size
  after the pass beside), one net for all joints and one net per joint; RBF-ELM and OS-ELM
  at 50 units, river's KNN (5 neighbours in a window of 200) and adaptive Hoeffding
  tree at their defaults, one per joint; no tuning (the size is the axis, as in
  :func:`emran.bench.accuracy.equal_size`). Linear and quadratic ridge regression fitted on
  all the training rows at once are the batch floors.
- The verdict of a stream compares the best EMRAN row with the best equal-size online peer
  and with the batch linear floor.
- The row "without drift model" (the preset with q held at 1e-8) was added after the first run
  had shown the preset forgetting in recorded order: a diagnosis of where the forgetting comes
  from (PAPER-NOTES 30), not a candidate chosen on these streams.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass

import numpy as np

from emran.bench import datasets
from emran.bench._timing import Section, markdown_table
from emran.bench.accuracy import BLOCK, PerOutput, learners
from emran.extras import installed
from emran.network import EMRAN, EMRANConfig, Standardized

__all__ = ["HOLD_OUT", "NOISE", "SIZE", "Stream", "normalised_mse", "pinocchio_stream", "run",
           "sarcos_streams"]

HOLD_OUT = 5
"""Every HOLD_OUT-th row of a stream is held out for the test."""
SUBSAMPLE = 4
"""The Pinocchio streams keep every SUBSAMPLE-th sample of the T = 0.01 s references."""
SIZE = 50
"""Hidden units of every network of the comparison (EMRAN capped at it)."""
NOISE = {"q": 7.2e-4, "qd": 3.5e-3, "qdd": 0.05, "tau": 0.005}
"""Standard deviations of the Pinocchio streams' sensor noise: q (rad) and qd (rad/s) as
:meth:`emran.robots.Uncertainty.realistic`'s encoder and tachometer, qdd a filtered
derivative's (rad/s^2, chosen), tau a torque sensor's as a share of each joint's largest
torque along the stream."""
STEADY = {"drift_gain": 0.0, "process_noise0": 1e-8}
"""The preset's changes in the "without drift model" row: q held at a negligible 1e-8 instead of
driven by the whiteness test of the innovations (PAPER-NOTES 30)."""
PEER_GRID = {"opensmc RBF-ELM": {"n_hidden": SIZE},
             "river KNNRegressor": {"n_neighbors": 5, "window_size": 200},
             "river HoeffdingAdaptiveTree": {"grace_period": 200}}
"""The peers of :func:`emran.bench.accuracy.learners` set beside EMRAN, with their settings."""


@dataclass(frozen=True)
class Stream:
    """A multi-output stream: training rows ``X`` (N, m), ``Y`` (N, n) in the order they are
    learned, held-out rows ``X_test``, ``Y_test``; ``order`` says which order that is."""

    name: str
    order: str
    X: np.ndarray
    Y: np.ndarray
    X_test: np.ndarray
    Y_test: np.ndarray

    def shuffled(self, seed: int = 0) -> Stream:
        """The same rows, learned in a random order."""
        p = np.random.default_rng(seed).permutation(self.X.shape[0])
        return Stream(self.name, "shuffled", self.X[p], self.Y[p], self.X_test, self.Y_test)


def held_out(name, X, Y, test_from: int = 0) -> Stream:
    """A recorded-order :class:`Stream` of ``X``, ``Y`` with every :data:`HOLD_OUT`-th row held
    out; only held-out rows at index >= ``test_from`` are test rows (a stream whose function
    changes is scored on the function it ends with)."""
    index = np.arange(X.shape[0])
    test = index % HOLD_OUT == HOLD_OUT - 1
    train = ~test
    test &= index >= test_from
    return Stream(name, "recorded", X[train], Y[train], X[test], Y[test])


def sarcos_streams(path=None, rows: int | None = None) -> list[Stream]:
    """The SARCOS file (its first ``rows`` rows, default all) in recorded order and shuffled
    (see the module docstring)."""
    X, Y = datasets.sarcos(path)
    X, Y = X[:rows], Y[:rows]
    stream = held_out("SARCOS (real 7-joint arm)", X, Y)
    return [stream, stream.shuffled(0)]


def pinocchio_stream(robot: str, payload_change: bool = False, seed: int = 0,
                     references: int = 4) -> Stream:
    """The inverse dynamics of the built-in ``robot`` along ``references`` training references
    of 60 s, with the sensor noise of :data:`NOISE` (seed ``seed``), optionally with the rated
    payload from the middle on (see the module docstring)."""
    import pinocchio as pin

    from emran.robots.pinocchio_model import perturbed_model
    from emran.study.robot_setup import RobotSetup
    from emran.trajectory import training_references

    setup = RobotSetup(robot, quick=True)
    refs = training_references(seed, n=references, dt=0.01, duration=60.0,
                               workspace=setup.workspace)
    q = np.concatenate([r.q for r in refs])[::SUBSAMPLE]
    qd = np.concatenate([r.qd for r in refs])[::SUBSAMPLE]
    qdd = np.concatenate([r.qdd for r in refs])[::SUBSAMPLE]
    model = setup.model.model
    loaded = perturbed_model(model, setup.robot, setup.scenarios["payload"], payload_on=True)
    middle = q.shape[0] // 2 if payload_change else q.shape[0]
    datas = {id(m): m.createData() for m in (model, loaded)}
    tau = np.empty_like(q)
    for k in range(q.shape[0]):
        truth = loaded if k >= middle else model
        tau[k] = pin.rnea(truth, datas[id(truth)], q[k], qd[k], qdd[k])
    tau += setup.model.damping * qd
    rng = np.random.default_rng(seed)
    noisy = [a + rng.normal(0.0, NOISE[key], a.shape) for a, key in
             ((q, "q"), (qd, "qd"), (qdd, "qdd"))]
    tau = tau + rng.normal(0.0, 1.0, tau.shape) * NOISE["tau"] * np.abs(tau).max(axis=0)
    name = f"Pinocchio {robot}" + (", payload from the middle" if payload_change else "")
    return held_out(name, np.hstack(noisy), tau, test_from=middle if payload_change else 0)


# --------------------------------------------------------------------------- learners
class _Net:
    """EMRAN on the (standardised) stream: one net of n outputs, or one per output."""

    def __init__(self, config, m, n, per_joint):
        self.nets = ([EMRAN(m, 1, config, seed=j) for j in range(n)] if per_joint
                     else [EMRAN(m, n, config, seed=0)])

    def step(self, x, y):
        if len(self.nets) == 1:
            return self.nets[0].learn_one(x, y).prediction
        return np.array([net.learn_one(x, y[j:j + 1]).prediction[0]
                         for j, net in enumerate(self.nets)])

    def predict(self, X):
        return np.hstack([net.predict(X) for net in self.nets])

    def size(self):
        return sum(net.n_neurons for net in self.nets)


class _Raw:
    """A learner fed raw units: ``step`` and ``predict`` undo the stream's standardisation
    on the way in and redo it on the way out, so that its score is comparable."""

    def __init__(self, model, scale):
        self.model, (self.mx, self.sx, self.my, self.sy) = model, scale

    def step(self, x, y):
        return (self.model.learn_one(x * self.sx + self.mx, y * self.sy + self.my).prediction
                - self.my) / self.sy

    def predict(self, X):
        return (self.model.predict_many(X * self.sx + self.mx) - self.my) / self.sy

    def size(self):
        return self.model.n_neurons


class _Peer:
    """A peer of :func:`emran.bench.accuracy.learners`, one per output (:class:`PerOutput`)."""

    def __init__(self, learner, params, stream):
        self.model = PerOutput(learner, params, stream.Y.shape[1], stream.X)

    def step(self, x, y):
        return self.model.step(x, y)

    def predict(self, X):
        return np.array([self.model.predict_one(x) for x in X])

    def size(self):
        units = [model.size()[1] for model in self.model.models]
        return None if None in units else sum(units)


class _OneOSELM:
    """pyoselm's OS-ELM with every output on one hidden layer (it takes 2-D targets): the
    first block of n_hidden rows is buffered (predicted as 0), then one row at a time."""

    def __init__(self, n_hidden):
        from pyoselm import OSELMRegressor

        self.model = OSELMRegressor(n_hidden=n_hidden, activation_func="sigmoid", random_state=0)
        self.n_init, self.buffer, self.ready = n_hidden, [], False

    def step(self, x, y):
        if not self.ready:
            self.buffer.append((x, y))
            if len(self.buffer) == self.n_init:
                self.model.partial_fit(np.array([b[0] for b in self.buffer]),
                                       np.array([b[1] for b in self.buffer]))
                self.ready, self.buffer = True, []
            return np.zeros_like(y)
        y_hat = np.asarray(self.model.predict(x[None, :]), dtype=float).reshape(y.shape)
        self.model.partial_fit(x[None, :], y[None, :])
        return y_hat

    def predict(self, X):
        return np.asarray(self.model.predict(X), dtype=float).reshape(X.shape[0], -1)

    def size(self):
        return self.n_init


def _ridge(stream, quadratic):
    """The batch floor: ridge regression (alpha 1e-3) on every training row at once, on the
    inputs or on the inputs and their pairwise products."""
    from sklearn.linear_model import Ridge
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import PolynomialFeatures

    model = (make_pipeline(PolynomialFeatures(2), Ridge(alpha=1e-3)) if quadratic
             else Ridge(alpha=1e-3))
    model.fit(stream.X, stream.Y)
    return model.predict(stream.X_test)


def _raw_range(unit, scale):
    """The (2, k) [min, max] of the training rows in raw units: the ranges a user declares."""
    mean, std = scale
    raw = unit * std + mean
    return np.stack([raw.min(axis=0), raw.max(axis=0)])


def roster(stream, scale):
    """(name, kind, make) of every learner set beside each other on ``stream``; kind is
    "ours", "peer" or "batch"."""
    m, n = stream.X.shape[1], stream.Y.shape[1]
    preset = EMRANConfig.online(max_neurons=SIZE)
    steady = preset.replace(**STEADY)
    out = [("EMRAN online, one net", "ours", lambda: _Net(preset, m, n, False)),
           ("EMRAN online, one net per joint", "ours", lambda: _Net(preset, m, n, True)),
           ("EMRAN online, one net, raw units", "ours",
            lambda: _Raw(EMRAN(m, n, preset, seed=0), scale)),
           ("Standardized(EMRAN online), raw units", "ours",
            lambda: _Raw(Standardized(EMRAN(m, n, preset, seed=0)), scale)),
           ("Standardized(EMRAN online), declared ranges, raw units", "ours",
            lambda: _Raw(Standardized(EMRAN(m, n, preset, seed=0), x_range=_raw_range(
                stream.X, scale[:2]), y_range=_raw_range(stream.Y, scale[2:])), scale)),
           ("EMRAN online without drift model, one net per joint", "ours",
            lambda: _Net(steady, m, n, True))]
    peers = {learner.name: learner for learner in learners(peers=True)}
    for name, params in PEER_GRID.items():
        if name in peers:
            label = f"{name}, one per joint"
            out.append((label, "peer",
                        lambda learner=peers[name], params=params: _Peer(learner, params,
                                                                         stream)))
    if installed("pyoselm"):
        out.append(("pyoselm OS-ELM, one net", "peer", lambda: _OneOSELM(SIZE)))
    if installed("sklearn"):
        out += [("linear ridge (batch floor)", "batch", lambda: False),
                ("quadratic ridge (batch floor)", "batch", lambda: True)]
    return out


def normalised_mse(Y_hat, Y) -> float:
    """The mean over joints of MSE_j / var_j(Y) (1 = predicting the mean; inf if not finite)."""
    Y_hat, Y = np.asarray(Y_hat, dtype=float), np.asarray(Y, dtype=float)
    with np.errstate(all="ignore"):
        value = float(np.mean(np.mean((Y_hat - Y) ** 2, axis=0) / np.var(Y, axis=0)))
    return value if math.isfinite(value) else math.inf


def _standardised(stream):
    mx, sx = stream.X.mean(axis=0), stream.X.std(axis=0)
    my, sy = stream.Y.mean(axis=0), stream.Y.std(axis=0)
    sx, sy = np.where(sx > 0, sx, 1.0), np.where(sy > 0, sy, 1.0)
    unit = Stream(stream.name, stream.order, (stream.X - mx) / sx, (stream.Y - my) / sy,
                  (stream.X_test - mx) / sx, (stream.Y_test - my) / sy)
    return unit, (mx, sx, my, sy)


def one_pass(model, stream):
    """(prequential nMSE, per-block us/sample, test nMSE) of one test-then-train pass."""
    Y_hat = np.empty_like(stream.Y)
    blocks = []
    with np.errstate(all="ignore"):
        for s in range(0, stream.X.shape[0], BLOCK):
            e = min(s + BLOCK, stream.X.shape[0])
            start = time.perf_counter()
            for i in range(s, e):
                Y_hat[i] = model.step(stream.X[i], stream.Y[i])
            blocks.append((time.perf_counter() - start) / (e - s) * 1e6)
        test = normalised_mse(model.predict(stream.X_test), stream.Y_test)
    return normalised_mse(Y_hat, stream.Y), blocks[1:] or blocks, test


def evaluate(stream, progress=None) -> dict:
    """Every learner of :func:`roster` on ``stream``: {name: {kind, test_nmse, prequential_nmse,
    us_per_sample, units}}."""
    unit, scale = _standardised(stream)
    out = {}
    for name, kind, make in roster(unit, scale):
        if progress is not None:
            progress(f"{stream.name} ({stream.order}): {name}")
        if kind == "batch":
            out[name] = {"kind": kind, "test_nmse": normalised_mse(
                _ridge(unit, make()), unit.Y_test), "prequential_nmse": None,
                "us_per_sample": None, "units": None}
            continue
        model = make()
        try:
            preq, blocks, test = one_pass(model, unit)
            units = model.size()
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            preq, blocks, test, units = math.inf, [math.nan], math.inf, f"failed: {err}"
        out[name] = {"kind": kind, "test_nmse": test, "prequential_nmse": preq,
                     "us_per_sample": float(np.median(blocks)), "units": units}
    return out


def verdict(stream_name, order, rows) -> str:
    """The stream's sentence: the best EMRAN row against the best equal-size online peer and
    the batch linear floor (both targets of issue 25)."""
    ours = {k: v for k, v in rows.items() if v["kind"] == "ours"}
    peers = {k: v for k, v in rows.items() if v["kind"] == "peer"}
    best = min(ours, key=lambda k: ours[k]["test_nmse"])
    floor = rows.get("linear ridge (batch floor)")
    parts = [f"- {stream_name}, {order}: best EMRAN row **{best}** test nMSE "
             f"{ours[best]['test_nmse']:.3g}"]
    if peers:
        peer = min(peers, key=lambda k: peers[k]["test_nmse"])
        ok = ours[best]["test_nmse"] <= peers[peer]["test_nmse"]
        parts.append(f"best equal-size peer {peer} {peers[peer]['test_nmse']:.3g} (no worse: "
                     f"{'met' if ok else '**missed**'})")
    if floor is not None:
        ok = ours[best]["test_nmse"] < floor["test_nmse"]
        parts.append(f"batch linear floor {floor['test_nmse']:.3g} (below it: "
                     f"{'met' if ok else '**missed**'})")
    return "; ".join(parts) + "."


def _cell(value, digits=3):
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    return f"{value:.{digits}g}"


def _markdown(doc: str) -> str:
    """A docstring's paragraphs and bullets as markdown (Sphinx roles as code)."""
    doc = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", doc)
    blocks, lines = [], []
    for line in doc.strip().split("\n"):
        line = line.strip()
        if not line or line.startswith("- "):
            if lines:
                blocks.append(" ".join(lines))
            lines = [line] if line else []
            if not line:
                blocks.append("")
            continue
        lines.append(line)
    if lines:
        blocks.append(" ".join(lines))
    return "\n".join(blocks)


def streams(quick=False, sarcos_path=None) -> list[Stream]:
    """The SARCOS streams (when its file is found) and the Pinocchio streams (with the robots
    extra): the Puma 560's and the Panda's, the Puma's with the payload change (quick: the
    Puma's, one reference each, and SARCOS's first 1000 rows)."""
    out = []
    try:
        out += sarcos_streams(sarcos_path, rows=1000 if quick else None)
    except FileNotFoundError:
        pass
    if installed("pinocchio"):
        references = 1 if quick else 4
        for robot in ("puma560",) if quick else ("puma560", "panda"):
            recorded = pinocchio_stream(robot, references=references)
            out += [recorded, recorded.shuffled(0)]
        out.append(pinocchio_stream("puma560", payload_change=True, references=references))
    return out


def run(quick=False, peers=True, progress=None, sarcos_path=None):
    """Every stream of :func:`streams`, every learner of :func:`roster`."""
    text = [_markdown(__doc__.split("\n", 2)[2]), ""]
    data, verdicts = {}, []
    header = ["learner", "test nMSE", "prequential nMSE", "neurons", "us/sample"]
    found = streams(quick, sarcos_path)
    if not any(s.name.startswith("SARCOS") for s in found):
        where = datasets.sarcos_path(sarcos_path)
        text += [f"SARCOS skipped: no data file at `{where}` (set `EMRAN_SARCOS`).", ""]
    for stream in found:
        rows = evaluate(stream, progress)
        if not peers:
            rows = {k: v for k, v in rows.items() if v["kind"] != "peer"}
        data.setdefault(stream.name, {})[stream.order] = rows
        ordered = sorted(rows, key=lambda k: rows[k]["test_nmse"])
        text += [f"### {stream.name}, {stream.order} order ({stream.X.shape[0]} training rows, "
                 f"{stream.X_test.shape[0]} held out; {stream.X.shape[1]} inputs, "
                 f"{stream.Y.shape[1]} torques)", "",
                 markdown_table(header, [[k, _cell(rows[k]["test_nmse"]),
                                          _cell(rows[k]["prequential_nmse"]),
                                          _cell(rows[k]["units"]),
                                          _cell(rows[k]["us_per_sample"])] for k in ordered]),
                 ""]
        verdicts.append(verdict(stream.name, stream.order, rows))
    text = ["### Verdicts", "", *verdicts, "", *text]
    return Section("Robot data: inverse dynamics as a robot streams it", "\n".join(text), data)
