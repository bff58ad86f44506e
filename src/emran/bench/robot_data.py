"""Learning a robot arm's inverse dynamics online: what a robot actually streams (issue 25).

The streams (inputs q, qd, qdd of every joint -> the torques of every joint):

- **SARCOS**: the GPML SARCOS test file (:func:`emran.bench.datasets.sarcos`), 4449 rows of a
  real 7-joint arm in the order they were recorded; every fifth row (:data:`HOLD_OUT`) is held out
  (rows of the same trajectories), the others are streamed once in file order ("recorded"),
  then once in a shuffled order (seed 0), the same rows either way.
- **Pinocchio**: the inverse dynamics (22) tau = B(q) qdd + C(q, qd) qd + G(q) + F_v qd (Pinocchio's
  RNEA plus the joints' viscous friction; a voltage-driven arm's back-EMF belongs to its motor,
  not to the joint's torque) of a built-in robot along the project's own training references
  (:func:`emran.trajectory.training_references` in the robot's reference box, 4 of 60 s,
  every fourth sample (:data:`SUBSAMPLE`) of T = 0.01 s), with sensor noise on every input and
  on the torque (:data:`NOISE`); and the same stream with the robot's rated payload at the
  flange from the stream's middle on (a real change of the function; the links unchanged),
  scored on the rows held out of the second half.

Protocol, fixed before any figure was looked at:

- Every learner sees the inputs and the torques standardised by the training rows' mean and
  standard deviation (the scales a user who knows their arm would declare), except the rows
  marked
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
- Two rows were added after the first run had shown the preset forgetting in recorded order:
  "without drift model" (the preset with q held at 1e-8) and "declared ranges". They are
  diagnoses of where the loss comes from (PAPER-NOTES 30), not candidates chosen on these
  streams, and the verdicts leave them out.
- Two candidates were added later, each chosen away from these streams: the
  ``EMRANConfig.trajectory()`` preset, one net per joint (chosen on the seed-1 Pinocchio
  streams by ``tools/choose_trajectory_preset.py``, PAPER-NOTES 32; one net for all joints
  would hold a joint output block of some 500 parameters), and the online preset as one net
  with the tail's covariance per output (``tail_per_output``, PAPER-NOTES 31: a choice of
  cost, made on timings).
- Stop 30 widened that procedure's grid to the growth thresholds (PAPER-NOTES 33), still on
  the seed-1 streams alone, and added the row "told the change" on the payload stream: the
  trajectory preset whose nets forget (:meth:`EMRAN.forget`, :data:`FORGETTING`, chosen on
  the seed-1 payload stream) at the row where the payload is attached, as a robot that knows
  when it grasps would. No peer is told, so that row has a verdict of its own and the
  stream's verdict leaves it out. A drift test that finds the change unaided is not built:
  the two tried failed on stationary streams (PAPER-NOTES 33).
- Stop 36 gave the tail the inputs' products (``tail_degree=2``, PAPER-NOTES 38), chosen for
  the trajectory preset by a fourth stage of the same procedure on the seed-1 streams. The
  preset before it stays as the row "linear tail". The quadratic tail is a feature no peer
  has, so beside it stands a simpler method made of it: "the tail alone", recursive least
  squares on the same quadratic features with no unit ever grown (the batch quadratic
  floor's model, learned in one pass). Each verdict says whether EMRAN's units beat it; where
  they do not, the simpler method is as good and the verdict says so.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from emran.bench import datasets
from emran.bench._timing import Section, markdown_table
from emran.bench.accuracy import PerOutput, learners, one_pass
from emran.extras import installed
from emran.network import EMRAN, EMRANConfig, Standardized
from emran.robots.uncertainty import Uncertainty

__all__ = ["FORGETTING", "HOLD_OUT", "NOISE", "Nets", "SIZE", "Stream", "normalised_mse",
           "pinocchio_stream", "run", "sarcos_streams", "test_nmse"]

HOLD_OUT = 5
"""Every HOLD_OUT-th row of a stream is held out for the test."""
SUBSAMPLE = 4
"""The Pinocchio streams keep every SUBSAMPLE-th sample of the T = 0.01 s references."""
SIZE = 50
"""Hidden units of every network of the comparison (EMRAN capped at it)."""
NOISE = {"q": float(Uncertainty.realistic().position_noise[0]),
         "qd": float(Uncertainty.realistic().velocity_noise[0]), "qdd": 0.05, "tau": 0.005}
"""Standard deviations of the Pinocchio streams' sensor noise: q (rad) and qd (rad/s) as
:meth:`emran.robots.Uncertainty.realistic`'s encoder and tachometer, qdd a filtered
derivative's (rad/s^2, chosen), tau a torque sensor's as a share of each joint's largest
torque along the stream."""
STEADY = {"drift_gain": 0.0, "process_noise0": 1e-8}
"""The preset's changes in the "without drift model" row: q held at a negligible 1e-8 instead of
driven by the whiteness test of the innovations (PAPER-NOTES 30)."""
NEVER_GROWS = 1e12
"""E1 of the "tail alone" row: no error is that large, so no unit grows (the tail learns
alone)."""
FORGETTING = 1.0
"""What each net forgets (:meth:`EMRAN.forget`) at a change it is told of, in the "told the
change" rows; chosen by ``tools/choose_trajectory_preset.py`` on a training stream
(PAPER-NOTES 33; 1.0 since the quadratic tail, PAPER-NOTES 38)."""
PEER_GRID = {"opensmc RBF-ELM": {"n_hidden": SIZE},
             "river KNNRegressor": {"n_neighbors": 5, "window_size": 200},
             "river HoeffdingAdaptiveTree": {"grace_period": 200}}
"""The peers of :func:`emran.bench.accuracy.learners` set beside EMRAN, with their settings."""


@dataclass(frozen=True)
class Stream:
    """A multi-output stream: training rows ``X`` (N, m), ``Y`` (N, n) in the order they are
    learned, held-out rows ``X_test``, ``Y_test``; ``order`` says which order that is;
    ``change`` the training row from which the function is another (None: it does not
    change)."""

    name: str
    order: str
    X: np.ndarray
    Y: np.ndarray
    X_test: np.ndarray
    Y_test: np.ndarray
    change: int | None = None

    def shuffled(self, seed: int = 0) -> Stream:
        """The same rows, learned in a random order (in which no row marks a change)."""
        p = np.random.default_rng(seed).permutation(self.X.shape[0])
        return Stream(self.name, "shuffled", self.X[p], self.Y[p], self.X_test, self.Y_test)


def held_out(name, X, Y, change: int | None = None) -> Stream:
    """A recorded-order :class:`Stream` of ``X``, ``Y`` with every :data:`HOLD_OUT`-th row held
    out. A stream whose function changes at row ``change`` is scored on the function it ends
    with: only held-out rows from ``change`` on are test rows, the others are dropped
    (neither learned nor tested)."""
    index = np.arange(X.shape[0])
    test = index % HOLD_OUT == HOLD_OUT - 1
    train = ~test
    if change is not None:
        test &= index >= change
    return Stream(name, "recorded", X[train], Y[train], X[test], Y[test],
                  None if change is None else int(np.count_nonzero(train[:change])))


def sarcos_streams(path=None, rows: int | None = None) -> list[Stream]:
    """The SARCOS file (its first ``rows`` rows, default all) in recorded order and shuffled
    (see the module docstring)."""
    if rows is not None and (isinstance(rows, bool) or not isinstance(rows, int)
                             or rows < 2 * HOLD_OUT):
        raise ValueError(f"rows: expected None or an integer >= {2 * HOLD_OUT}, got {rows!r}")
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

    from emran.robots import load
    from emran.robots.pinocchio_model import PinocchioModel, perturbed_model
    from emran.study.robot_setup import payload_for
    from emran.trajectory import reference_workspace, training_references

    if isinstance(references, bool) or not isinstance(references, int) or references < 1:
        raise ValueError(f"references: expected an integer >= 1, got {references!r}")
    arm = load(robot)
    nominal = PinocchioModel(arm)
    model = nominal.model
    refs = training_references(seed, n=references, dt=0.01, duration=60.0,
                               workspace=reference_workspace(arm.home, arm.q_limits))
    q = np.concatenate([r.q for r in refs])[::SUBSAMPLE]
    qd = np.concatenate([r.qd for r in refs])[::SUBSAMPLE]
    qdd = np.concatenate([r.qdd for r in refs])[::SUBSAMPLE]
    # the payload alone changes: no mass or inertia error on the links
    payload = Uncertainty(n_joints=arm.n_joints, payload_mass=payload_for(arm, nominal))
    loaded = perturbed_model(model, arm, payload, payload_on=True)
    middle = q.shape[0] // 2 if payload_change else q.shape[0]
    datas = {id(m): m.createData() for m in (model, loaded)}
    tau = np.empty_like(q)
    for k in range(q.shape[0]):
        truth = loaded if k >= middle else model
        tau[k] = pin.rnea(truth, datas[id(truth)], q[k], qd[k], qdd[k])  # B qdd + C qd + G, (22)
    # + F_v qd of (22), the joints' viscous friction; a voltage-driven arm's back-EMF is the
    # motor's, not the joint's torque
    tau += np.array(arm.actuation.viscous_damping) * qd
    rng = np.random.default_rng(seed)
    noisy = [a + rng.normal(0.0, NOISE[key], a.shape) for a, key in
             ((q, "q"), (qd, "qd"), (qdd, "qdd"))]
    tau = tau + rng.normal(0.0, 1.0, tau.shape) * NOISE["tau"] * np.abs(tau).max(axis=0)
    name = f"Pinocchio {robot}" + (", payload from the middle" if payload_change else "")
    return held_out(name, np.hstack(noisy), tau, change=middle if payload_change else None)


# --------------------------------------------------------------------------- learners
class Nets:
    """Learners on a stream's n outputs, as one: a single learner of all n (``nets`` of one),
    or one per output (``nets[j]`` learns output j). The bench's learner protocol (``step``,
    ``predict``, ``size``) and the batch one (``learn_many``, ``predict_many``). With
    ``forget`` = (row, amount), each learner forgets ``amount`` (:meth:`EMRAN.forget`) before
    it learns the ``step`` of training row ``row``."""

    def __init__(self, nets, forget=None):
        self.nets = list(nets)
        self.forget, self.rows = forget, 0

    def _columns(self, Y):
        return [Y] if len(self.nets) == 1 else [Y[..., j : j + 1] for j in range(len(self.nets))]

    def step(self, x, y):
        if self.forget is not None and self.rows == self.forget[0]:
            for net in self.nets:
                net.forget(self.forget[1])
        self.rows += 1
        return np.concatenate([net.learn_one(x, column).prediction
                               for net, column in zip(self.nets, self._columns(y), strict=True)])

    def learn_many(self, X, Y):
        for net, column in zip(self.nets, self._columns(Y), strict=True):
            net.learn_many(X, column)

    def predict_many(self, X):
        return np.hstack([net.predict_many(X) for net in self.nets])

    predict = predict_many

    def size(self):
        total = sum(net.n_neurons for net in self.nets)
        return f"{len(self.nets)} nets, {total} neurons", total


def _emran(config, m, n, per_joint, forget=None) -> Nets:
    """EMRAN with ``config`` on m inputs and n outputs: one net per joint (seeds 0..n-1) or
    one net for all (seed 0)."""
    return Nets([EMRAN(m, 1, config, seed=j) for j in range(n)] if per_joint
                else [EMRAN(m, n, config, seed=0)], forget)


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
        return f"{self.model.n_neurons} neurons", self.model.n_neurons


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
    """The (2, k) [min, max] of the training rows in raw units: the ranges a user declares
    (a constant column's widened by 1 about its value)."""
    mean, std = scale
    raw = unit * std + mean
    low, high = raw.min(axis=0), raw.max(axis=0)
    flat = high <= low
    return np.stack([np.where(flat, low - 0.5, low), np.where(flat, high + 0.5, high)])


def roster(stream, scale, peers=True):
    """(name, kind, make) of every learner set beside each other on ``stream``; kind is
    "ours", "simpler" (the trajectory preset's quadratic tail with no unit: a simpler method,
    to which the verdicts compare EMRAN's best row), "diagnosis" (a row added after the first
    results, left out of the verdicts),
    "told" (on a stream that changes: told when, which no peer is; a verdict of its own),
    "peer" (with ``peers``) or "batch"."""
    m, n = stream.X.shape[1], stream.Y.shape[1]
    preset = EMRANConfig.online(max_neurons=SIZE)
    steady = preset.replace(**STEADY)
    trajectory = EMRANConfig.trajectory(max_neurons=SIZE)
    linear = trajectory.replace(tail_degree=1)
    tail_alone = trajectory.replace(error_threshold=NEVER_GROWS)
    out = [("EMRAN online, one net", "ours", lambda: _emran(preset, m, n, False)),
           ("EMRAN online, one net, tail per output", "ours", lambda: _emran(
               preset.replace(tail_per_output=True), m, n, False)),
           ("EMRAN online, one net per joint", "ours", lambda: _emran(preset, m, n, True)),
           ("EMRAN trajectory, one net per joint", "ours", lambda: _emran(trajectory, m, n, True)),
           ("EMRAN trajectory, linear tail, one net per joint", "ours",
            lambda: _emran(linear, m, n, True)),
           ("the quadratic tail alone (no units), one per joint", "simpler",
            lambda: _emran(tail_alone, m, n, True)),
           ("EMRAN online, one net, raw units", "ours",
            lambda: _Raw(EMRAN(m, n, preset, seed=0), scale)),
           ("Standardized(EMRAN online), raw units", "ours",
            lambda: _Raw(Standardized(EMRAN(m, n, preset, seed=0)), scale)),
           ("Standardized(EMRAN online), declared ranges, raw units", "diagnosis",
            lambda: _Raw(Standardized(EMRAN(m, n, preset, seed=0), x_range=_raw_range(
                stream.X, scale[:2]), y_range=_raw_range(stream.Y, scale[2:])), scale)),
           ("EMRAN online without drift model, one net per joint", "diagnosis",
            lambda: _emran(steady, m, n, True))]
    if stream.change is not None:
        out.append(("EMRAN trajectory, one net per joint, told the change", "told",
                    lambda: _emran(trajectory, m, n, True, (stream.change, FORGETTING))))
    library = {learner.name: learner for learner in learners(peers=peers)}
    for name, params in PEER_GRID.items():
        if name in library:
            out.append((f"{name}, one per joint", "peer",
                        lambda learner=library[name], params=params: PerOutput(
                            learner, params, n, stream.X)))
    if "pyoselm OS-ELM" in library:  # one hidden layer for every output (2-D targets)
        out.append(("pyoselm OS-ELM, one net", "peer",
                    lambda: library["pyoselm OS-ELM"].make({"n_hidden": SIZE}, stream)))
    if installed("sklearn"):
        out += [("linear ridge (batch floor)", "batch", lambda: False),
                ("quadratic ridge (batch floor)", "batch", lambda: True)]
    return out


def test_nmse(config, stream, per_joint=True, forget=None) -> float:
    """The test nMSE of EMRAN with ``config`` on ``stream`` by this benchmark's protocol (the
    stream standardised by its training rows, one pass, test then train); with ``forget``
    (an amount), each net forgets it at the stream's change (told, as a robot knows when it
    grasps a payload)."""
    if forget is not None and stream.change is None:
        raise ValueError(f"forget: {stream.name} ({stream.order}) marks no change")
    unit, _ = _standardised(stream)
    model = _emran(config, unit.X.shape[1], unit.Y.shape[1], per_joint,
                   None if forget is None else (stream.change, forget))
    return one_pass(model, unit, score=normalised_mse)[2]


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
                  (stream.X_test - mx) / sx, (stream.Y_test - my) / sy, stream.change)
    return unit, (mx, sx, my, sy)


