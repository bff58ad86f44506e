"""Accuracy, size and speed of one-pass online learners (ours and the peers a user would pick).

Protocol, fixed before any test figure was looked at:

- Each learner sees the training stream once, in order, one sample at a time ("test, then
  train": it predicts each sample before learning it; for EMRAN ``learn_one`` returns that
  prediction, the others call their predict method then their learn method).
- Tuning: every learner gets the same budget, a grid of :data:`GRID_SIZE` candidates (its
  library default, or our preset, first). The candidate with the lowest *prequential* RMSE on
  the training stream wins; its model, trained by that same pass, is then scored once on the
  test set. No test data is used to choose. Abalone is tuned on shuffle 0 and the choice is
  kept for every shuffle. Quick mode skips tuning (defaults only) and shrinks the problems
  (Abalone: 1000 training samples, 3 shuffles).
- Time per sample: the training pass is timed in blocks of :data:`BLOCK` samples; the table
  gives the median over blocks (min-max beside), the first block (first calls, caches) is
  left out; for Abalone the per-shuffle means over shuffles.
- Abalone's scaling: each column by its range over the whole table (``datasets.abalone``,
  issue 9's protocol, which set its targets). Until 2026-12-20 this bench scaled each shuffle
  by its training set's range instead; the change was made after those results had been seen,
  to measure the target on the protocol that defined it, and the recommended preset's figure
  under the stricter training-range scaling stays in the report beside it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from emran.bench import datasets
from emran.bench._timing import Section, markdown_table
from emran.extras import installed
from emran.network import EMRAN, EMRANConfig

__all__ = ["BLOCK", "EQUAL_SIZES", "GRID_SIZE", "Learner", "PerOutput", "equal_size", "learners",
           "one_pass", "run"]

BLOCK = 100
GRID_SIZE = 3
ONLINE_TARGETS = {"Hermite": (0.002, 20), "Mackey-Glass": (0.015, 25), "Abalone": (0.078, 25)}
"""Issue 9's targets for the recommended preset, one pass: (test RMSE, neurons), each at
<= ONLINE_US us per sample."""
ONLINE_US = 5.0
ONLINE = "EMRAN online (vb)"
"""The recommended preset's row; its target lines use its default candidate (the preset as it
is), never the grid's choice: per-dataset tuning is what issue 9 rules out."""
EQUAL_SIZES = (12, 25, 50)
"""Sizes (hidden units) at which the fixed-size peers are set beside EMRAN (issue 9)."""
ANCHORS = (("MRAN (GAP-RBF paper)", 0.0837, "87.6 neurons"),
           ("GAP-RBF", 0.0966, "23.6 neurons"), ("OS-ELM (sigmoid)", 0.075, "25 nodes"))


@dataclass
class Learner:
    """A named online learner: ``make(params, problem)`` builds a model with the protocol
    ``step(x, y) -> y_hat`` (predict, then learn), ``predict(X) -> (N,)`` and ``size() -> str``;
    ``grid`` holds the candidate ``params``, the default first."""

    name: str
    make: object
    grid: list = field(default_factory=list)
    peer: bool = False


# --------------------------------------------------------------------------- our presets
class _EMRANModel:
    def __init__(self, config, m):
        self.net = EMRAN(m, 1, config, seed=0)
        self.m = m

    def step(self, x, y):
        return self.net.learn_one(x, y).prediction[0]

    def predict(self, X):
        return self.net.predict(X)[:, 0]

    def size(self):
        L = self.net.n_neurons
        linear = 1 + (self.m if self.net.config.linear_tail else 0)  # lambda_0, and A
        return f"{L} neurons / {linear + L * (self.m + 2)} params", L


def _candidate(config, e3_scale, e1):
    """The preset with every distance threshold (E3, E3 max, E3 min) times ``e3_scale`` and,
    if ``e1`` is given, E1 = ``e1`` and E2 = 0.6 E1 (E2 stays 0 where the preset disables it)."""
    config = config.replace(distance_threshold=config.distance_threshold * e3_scale,
                            distance_max=config.distance_max * e3_scale,
                            distance_min=config.distance_min * e3_scale)
    if e1 is None:
        return config
    return config.replace(error_threshold=e1,
                          rms_threshold=0.6 * e1 if config.rms_threshold > 0 else 0.0)


