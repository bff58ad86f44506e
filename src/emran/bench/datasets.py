"""The regression problems of the learner benchmarks (and of the learner's own tests).

Every generator takes a seed and returns plain float64 arrays; a :class:`Problem` bundles a
training stream (seen once, in order) and a held-out test set.
"""

from __future__ import annotations

import csv
import itertools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["ABALONE_DEFAULT", "SARCOS_DEFAULT", "Problem", "abalone", "abalone_path", "hermite",
           "hermite_problem", "drifting_problem", "sarcos", "sarcos_path", "mackey_glass",
           "mackey_glass_problem", "system_identification", "system_identification_problem"]

ABALONE_DEFAULT = "../shared/data/abalone.csv"
"""Where ``abalone_path`` looks when neither an argument nor ``EMRAN_ABALONE`` names a file:
relative to the working folder, as the project's checkouts keep the shared data beside them
(run ``emran bench`` from the repository's root)."""
SARCOS_DEFAULT = "../shared/data/sarcos_inv_test.csv"
"""Where ``sarcos_path`` looks when neither an argument nor ``EMRAN_SARCOS`` names a file (as
:data:`ABALONE_DEFAULT`)."""
SARCOS_JOINTS = 7
SARCOS_MAX_ROWS = 50_000
"""The most rows :func:`sarcos` reads (the GPML training file has 44,484): a larger file is
refused rather than read whole."""
SARCOS_MAX_LINE = 2000
"""The most characters of one line of :func:`sarcos`'s file (28 numbers take about 300)."""


@dataclass(frozen=True)
class Problem:
    """A training stream ``X`` (N, m), ``Y`` (N, n) and a test set ``X_test``, ``Y_test``."""

    name: str
    X: np.ndarray
    Y: np.ndarray
    X_test: np.ndarray
    Y_test: np.ndarray


def hermite(x):
    """f(x) = 1.1 (1 - x + 2 x^2) exp(-x^2 / 2), elementwise.

    >>> float(hermite(0.0))
    1.1
    """
    x = np.asarray(x, dtype=float)
    return 1.1 * (1.0 - x + 2.0 * x**2) * np.exp(-(x**2) / 2.0)


def hermite_problem(n_train=2000, n_test=1000, seed=0):
    """x uniform in [-4, 4], target hermite(x); shapes (N, 1).

    >>> p = hermite_problem(10, 5, seed=1)
    >>> p.X.shape, p.Y_test.shape
    ((10, 1), (5, 1))
    """
    rng = np.random.default_rng(seed)
    X, X_test = rng.uniform(-4.0, 4.0, (n_train, 1)), rng.uniform(-4.0, 4.0, (n_test, 1))
    return Problem("Hermite", X, hermite(X), X_test, hermite(X_test))


def mackey_glass(n_samples, tau=17.0, h=0.1, x0=1.2, discard=1000):
    """Unit-time samples of dx/dt = 0.2 x(t - tau) / (1 + x(t - tau)^10) - 0.1 x(t), by RK4.

    Step ``h`` (tau / h and 1 / h must be whole), constant history ``x0``, the first ``discard``
    unit-time samples dropped (the transient). The delayed value at the half step is the mean of
    its two grid neighbours. Deterministic: no seed.

    >>> s = mackey_glass(5, discard=10)
    >>> s.shape, bool(np.all((s > 0.2) & (s < 1.5)))
    ((5,), True)
    """
    d, per = round(tau / h), round(1.0 / h)
    total = (n_samples + discard) * per
    x = np.empty(total + d + 1)
    x[: d + 1] = x0

    def f(xt, xd):
        return 0.2 * xd / (1.0 + xd**10) - 0.1 * xt

    for i in range(d, total + d):
        xd0, xd1 = x[i - d], x[i - d + 1]
        xdm = 0.5 * (xd0 + xd1)
        k1 = f(x[i], xd0)
        k2 = f(x[i] + 0.5 * h * k1, xdm)
        k3 = f(x[i] + 0.5 * h * k2, xdm)
        k4 = f(x[i] + h * k3, xd1)
        x[i + 1] = x[i] + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x[d::per][discard : discard + n_samples]


