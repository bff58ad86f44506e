"""Learner files of formats 2 to 5, as emran wrote them before format 6 (issue 23, item 3):
the cases, their data and the script that wrote ``tests/network/data/legacy``.

The files were written by this script run at commit c290eb2 (the last that wrote those
formats), with the numpy reference backend::

    git worktree add /tmp/old c290eb2
    PYTHONPATH=/tmp/old/src python tests/legacy_learners.py tests/network/data/legacy

Each case is (format the old code wrote, n_inputs, n_outputs, the config's settings); the
learner learned ``TRAIN`` samples of :func:`stream` and was saved. The tests load each file
and compare it with a learner of the same settings trained now on the same samples.
"""

import sys
from pathlib import Path

import numpy as np

FOLDER = Path(__file__).parent / "network" / "data" / "legacy"
TRAIN = 150

CASES = {
    "paper": (2, 2, 1, {}),
    "paper-vb-gate": (2, 2, 1, {"noise_estimator": "vb", "gate_probability": 0.99}),
    "mran": (2, 2, 1, {"winner_only": False, "adaptive": False, "distance_decay": 0.999,
                       "distance_max": 1.0, "distance_min": 0.1}),
    "ran": (2, 2, 1, {"error_threshold": 0.02, "rms_threshold": 0.0, "distance_decay": 0.999,
                      "distance_max": 0.7, "distance_min": 0.07, "overlap": 0.87,
                      "update_rule": "lms", "learning_rate": 0.02, "adaptive": False,
                      "winner_only": False, "pruning": False}),
    "tail-relative": (3, 2, 1, {"linear_tail": True, "relative_thresholds": True,
                                "error_threshold": 1.0, "rms_threshold": 0.6,
                                "distance_threshold": 0.35}),
    "joint-fixed": (4, 2, 2, {"adaptive": False, "joint_output_weights": True,
                              "linear_tail": True, "measurement_noise0": 0.1,
                              "process_noise0": 1e-14, "noise_estimator": "vb",
                              "process_noise_ratio": 1e-3}),
    "tail-per-output": (5, 2, 2, {"noise_estimator": "vb", "linear_tail": True,
                                  "tail_per_output": True, "relative_thresholds": True,
                                  "error_threshold": 1.0, "rms_threshold": 0.6,
                                  "distance_threshold": 0.35, "process_noise_ratio": 1e-3}),
}


def stream(seed, N, m, n):
    """A smooth target of m inputs in [-1, 1] with n outputs."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (N, m))
    Y = np.sin(2 * X.sum(1, keepdims=True)) * np.arange(1, n + 1) + 0.3 * X[:, :1]
    return X, Y


def learner(name, backend="numpy"):
    """A learner of case ``name`` that learned the first ``TRAIN`` samples of its stream."""
    from emran import EMRAN, EMRANConfig

    _, m, n, settings = CASES[name]
    X, Y = stream(0, TRAIN, m, n)
    return EMRAN(m, n, EMRANConfig(**settings), seed=3, backend=backend).partial_fit(X, Y)


if __name__ == "__main__":
    out = Path(sys.argv[1])
    for case in CASES:
        learner(case).save(out / f"{case}.npz")