def _emran(name, preset):
    def make(params, problem):
        return _EMRANModel(_candidate(preset, params["E3 scale"], params["E1"]),
                           problem.X.shape[1])
    return Learner(name, make, [{"E3 scale": s, "E1": e1}
                                for s, e1 in ((1.0, None), (2.0, None), (2.0, 0.05))])


# --------------------------------------------------------------------------- peers
class _RBFELMModel:
    """opensmc's RBF-ELM: fixed centres placed by Latin hypercube in a declared domain, here the
    training inputs' bounding box (what a user would declare); only the output weights learn."""

    def __init__(self, params, problem):
        from opensmc.estimators.rbf_elm import RBF_ELM

        self.model = RBF_ELM(n_input=problem.X.shape[1], n_hidden=params["n_hidden"],
                             x_min=problem.X.min(axis=0), x_max=problem.X.max(axis=0), seed=0)

    def step(self, x, y):
        return self.model.online_update(x, float(y[0]))

    def predict(self, X):
        return np.array([self.model.forward(x) for x in X])

    def size(self):
        L = self.model.n_hidden
        return f"{L} neurons / {L} trained weights", L


class _OSELMModel:
    """pyoselm's OS-ELM: its first fit needs a block of n_hidden samples (the OS-ELM
    initialisation phase); those are buffered and predicted as 0, the rest go one by one.
    One output gives floats (the protocol of the bench's problems); several outputs share the
    hidden layer and give arrays (pyoselm takes 2-D targets)."""

    def __init__(self, params, problem):
        from pyoselm import OSELMRegressor

        self.model = OSELMRegressor(n_hidden=params["n_hidden"], activation_func="sigmoid",
                                    random_state=0)
        self.n_init, self.buffer, self.ready = params["n_hidden"], [], False

    def _targets(self, Y):
        Y = np.asarray(Y, dtype=float)
        return Y[:, 0] if Y.shape[1] == 1 else Y

    def _out(self, y_hat, n):
        return float(y_hat[0]) if n == 1 else np.asarray(y_hat, dtype=float).reshape(n)

    def step(self, x, y):
        x2, y = x[None, :], np.atleast_1d(y)
        if not self.ready:
            self.buffer.append((x, y))
            if len(self.buffer) == self.n_init:
                X0 = np.array([b[0] for b in self.buffer])
                self.model.partial_fit(X0, self._targets([b[1] for b in self.buffer]))
                self.ready, self.buffer = True, []
            return self._out(np.zeros(y.size), y.size)
        y_hat = self._out(np.ravel(self.model.predict(x2)), y.size)
        self.model.partial_fit(x2, self._targets(y[None, :]))
        return y_hat

    def predict(self, X):
        out = np.asarray(self.model.predict(X), dtype=float)
        return out.ravel() if out.ndim == 1 or out.shape[1] == 1 else out

    def size(self):
        L = self.n_init
        return f"{L} nodes / {L} trained weights", L


class _RiverModel:
    def __init__(self, model, describe):
        self.model, self.describe = model, describe

    def step(self, x, y):
        d = dict(enumerate(x.tolist()))
        y_hat = self.model.predict_one(d)
        self.model.learn_one(d, float(y[0]))
        return y_hat

    def predict(self, X):
        return np.array([self.model.predict_one(dict(enumerate(x.tolist()))) for x in X])

    def size(self):
        return self.describe(self.model)


class _MLPModel:
    def __init__(self, params, problem):
        from sklearn.neural_network import MLPRegressor

        self.model = MLPRegressor(hidden_layer_sizes=(params["hidden"],),
                                  learning_rate_init=params["learning_rate_init"], random_state=0)
        self.fitted = False

    def step(self, x, y):
        x2 = x[None, :]
        y_hat = float(self.model.predict(x2)[0]) if self.fitted else 0.0
        self.model.partial_fit(x2, y[:1])
        self.fitted = True
        return y_hat

    def predict(self, X):
        return self.model.predict(X)

    def size(self):
        n = sum(c.size for c in self.model.coefs_) + sum(b.size for b in self.model.intercepts_)
        return f"{self.model.hidden_layer_sizes[0]} hidden / {n} params", None


def _river_knn(params, problem):
    from river import neighbors

    model = neighbors.KNNRegressor(
        n_neighbors=params["n_neighbors"],
        engine=neighbors.LazySearch(window_size=params["window_size"]))
    return _RiverModel(model, lambda m: (f"{params['window_size']} stored samples", None))