def mackey_glass_problem(n_train=3000, n_test=500):
    """Inputs x(t), x(t-6), x(t-12), x(t-18), target x(t+6); the test set follows the training
    stream in time.

    >>> p = mackey_glass_problem(20, 5)
    >>> p.X.shape, p.Y.shape, p.X_test.shape
    ((20, 4), (20, 1), (5, 4))
    """
    s = mackey_glass(n_train + n_test + 24)
    t = np.arange(18, s.shape[0] - 6)
    X = np.c_[s[t], s[t - 6], s[t - 12], s[t - 18]]
    Y = s[t + 6][:, None]
    return Problem("Mackey-Glass", X[:n_train], Y[:n_train], X[n_train:n_train + n_test],
                   Y[n_train:n_train + n_test])


def system_identification(n_samples, seed=0):
    """y(t) = (29/40) sin[(16 u(t-1) + 8 y(t-1)) / (3 + 4 u(t-1)^2 + 4 y(t-1)^2)]
    + (2/10) (u(t-1) + y(t-1)), u uniform in [-1, 1], y(0) = 0.

    Returns X (N, 2) = (u(t-1), y(t-1)) and Y (N, 1) = y(t).

    >>> X, Y = system_identification(3, seed=0)
    >>> bool(np.all(X[1:, 1] == Y[:-1, 0]))
    True
    """
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, n_samples)
    y = np.zeros(n_samples + 1)
    for t in range(n_samples):
        a, b = u[t], y[t]
        y[t + 1] = (29.0 / 40.0) * np.sin((16.0 * a + 8.0 * b) / (3.0 + 4.0 * a**2 + 4.0 * b**2)) \
            + 0.2 * (a + b)
    return np.c_[u, y[:-1]], y[1:, None]


def system_identification_problem(n_train=5000, n_test=1000, seed=0):
    """Training on one sequence, testing on a fresh one (another seed of u).

    >>> p = system_identification_problem(50, 20, seed=3)
    >>> p.X.shape, p.X_test.shape
    ((50, 2), (20, 2))
    """
    X, Y = system_identification(n_train, seed)
    X_test, Y_test = system_identification(n_test, seed + 1)
    return Problem("System identification", X, Y, X_test, Y_test)


def drifting_problem(n_train=4000, n_test=500, noise=0.1, seed=0):
    """A drifting stream: y = sin 2x + 0.5 sin(2 pi k / 2000) + noise (std ``noise``), x uniform
    in [-2, 2]; the test set is the noiseless target at the stream's end (what a tracker
    should predict next), so a learner that stopped adapting scores its stale offset.

    >>> p = drifting_problem(10, 5)
    >>> p.X.shape, p.Y_test.shape
    ((10, 1), (5, 1))
    """
    rng = np.random.default_rng(seed)
    X, X_test = rng.uniform(-2.0, 2.0, (n_train, 1)), rng.uniform(-2.0, 2.0, (n_test, 1))
    offset = 0.5 * np.sin(2 * np.pi * np.arange(n_train + 1) / 2000)
    Y = np.sin(2 * X) + offset[:n_train, None] + noise * rng.normal(size=(n_train, 1))
    return Problem("Drifting stream", X, Y, X_test, np.sin(2 * X_test) + offset[n_train])


def _data_path(path, variable, default):
    """``path`` if given, else the environment's ``variable``, else ``default``."""
    return Path(path or os.environ.get(variable) or default)


def abalone_path(path=None):
    """The Abalone CSV: ``path`` if given, else ``$EMRAN_ABALONE``, else :data:`ABALONE_DEFAULT`.

    The file may not exist; :func:`abalone` raises FileNotFoundError then.
    """
    return _data_path(path, "EMRAN_ABALONE", ABALONE_DEFAULT)