def evaluate(stream, peers=True, progress=None) -> dict:
    """Every learner of :func:`roster` on ``stream``: {name: {kind, test_nmse, prequential_nmse,
    us_per_sample, units}}."""
    unit, scale = _standardised(stream)
    out = {}
    for name, kind, make in roster(unit, scale, peers):
        if progress is not None:
            progress(f"{stream.name} ({stream.order}): {name}")
        if kind == "batch":
            out[name] = {"kind": kind, "test_nmse": normalised_mse(
                _ridge(unit, make()), unit.Y_test), "prequential_nmse": None,
                "us_per_sample": None, "units": None}
            continue
        try:
            model = make()
            preq, blocks, test = one_pass(model, unit, score=normalised_mse)
            units = model.size()[1]
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            preq, blocks, test, units = math.inf, [math.nan], math.inf, f"failed: {err}"
        out[name] = {"kind": kind, "test_nmse": test, "prequential_nmse": preq,
                     "us_per_sample": float(np.median(blocks)), "units": units}
    return out


def verdict(stream_name, order, rows, kind="ours") -> str:
    """The stream's sentence: the best EMRAN row of ``kind`` ("ours", or "told" for the rows
    told of the change) against the best equal-size online peer and the batch linear floor
    (both targets of issue 25)."""
    ours = {k: v for k, v in rows.items() if v["kind"] == kind}  # not the diagnoses
    peers = {k: v for k, v in rows.items() if v["kind"] == "peer"}
    best = min(ours, key=lambda k: ours[k]["test_nmse"])
    floor = rows.get("linear ridge (batch floor)")
    told = ", told the change (no peer is)" if kind == "told" else ""
    parts = [f"- {stream_name}, {order}{told}: best EMRAN row **{best}** test nMSE "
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
    for name, row in rows.items():
        if row["kind"] == "simpler" and kind == "ours":  # the told rows know more than it
            wins = ours[best]["test_nmse"] < row["test_nmse"]
            parts.append(f"{name} {row['test_nmse']:.3g} (" + (
                "the units add to it" if wins else "**the simpler method is as good**") + ")")
    return "; ".join(parts) + "."


def simpler_summary(results) -> list[str]:
    """The verdicts' first line, the unfavourable one: on how many streams the simpler method
    (the quadratic tail alone) is as good as the best EMRAN row, and at what share of its
    cost; ``results`` is :func:`run`'s {stream: {order: rows}}. Empty without the row."""
    pairs = []
    for orders in results.values():
        for rows in orders.values():
            simpler = [row for row in rows.values() if row["kind"] == "simpler"]
            ours = [row for row in rows.values() if row["kind"] == "ours"]
            if simpler and ours:
                pairs.append((min(ours, key=lambda row: row["test_nmse"]), simpler[0]))
    if not pairs:
        return []
    as_good = sum(simpler["test_nmse"] <= best["test_nmse"] for best, simpler in pairs)
    cost = float(np.median([best["us_per_sample"] / simpler["us_per_sample"]
                            for best, simpler in pairs]))
    return [f"- **A simpler method is as good on {as_good} of {len(pairs)} streams:** the "
            "quadratic tail alone (recursive least squares on the tail's features, no unit "
            "grown) scores no worse than EMRAN's best row there, and EMRAN's best row costs "
            f"{cost:.2g}x its time a sample (median). On these arms' inverse dynamics the "
            "quadratic map carries the fit and 50 units a joint in 18-21 inputs add little to "
            "it; EMRAN's lead over the equal-size peers below is its quadratic tail's, which "
            "no peer has (PAPER-NOTES 38)."]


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
        rows = evaluate(stream, peers, progress)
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
        if any(row["kind"] == "told" for row in rows.values()):
            verdicts.append(verdict(stream.name, stream.order, rows, kind="told"))
    text = ["### Verdicts", "", *simpler_summary(data), *verdicts, "", *text]
    return Section("Robot data: inverse dynamics as a robot streams it", "\n".join(text), data)