def _river_tree(params, problem):
    from river import tree

    model = tree.HoeffdingAdaptiveTreeRegressor(grace_period=params["grace_period"], seed=0)
    return _RiverModel(model, lambda m: (f"{m.n_nodes} nodes / {m.n_leaves} leaves", None))


def _river_rbf(params, problem):
    from river import feature_extraction, linear_model, optim

    k = params.get("n_components", 100)
    model = (feature_extraction.RBFSampler(gamma=params["gamma"], n_components=k, seed=0)
             | linear_model.LinearRegression(optimizer=optim.SGD(params["lr"]),
                                             intercept_lr=params["lr"]))
    return _RiverModel(model, lambda m: (f"{k} features / {k + 1} weights", k))


def learners(peers=True):
    """Our four presets, then every peer whose library imports (when ``peers``)."""
    ours = [_emran("EMRAN winner AEKF (paper)", EMRANConfig.paper()),
            _emran(ONLINE, EMRANConfig.online()),
            _emran("EMRAN winner EKF", EMRANConfig.paper(adaptive=False)),
            _emran("MRAN full EKF", EMRANConfig.mran()),
            _emran("RAN (LMS)", EMRANConfig.ran())]
    if not peers:
        return ours
    out = list(ours)
    if installed("opensmc.estimators.rbf_elm"):
        out.append(Learner("opensmc RBF-ELM", _RBFELMModel,
                           [{"n_hidden": h} for h in (50, 25, 100)], peer=True))
    if installed("pyoselm"):
        out.append(Learner("pyoselm OS-ELM", _OSELMModel,
                           [{"n_hidden": h} for h in (25, 50, 100)], peer=True))
    if installed("river"):
        out += [Learner("river KNNRegressor", _river_knn,
                        [{"n_neighbors": 5, "window_size": 50},
                         {"n_neighbors": 5, "window_size": 200},
                         {"n_neighbors": 10, "window_size": 200}], peer=True),
                Learner("river HoeffdingAdaptiveTree", _river_tree,
                        [{"grace_period": g} for g in (200, 50, 100)], peer=True),
                Learner("river RBFSampler + LinearRegression", _river_rbf,
                        [{"gamma": g, "lr": lr} for g, lr in ((1.0, 0.01), (1.0, 0.003),
                                                              (4.0, 0.001))], peer=True)]
    if installed("sklearn"):
        out.append(Learner("sklearn MLPRegressor.partial_fit", _MLPModel,
                           [{"hidden": 25, "learning_rate_init": lr}
                            for lr in (1e-3, 1e-2, 3e-2)], peer=True))
    return out


