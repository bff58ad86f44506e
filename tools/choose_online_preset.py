"""The procedure that chose the numbers of ``EMRANConfig.online()`` (docs/online-preset.md).

Training streams only: the training parts of the accuracy benchmark's Hermite, Mackey-Glass
x(t+6) and drifting streams and of Abalone shuffle 0 (``emran.bench.datasets``, the sizes of
``emran.bench.accuracy.run``). Each stream is split in time: one pass (test, then train) over
its first 80 %, then the learner, frozen, is scored on the last 20 % (RMSE). A candidate's
score on a stream is that RMSE over the best candidate's on the same stream; the preset is
the candidate whose worst score over the four streams is smallest. No test sample is read.

    PYTHONPATH=src EMRAN_ABALONE=... python tools/choose_online_preset.py
"""

import itertools

import numpy as np

from emran import EMRAN, EMRANConfig
from emran.bench import datasets

VALIDATION = 0.2
CANDIDATES = [dict(joint_output_weights=joint, process_noise_ratio=ratio)
              for joint, ratio in itertools.product((False, True),
                                                    (None, 1e-4, 1e-3, 1e-2, 1e-1))]


def streams():
    """(name, X, Y) of the four training streams."""
    problems = [datasets.hermite_problem(2000, 1000, seed=0),
                datasets.mackey_glass_problem(3000, 500),
                datasets.drifting_problem(4000, 500, seed=0),
                datasets.abalone(None, 3000, seed=0)]
    return [(p.name, p.X, p.Y) for p in problems]


def validation_rmse(config, X, Y):
    """RMSE on the last VALIDATION of (X, Y) after one pass over the rest."""
    k = int(round((1.0 - VALIDATION) * X.shape[0]))
    net = EMRAN(X.shape[1], Y.shape[1], config, seed=0)
    net.learn_many(X[:k], Y[:k])
    return float(np.sqrt(np.mean((net.predict(X[k:]) - Y[k:]) ** 2)))


def main():
    data = streams()
    table = np.array([[validation_rmse(EMRANConfig.online(**c), X, Y) for _, X, Y in data]
                      for c in CANDIDATES])
    ratios = table / table.min(axis=0)
    for c, row, r in zip(CANDIDATES, table, ratios, strict=True):
        print(c, " ".join(f"{v:.4f}" for v in row), f"worst ratio {r.max():.3f}")
    best = int(np.argmin(ratios.max(axis=1)))
    print("chosen:", CANDIDATES[best], "on", [name for name, *_ in data])


if __name__ == "__main__":
    main()