def _read_abalone(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, rows = rows[0], [r for r in rows[1:] if r]
    if len(header) != 9 or header[0].strip().lower() != "sex":
        raise ValueError(f"{path!s}: expected 9 columns starting with Sex, got {header}")
    sexes = ("M", "F", "I")
    try:
        onehot = np.array([[r[0].strip() == s for s in sexes] for r in rows], dtype=float)
        numbers = np.array([[float(v) for v in r[1:]] for r in rows])
    except ValueError as err:
        raise ValueError(f"{path!s}: not a numeric Abalone table ({err})") from err
    return np.c_[onehot, numbers[:, :-1]], numbers[:, -1:]


def abalone(path=None, n_train=3000, seed=0, n_test=1177, scale="dataset"):
    """Abalone (4177 rows): sex one-hot (M, F, I) plus 7 measurements -> rings.

    The rows are shuffled by ``seed``; the first ``n_train`` train, the last ``n_test`` test.
    Inputs and the target are scaled to [0, 1] with the min and max of each column over the
    whole table (``scale="dataset"``): the protocol of the ELM literature and of issue 9's
    targets, and the same numbers as the column ranges the UCI description publishes
    (rings 1-29), so no test value enters beyond the table's documented ranges. With
    ``scale="train"`` the training set's min and max are used instead (test values may fall
    slightly outside): a shuffle's training set often lacks the rarest old abalones, its
    rings span less than 1-29, and every learner's RMSE reads larger (BENCHMARKS.md reports
    the recommended preset both ways).
    """
    if scale not in ("dataset", "train"):
        raise ValueError(f"scale must be 'dataset' or 'train', got {scale!r}")
    X, Y = _read_abalone(abalone_path(path))
    order = np.random.default_rng(seed).permutation(X.shape[0])
    X, Y = X[order], Y[order]
    rows = slice(None) if scale == "dataset" else slice(0, n_train)
    lo_x, hi_x = X[rows].min(axis=0), X[rows].max(axis=0)
    lo_y, hi_y = Y[rows].min(axis=0), Y[rows].max(axis=0)
    X = (X - lo_x) / np.where(hi_x > lo_x, hi_x - lo_x, 1.0)
    Y = (Y - lo_y) / np.where(hi_y > lo_y, hi_y - lo_y, 1.0)
    if n_train < 2 or n_test < 1 or n_train + n_test > X.shape[0]:
        raise ValueError(f"n_train and n_test must be >= 2 and >= 1 with a sum <= {X.shape[0]}, "
                         f"got {n_train} and {n_test}")
    return Problem(f"Abalone (shuffle {seed})", X[:n_train], Y[:n_train], X[-n_test:],
                   Y[-n_test:])


def sarcos_path(path=None):
    """The SARCOS CSV: ``path`` if given, else ``$EMRAN_SARCOS``, else :data:`SARCOS_DEFAULT`.

    The file may not exist; :func:`sarcos` raises FileNotFoundError then.
    """
    return _data_path(path, "EMRAN_SARCOS", SARCOS_DEFAULT)


def sarcos(path=None):
    """The GPML SARCOS inverse dynamics table in file order: X (N, 21) the 7 joints' positions,
    velocities and accelerations, Y (N, 7) their torques (header q1..q7, qd1..qd7, qdd1..qdd7,
    tau1..tau7; at most :data:`SARCOS_MAX_ROWS` rows of at most :data:`SARCOS_MAX_LINE`
    characters, read one line at a time)."""
    path = sarcos_path(path)
    n = SARCOS_JOINTS
    expected = [f"{k}{j}" for k in ("q", "qd", "qdd", "tau") for j in range(1, n + 1)]
    rows = []
    with open(path, newline="") as fh:
        for number in itertools.count(1):
            line = fh.readline(SARCOS_MAX_LINE + 1)
            if not line:
                break
            if len(line) > SARCOS_MAX_LINE:
                raise ValueError(f"{path!s}, line {number}: longer than {SARCOS_MAX_LINE} "
                                 "characters")
            fields = line.strip().split(",")
            if number == 1:
                if [h.strip().lower() for h in fields] != expected:
                    raise ValueError(f"{path!s}: expected the header {','.join(expected)}, "
                                     f"got {line.strip()[:200]}")
                continue
            if fields == [""]:
                continue
            if len(rows) == SARCOS_MAX_ROWS:
                raise ValueError(f"{path!s}: more than {SARCOS_MAX_ROWS} rows")
            try:
                values = [float(v) for v in fields]
            except ValueError as err:
                raise ValueError(f"{path!s}, line {number}: not a number ({err})") from err
            if len(values) != 4 * n or not all(np.isfinite(values)):
                raise ValueError(f"{path!s}, line {number}: expected {4 * n} finite numbers")
            rows.append(values)
    if len(rows) < 2 * n:
        raise ValueError(f"{path!s}: expected at least {2 * n} rows, got {len(rows)}")
    table = np.array(rows)
    return table[:, :3 * n], table[:, 3 * n:]
