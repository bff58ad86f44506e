"""``EMRANConfig.trajectory()``: a one-pass fit that does not depend on the order
(PAPER-NOTES 32)."""

import importlib.util

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from procedures import choice_of


def trajectory_stream(N=1500, seed=0):
    """A slow trajectory through a 3-D input box and a nonlinear target: consecutive inputs are
    close, and the regions come one after the other."""
    t = np.linspace(0.0, 1.0, N)
    X = np.c_[np.sin(2 * np.pi * t), np.cos(3 * np.pi * t), 2 * t - 1]
    rng = np.random.default_rng(seed)
    y = np.sin(2 * X[:, 0]) + X[:, 1] ** 2 + 0.5 * X[:, 2] + 0.01 * rng.normal(size=N)
    return X, y[:, None]


def tail_alone(config):
    """The preset with no unit ever grown: the linear part alone."""
    return config.replace(error_threshold=1e12)


def quadratic_features(X):
    """[1, x, and the products x_j x_k for j <= k, row by row], for three inputs, written out
    (PAPER-NOTES 38)."""
    x0, x1, x2 = X.T
    return np.c_[np.ones(len(X)), X, x0 * x0, x0 * x1, x0 * x2, x1 * x1, x1 * x2, x2 * x2]


@pytest.mark.parametrize("degree", [1, 2])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_with_r_and_q_held_the_linear_part_is_the_ridge_solution_in_any_order(degree, backend):
    """Recursive least squares with prior P(0) = p0 I and noise R gives the ridge solution
    w = (A^T A / R + I / p0)^-1 A^T y / R, A = [1, f(x)], whatever the order of the rows: f(x)
    = x, or with the preset's quadratic tail x and its products."""
    X, Y = trajectory_stream()
    cfg = tail_alone(EMRANConfig.trajectory(tail_degree=degree))
    A = quadratic_features(X)[:, : 4 if degree == 1 else 10]
    R, p0 = cfg.measurement_noise0, cfg.p0
    ridge = np.linalg.solve(A.T @ A / R + np.eye(A.shape[1]) / p0, A.T @ Y[:, 0] / R)
    order = np.random.default_rng(1).permutation(len(X))
    for rows in (np.arange(len(X)), order):
        net = EMRAN(3, 1, cfg, backend=backend).partial_fit(X[rows], Y[rows])
        assert net.n_neurons == 0
        np.testing.assert_allclose(np.r_[net.bias, net.tail.ravel()], ridge, rtol=1e-6,
                                   atol=1e-9)
        np.testing.assert_allclose(net.predict(X)[:, 0], A @ ridge, rtol=1e-6, atol=1e-9)


def test_an_r_estimated_online_makes_the_one_pass_fit_depend_on_the_order():
    """The mechanism the preset avoids: with the "vb" estimator (q held) the linear part
    weights each stretch of the trajectory by the R of its time, so the recorded order and a
    shuffled one end at different fits, and the recorded one is the worse on the rows."""
    X, Y = trajectory_stream()
    cfg = tail_alone(EMRANConfig.online(drift_gain=0.0, process_noise0=1e-14))
    order = np.random.default_rng(1).permutation(len(X))
    errors = []
    for rows in (np.arange(len(X)), order):
        net = EMRAN(3, 1, cfg).partial_fit(X[rows], Y[rows])
        errors.append(np.mean((net.predict(X) - Y) ** 2))
    assert errors[0] > 1.5 * errors[1]


@pytest.mark.skipif(not importlib.util.find_spec("pinocchio"), reason="needs the robots extra")
@pytest.mark.parametrize("robot", ["puma560", "panda"])
def test_on_a_robots_trajectory_the_preset_keeps_the_map_the_online_one_forgets(robot):
    """Two training references of an arm's inverse dynamics (seed 2: neither the choice's
    seed 1 nor the benchmark's seed 0), one pass in recorded order, scored on held-out rows
    of the whole stream: the online preset follows the last stretch, this one keeps the map
    (PAPER-NOTES 32)."""
    from emran.bench import robot_data

    stream = robot_data.pinocchio_stream(robot, seed=2, references=2)
    scores = {name: robot_data.test_nmse(cfg.replace(max_neurons=robot_data.SIZE), stream)
              for name, cfg in (("online", EMRANConfig.online()),
                                ("trajectory", EMRANConfig.trajectory()))}
    assert scores["trajectory"] < 0.15
    assert scores["trajectory"] < 0.3 * scores["online"]


@pytest.mark.slow  # the whole procedure, 24 candidates on 3 streams
@pytest.mark.skipif(not importlib.util.find_spec("pinocchio"), reason="needs the robots extra")
def test_the_preset_is_the_choice_of_its_written_procedure(capsys):
    """tools/choose_trajectory_preset.py, run on its training streams, chooses the preset's
    numbers and the benchmark's forgetting at a told change (a changed stream or grid that
    chooses others makes this fail)."""
    from emran.bench import robot_data

    chosen = choice_of("choose_trajectory_preset", capsys)
    p = EMRANConfig.trajectory()
    assert chosen == (f"chosen: {{'joint_output_weights': {p.joint_output_weights}, "
                      f"'measurement_noise0': {p.measurement_noise0}, "
                      f"'error_threshold': {p.error_threshold}, "
                      f"'rms_threshold': {p.rms_threshold}, "
                      f"'distance_threshold': {p.distance_threshold}, "
                      f"'pruning': {p.pruning}, 'prune_window': {p.prune_window}, "
                      f"'tail_degree': {p.tail_degree}}} "
                      f"forgetting: {robot_data.FORGETTING}")
    assert (p.adaptive, p.process_noise0) == (False, 1e-14)