class PerOutput:
    """One scalar online learner per output of n (the :class:`~emran.bench.accuracy.Learner`
    protocol: ``step(x, y) -> y_hat``, ``predict(X)``), as an estimator of the controller
    (``predict_one``, ``learn_one``) or as a multi-output learner of the bench (``step``).

    ``domain`` (rows, m) are inputs whose bounding box the learners are told (an RBF-ELM places
    its centres in it): the controller gives the (2, 3 n) box of chi(k), the bench its training
    inputs. A learner that is not ready (an OS-ELM buffering its first block) predicts
    0, as in the bench.
    """

    def __init__(self, learner, params: dict, n_outputs: int, domain: np.ndarray):
        problem = SimpleNamespace(X=np.asarray(domain, dtype=float))
        self.models = [learner.make(params, problem) for _ in range(n_outputs)]
        self.n_outputs = n_outputs

    def predict_one(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        out = np.zeros(self.n_outputs)
        for j, model in enumerate(self.models):
            if getattr(model, "ready", True):
                out[j] = float(np.ravel(model.predict(x[None, :]))[0])
        return out

    def step(self, x, y) -> np.ndarray:
        """Predict each output of ``x``, then learn ``y`` (test, then train); (n,)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return np.array([float(model.step(x, y[j:j + 1])) for j, model in enumerate(self.models)])

    def learn_one(self, x, y) -> None:
        self.step(x, y)

    def predict(self, X) -> np.ndarray:
        """(N, n): :meth:`predict_one` of each row of ``X``."""
        return np.array([self.predict_one(x) for x in np.asarray(X, dtype=float)])

    def size(self):
        """(description, the hidden units of all the learners or None if one does not count
        them), the protocol of :class:`Learner`."""
        units = [model.size()[1] for model in self.models]
        total = None if None in units else sum(units)
        return f"{self.n_outputs} learners, {total} units", total


# --------------------------------------------------------------------------- protocol
def _rmse(a, b):
    d = np.asarray(a, dtype=float).ravel() - np.asarray(b, dtype=float).ravel()
    value = float(np.sqrt(np.mean(d**2)))
    return value if math.isfinite(value) else math.inf


def one_pass(model, problem, score=_rmse):
    """Feed the training stream once; (prequential score, per-block us/sample, test score),
    the scores ``score(predictions, targets)`` (RMSE by default)."""
    X, Y = problem.X, problem.Y
    y_hat = np.empty(np.shape(Y))
    blocks = []
    with np.errstate(all="ignore"):
        for s in range(0, X.shape[0], BLOCK):
            e = min(s + BLOCK, X.shape[0])
            start = time.perf_counter()
            for i in range(s, e):
                y_hat[i] = model.step(X[i], Y[i])
            blocks.append((time.perf_counter() - start) / (e - s) * 1e6)
        test = score(model.predict(problem.X_test), problem.Y_test)
    return score(y_hat, Y), blocks[1:] or blocks, test


def _tuned(learner, problem, quick):
    """(params, model, prequential RMSE, block times, test RMSE) of the grid's best candidate,
    and the same tuple for the default candidate (the grid's first)."""
    best = default = None
    for params in learner.grid[:1] if quick else learner.grid:
        model = learner.make(params, problem)
        try:
            preq, blocks, test = one_pass(model, problem)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            preq, blocks, test = math.inf, [math.nan], math.inf
            model = f"failed: {err}"
        if default is None:
            default = (params, model, preq, blocks, test)
        if best is None or preq < best[2]:
            best = (params, model, preq, blocks, test)
    return best, default


def _params(params):
    return ", ".join(f"{k}={v}" for k, v in params.items())


def _us(values):
    v = np.asarray(values, dtype=float)
    return float(np.median(v)), float(np.min(v)), float(np.max(v))


def _synthetic(problem, roster, quick, progress):
    rows, data = [], {}
    for learner in roster:
        if progress is not None:
            progress(learner.name)
        (params, model, preq, blocks, test), default = _tuned(learner, problem, quick)
        size = model.size() if not isinstance(model, str) else (model, None)
        med, lo, hi = _us(blocks)
        data[learner.name] = {"params": params, "prequential_rmse": preq, "test_rmse": test,
                              "size": size[0], "neurons": size[1], "us_per_sample": med,
                              "us_min": lo, "us_max": hi, "peer": learner.peer}
        if learner.name == ONLINE:
            _, d_model, _, d_blocks, d_test = default
            d_size = d_model.size() if not isinstance(d_model, str) else (d_model, None)
            data[learner.name]["default"] = {"test_rmse": d_test, "neurons": d_size[1],
                                             "us_per_sample": _us(d_blocks)[0]}
        rows.append([learner.name, f"{test:.4f}", f"{preq:.4f}", size[0],
                     f"{med:.3g} ({lo:.3g}-{hi:.3g})", _params(params)])
    return rows, data


def _target_lines(name, data):
    peers = {k: v for k, v in data.items() if v["peer"] and math.isfinite(v["test_rmse"])}
    ours = data["EMRAN winner AEKF (paper)"]
    if not peers:
        return []
    best_name = min(peers, key=lambda k: peers[k]["test_rmse"])
    best = peers[best_name]
    ok_rmse = ours["test_rmse"] <= 1.1 * best["test_rmse"]
    ok_time = ours["us_per_sample"] <= best["us_per_sample"] / 5
    return [f"- {name}: best peer **{best_name}** (RMSE {best['test_rmse']:.4f}, "
            f"{best['us_per_sample']:.3g} us/sample); EMRAN winner AEKF RMSE "
            f"{ours['test_rmse']:.4f} ({ours['test_rmse'] / best['test_rmse']:.2f}x, target "
            f"<= 1.10x: {'met' if ok_rmse else '**missed**'}) at {ours['us_per_sample']:.3g} "
            f"us/sample ({best['us_per_sample'] / ours['us_per_sample']:.1f}x faster, target "
            f">= 5x: {'met' if ok_time else '**missed**'})."]


def _abalone(roster, quick, progress, path):
    n_shuffles, n_train = (3, 1000) if quick else (10, 3000)
    rows, data = [], {}
    for learner in roster:
        if progress is not None:
            progress(f"Abalone: {learner.name}")
        (params, *_), _ = _tuned(learner, datasets.abalone(path, n_train, seed=0), quick)
        tests, times, sizes, neurons = _shuffles(learner, params, n_shuffles, n_train, path)
        med, lo, hi = _us(times)
        mean_neurons = _mean_neurons(neurons)
        data[learner.name] = {"params": params, "test_rmse_mean": float(np.mean(tests)),
                              "test_rmse_std": float(np.std(tests)), "test_rmse": tests,
                              "sizes": sizes, "neurons_mean": mean_neurons,
                              "us_per_sample": med, "us_min": lo, "us_max": hi,
                              "peer": learner.peer}
        if learner.name == ONLINE:  # the preset as it is, for its target line
            d_tests, d_times, _, d_neurons = (
                (tests, times, sizes, neurons) if params == learner.grid[0]
                else _shuffles(learner, learner.grid[0], n_shuffles, n_train, path))
            t_tests, _, _, t_neurons = _shuffles(learner, learner.grid[0], n_shuffles, n_train,
                                                 path, scale="train")
            data[learner.name]["default"] = {"test_rmse_mean": float(np.mean(d_tests)),
                                             "neurons_mean": _mean_neurons(d_neurons),
                                             "us_per_sample": _us(d_times)[0],
                                             "train_scaled_rmse_mean": float(np.mean(t_tests)),
                                             "train_scaled_neurons_mean":
                                                 _mean_neurons(t_neurons)}
        size_cell = (f"{mean_neurons:.1f} neurons (mean)" if mean_neurons is not None
                     else sizes[0])
        rows.append([learner.name, f"{np.mean(tests):.4f} +- {np.std(tests):.4f}", size_cell,
                     f"{med:.3g} ({lo:.3g}-{hi:.3g})", _params(params)])
    return rows, data, n_shuffles, n_train


def _shuffles(learner, params, n_shuffles, n_train, path, scale="dataset"):
    """(test RMSEs, mean us per sample, sizes, neurons) of one candidate over the shuffles,
    the data scaled as ``datasets.abalone``'s ``scale`` says."""
    tests, times, sizes, neurons = [], [], [], []
    for seed in range(n_shuffles):
        problem = datasets.abalone(path, n_train, seed=seed, scale=scale)
        model = learner.make(params, problem)
        try:
            _, blocks, test = one_pass(model, problem)
            size = model.size()
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            blocks, test, size = [math.nan], math.inf, ("failed", None)
        tests.append(test)
        times.append(float(np.mean(blocks)))
        sizes.append(size[0])
        neurons.append(size[1])
    return tests, times, sizes, neurons


def _mean_neurons(neurons):
    return float(np.mean(neurons)) if all(n is not None for n in neurons) else None


def _online_line(name, rmse, neurons, us):
    """The sentence checking the recommended preset against :data:`ONLINE_TARGETS`."""
    t_rmse, t_neurons = ONLINE_TARGETS[name]
    ok = rmse <= t_rmse and (neurons if neurons is not None else math.inf) <= t_neurons
    return (f"- {name}: EMRAN online (vb) as it is (untuned) test RMSE {rmse:.4f} with "
            f"{neurons:.3g} neurons at "
            f"{us:.3g} us/sample (target <= {t_rmse:g} with <= {t_neurons} neurons, <= "
            f"{ONLINE_US:g} us): {'met' if ok and us <= ONLINE_US else '**missed**'}.")


def _fixed_size_roster(L, peers):
    """(name, make) of the learners set at L hidden units: EMRAN online capped at L (its
    size may stay below), and the fixed-size peers with L units, each with its library
    default (or first-grid) settings - the size is the axis, not a tuned choice."""
    roster = [(ONLINE, lambda p: _EMRANModel(EMRANConfig.online(max_neurons=L),
                                                          p.X.shape[1]))]
    if peers and installed("river"):
        roster.append(("river RBFSampler + LinearRegression",
                       lambda p: _river_rbf({"gamma": 1.0, "lr": 0.01, "n_components": L}, p)))
    if peers and installed("sklearn"):
        roster.append(("sklearn MLPRegressor.partial_fit",
                       lambda p: _MLPModel({"hidden": L, "learning_rate_init": 1e-2}, p)))
    if peers and installed("opensmc.estimators.rbf_elm"):
        roster.append(("opensmc RBF-ELM", lambda p: _RBFELMModel({"n_hidden": L}, p)))
    if peers and installed("pyoselm"):
        roster.append(("pyoselm OS-ELM", lambda p: _OSELMModel({"n_hidden": L}, p)))
    return roster


def equal_size(problems, peers=True, sizes=EQUAL_SIZES, progress=None):
    """Holdout and prequential RMSE of every learner of :func:`_fixed_size_roster` at each
    size on each problem; returns (markdown lines, data). The claim sentences are computed
    from the table: at each size, EMRAN against the best peer of that size."""
    data, lines = {}, []
    header = ["problem", "units", "learner", "test RMSE", "prequential RMSE", "size",
              "us/sample"]
    rows = []
    for problem in problems:
        data[problem.name] = {}
        for L in sizes:
            cell = data[problem.name][L] = {}
            for name, make in _fixed_size_roster(L, peers):
                if progress is not None:
                    progress(f"equal size {problem.name} L={L}: {name}")
                model = make(problem)
                try:
                    preq, blocks, test = one_pass(model, problem)
                    size = model.size()
                except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                    preq, blocks, test, size = math.inf, [math.nan], math.inf, ("failed", None)
                med = _us(blocks)[0]
                cell[name] = {"test_rmse": test, "prequential_rmse": preq, "size": size[0],
                              "units": size[1], "us_per_sample": med}
                rows.append([problem.name, L, name, f"{test:.4f}", f"{preq:.4f}", size[0],
                             f"{med:.3g}"])
            ours = cell[ONLINE]
            others = {k: v for k, v in cell.items()
                      if k != ONLINE and math.isfinite(v["test_rmse"])}
            if others:
                best = min(others, key=lambda k: others[k]["test_rmse"])
                ratio = ours["test_rmse"] / others[best]["test_rmse"]
                verdict = ("more accurate than" if ratio < 1.0 else "less accurate than")
                lines.append((ratio < 1.0, len(lines),
                    f"- {problem.name}, {L} units: EMRAN online ({ours['units']} neurons) test "
                    f"RMSE {ours['test_rmse']:.4f} is {verdict} the best {L}-unit peer, "
                    f"{best} ({others[best]['test_rmse']:.4f}; ratio {ratio:.2f}); "
                    f"prequential {ours['prequential_rmse']:.4f} against "
                    f"{others[best]['prequential_rmse']:.4f}."))
    table = markdown_table(header, rows)
    lines = [text for *_, text in sorted(lines)]  # the cells EMRAN loses first
    return ["### At equal size", "",
            "Each learner set at the same number of hidden units (EMRAN online capped at it; "
            "its size after the pass beside), one pass, test then train; test RMSE on the "
            "held-out set beside the prequential RMSE of the pass (river's protocol). Peers "
            "at their default settings: RBFSampler gamma 1, SGD step 0.01; MLP step 1e-2.",
            "", table, "", *lines, ""], data


def run(quick=False, peers=True, progress=None, abalone_path=None):
    """The three synthetic problems and Abalone for our presets and (with ``peers``) the peers."""
    roster = learners(peers)
    if quick:
        problems = [datasets.hermite_problem(500, 300, seed=0),
                    datasets.mackey_glass_problem(800, 200),
                    datasets.system_identification_problem(1000, 500, seed=0),
                    datasets.drifting_problem(1000, 200, seed=0)]
    else:
        problems = [datasets.hermite_problem(2000, 1000, seed=0),
                    datasets.mackey_glass_problem(3000, 500),
                    datasets.system_identification_problem(5000, 1000, seed=0),
                    datasets.drifting_problem(4000, 500, seed=0)]
    text = [
        "One pass over each training stream, one sample at a time, then test RMSE on held-out "
        "data. " + " ".join(line.strip() for line in __doc__.split("Protocol, fixed before any "
                                                               "test figure was looked at:")[1]
                            .split("\n") if line.strip()),
        "", "Candidates per learner (default first): EMRAN presets as they are, with every "
        "distance threshold (E3) doubled, and with E3 doubled and the error thresholds raised "
        "to a noise level (E1 = 0.05, E2 = 0.03; `E1=None` keeps the preset's); RBF-ELM 50, "
        "25, 100 and OS-ELM 25, 50, 100 hidden units; KNN (neighbours, window) (5, 50), "
        "(5, 200), (10, 200); Hoeffding tree grace period 200, 50, 100; RBFSampler (100 "
        "features) + SGD linear model (gamma, step) (1, 0.01), (1, 0.003), (4, 0.001) (a "
        "first grid with steps 0.01 and 0.05 diverged on the training streams of every problem "
        "but Hermite and was replaced, on training error alone); MLP (25 "
        "relu units, adam) initial step 1e-3, 1e-2, 3e-2. Peers whose library is not "
        "installed are left out. RBF-ELM places its fixed centres in the training inputs' "
        "bounding box; pyoselm's OS-ELM needs an initial block of as many samples as hidden "
        "units (predicted as 0 in its prequential error), then learns one sample at a time.",
        ""]
    data = {"quick": quick, "learners": [r.name for r in roster], "problems": {}}
    targets = []
    header = ["learner", "test RMSE", "prequential RMSE", "size", "us/sample", "chosen"]
    for problem in problems:
        rows, pdata = _synthetic(problem, roster, quick, progress)
        data["problems"][problem.name] = pdata
        text += [f"### {problem.name} ({problem.X.shape[0]} training, "
                 f"{problem.X_test.shape[0]} test samples)", "", markdown_table(header, rows), ""]
        targets += _target_lines(problem.name, pdata)
        if problem.name in ONLINE_TARGETS:
            o = pdata[ONLINE]["default"]
            targets.append(_online_line(problem.name, o["test_rmse"], o["neurons"],
                                        o["us_per_sample"]))
    try:
        datasets.abalone(abalone_path, seed=0)
    except FileNotFoundError:
        where = datasets.abalone_path(abalone_path)
        text += ["### Abalone", "", f"Skipped: no data file at `{where}` (set `EMRAN_ABALONE` "
                 "to the CSV's path).", ""]
        data["abalone"] = None
    else:
        rows, adata, n_shuffles, n_train = _abalone(roster, quick, progress, abalone_path)
        data["abalone"] = adata
        ours = adata["EMRAN winner AEKF (paper)"]
        ok = ours["test_rmse_mean"] <= 0.08 and (ours["neurons_mean"] or math.inf) <= 30
        text += [f"### Abalone ({n_train} training, 1177 test samples, {n_shuffles} shuffles; "
                 "tuned on shuffle 0)", "",
                 "Inputs and rings scaled to [0, 1] by each column's range over the whole "
                 "table (the UCI description's ranges; the protocol of the ELM literature and "
                 "of the targets below).", "",
                 markdown_table(["learner", "test RMSE (mean +- std)", "size", "us/sample",
                                 "chosen"], rows), "",
                 "Published anchors (recalled from the GAP-RBF and OS-ELM papers, not "
                 "verified; other protocols): " + "; ".join(
                     f"{n} {r} RMSE with {s}" for n, r, s in ANCHORS) + ".", ""]
        o = adata[ONLINE]["default"]
        targets.append(_online_line("Abalone", o["test_rmse_mean"], o["neurons_mean"],
                                    o["us_per_sample"]))
        targets.append(f"  With each shuffle scaled by its training set's min and max instead "
                       f"of the table's (a stricter protocol than the target's): test RMSE "
                       f"{o['train_scaled_rmse_mean']:.4f} with "
                       f"{o['train_scaled_neurons_mean']:.3g} neurons.")
        targets.append(f"- Abalone: EMRAN winner AEKF mean test RMSE "
                       f"{ours['test_rmse_mean']:.4f} with {ours['neurons_mean']:.1f} neurons "
                       f"(target <= 0.08 with <= 30 neurons): {'met' if ok else '**missed**'}.")
    equal_problems = [p for p in problems if p.name != "System identification"]
    try:
        equal_problems.append(datasets.abalone(abalone_path, 1000 if quick else 3000, seed=0))
    except FileNotFoundError:
        pass
    equal_text, data["equal_size"] = equal_size(
        equal_problems, peers, sizes=EQUAL_SIZES[:1] if quick else EQUAL_SIZES,
        progress=progress)
    text += equal_text
    text += ["### Targets", "", *(targets or ["- Without peers there is no target to check "
                                              "on the synthetic problems."])]
    return Section("Accuracy, size and speed against online learners", "\n".join(text), data)
