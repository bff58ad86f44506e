"""Standardized: the learner behind online standardisation (issue 25, part 2)."""

import copy
import io
import zipfile

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig
from emran.bench.datasets import hermite_problem, system_identification_problem
from emran.network import LearnerRefusal
from emran.network.standardized import Standardized


def fresh(m=1, n=1, **kwargs):
    return Standardized(EMRAN(m, n, config=EMRANConfig.online(), seed=0), **kwargs)


def normalised_mse(net, X, Y):
    return float(np.mean((net.predict_many(X) - Y) ** 2) / np.mean((Y - Y.mean(0)) ** 2))


@pytest.mark.parametrize("make", [hermite_problem, system_identification_problem],
                         ids=["hermite", "system identification"])
def test_the_same_stream_in_other_units_gives_the_same_accuracy(make):
    """x and y times 1e-3, 1 or 1e3: the normalised test error within 10 % (issue 25.2; here
    to rounding), where the preset alone diverges or loses on the scaled streams."""
    p = make()
    Y, Y_test = p.Y.reshape(len(p.Y), -1), p.Y_test.reshape(len(p.Y_test), -1)
    wrapped, plain = {}, {}
    for c in (1e-3, 1.0, 1e3):
        net = fresh(p.X.shape[1], Y.shape[1])
        net.learn_many(c * p.X, c * Y)
        wrapped[c] = normalised_mse(net, c * p.X_test, c * Y_test)
        raw = EMRAN(p.X.shape[1], Y.shape[1], config=EMRANConfig.online(), seed=0)
        raw.learn_many(c * p.X, c * Y)
        plain[c] = float(np.mean((raw.predict_many(c * p.X_test) - c * Y_test) ** 2)
                         / np.var(c * Y_test))
    assert max(wrapped.values()) <= 1.1 * min(wrapped.values())
    assert wrapped[1.0] < 1.0  # and it learned something
    # the preset on its own does not hold across the scales (the defect the wrapper fixes)
    assert max(plain.values()) > 1.5 * min(plain.values())


def test_warm_up_predicts_the_running_mean_then_learns_every_sample_in_order():
    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, size=(40, 2))
    Y = np.c_[X[:, 0] * 3 + 5, X[:, 1] ** 2]
    net = fresh(2, 2, warmup=10)
    assert np.array_equal(net.predict_one(X[0]), np.zeros(2))
    for k in range(9):
        step = net.learn_one(X[k], Y[k])
        assert np.allclose(step.prediction, Y[:k].mean(0) if k else 0.0)
        assert not net.ready and net.n_neurons == 0
    np.testing.assert_allclose(net.predict_one(X[20]), Y[:9].mean(0))
    net.learn_one(X[9], Y[9])
    assert net.ready
    cx, sx, cy, sy = net.centers_and_scales
    np.testing.assert_allclose(cx, X[:10].mean(0)) and np.testing.assert_allclose(sx, X[:10].std(0))
    np.testing.assert_allclose(cy, Y[:10].mean(0)) and np.testing.assert_allclose(sy, Y[:10].std(0))
    # the inner learner saw the ten samples, standardised, in their order
    inner = EMRAN(2, 2, config=EMRANConfig.online(), seed=0)
    inner.learn_many((X[:10] - cx) / sx, (Y[:10] - cy) / sy)
    np.testing.assert_array_equal(net.learner.predict_one(X[11]), inner.predict_one(X[11]))
    np.testing.assert_array_equal(net.predict_one(X[11]),
                                  cy + sy * inner.predict_one((X[11] - cx) / sx))


def test_learn_many_is_a_learn_one_loop():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(300, 1))
    Y = 1e-3 * np.sin(3 * X)
    a, b = fresh(warmup=50), fresh(warmup=50)
    batch = a.learn_many(X, Y)
    steps = [b.learn_one(x, y) for x, y in zip(X, Y, strict=True)]
    np.testing.assert_array_equal(batch.predictions, np.array([s.prediction for s in steps]))
    np.testing.assert_array_equal(batch.errors, Y - batch.predictions)
    assert list(batch.n_neurons) == [s.n_neurons for s in steps]
    np.testing.assert_array_equal(a.predict_many(X[:5]), b.predict_many(X[:5]))


def test_declared_ranges_map_onto_minus_one_one_and_need_no_warm_up():
    net = fresh(2, 1, x_range=[[0.0, -10.0], [2.0, 10.0]], y_range=[[1e-3], [3e-3]])
    assert net.ready
    cx, sx, cy, sy = net.centers_and_scales
    np.testing.assert_array_equal(cx, [1.0, 0.0]) and np.testing.assert_array_equal(sx, [1.0, 10.0])
    np.testing.assert_allclose([cy[0], sy[0]], [2e-3, 1e-3])
    step = net.learn_one([2.0, 10.0], [3e-3])
    assert step.n_neurons == net.n_neurons


def test_a_feature_that_does_not_vary_keeps_a_relative_scale():
    X = np.c_[np.full(10, 7.0), np.zeros(10), np.linspace(0, 1, 10)]
    net = fresh(3, 1, warmup=10)
    net.learn_many(X, X[:, 2:])
    _, sx, _, _ = net.centers_and_scales
    np.testing.assert_allclose(sx, [7.0, 1.0, X[:, 2].std()])


@pytest.mark.parametrize("kwargs, message", [
    ({"warmup": 1}, "warmup: expected an integer >= 2"),
    ({"warmup": 2.5}, "warmup: expected an integer >= 2"),
    ({"x_range": [[0.0], [0.0]]}, "x_range must be None or [low, high] of shape (2, 1)"),
    ({"y_range": [[0.0, 1.0]]}, "y_range must be None"),
    ({"x_range": "wide"}, "x_range must be None"),
])
def test_bad_parameters_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError) as info:
        fresh(**kwargs)
    assert message in str(info.value)


def test_only_a_fresh_emran_is_wrapped():
    used = EMRAN(1, 1, seed=0)
    used.learn_many(np.linspace(-1, 1, 30)[:, None], np.linspace(-1, 1, 30)[:, None])
    with pytest.raises(ValueError, match="learner: expected a fresh learner"):
        Standardized(used)
    with pytest.raises(ValueError, match="learner: expected an EMRAN"):
        Standardized(object())


def test_a_refused_sample_changes_nothing():
    net = fresh(warmup=5)
    net.learn_one([1.0], [2.0])
    with pytest.raises(LearnerRefusal):
        net.learn_one([np.nan], [1.0])
    with pytest.raises(LearnerRefusal):
        net.learn_one([1.0], [np.inf])
    with pytest.raises(ValueError, match="x must have shape"):
        net.learn_one([1.0, 2.0], [1.0])
    np.testing.assert_array_equal(net.predict_one([0.0]), [2.0])
    for k in range(4):
        net.learn_one([float(k)], [float(k)])
    assert net.ready  # the refused samples did not count


@pytest.mark.parametrize("stop", [7, 200], ids=["warming-up", "ready"])
def test_save_and_load_continue_as_the_saved_one(tmp_path, stop):
    rng = np.random.default_rng(3)
    X = rng.uniform(-3, 3, size=(400, 2))
    Y = np.c_[np.sin(X[:, 0]) * 1e3, X[:, 1] * 1e3]
    net = fresh(2, 2, warmup=20)
    net.learn_many(X[:stop], Y[:stop])
    net.save(tmp_path / "s.npz")
    loaded = Standardized.load(tmp_path / "s.npz")
    assert (loaded.ready, loaded.warmup) == (net.ready, 20)
    a, b = net.learn_many(X[stop:], Y[stop:]), loaded.learn_many(X[stop:], Y[stop:])
    np.testing.assert_array_equal(a.predictions, b.predictions)
    np.testing.assert_array_equal(net.predict_many(X[:9]), loaded.predict_many(X[:9]))


def test_a_file_of_another_format_or_version_is_refused(tmp_path):
    net = fresh()
    net.save(tmp_path / "s.npz")
    EMRAN(1, 1, seed=0).save(tmp_path / "emran.npz")
    with pytest.raises(ValueError, match="emran-standardized file"):
        Standardized.load(tmp_path / "emran.npz")  # a learner's own file
    with zipfile.ZipFile(tmp_path / "s.npz") as src, \
            zipfile.ZipFile(tmp_path / "v9.npz", "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "meta.npy":
                meta = np.load(src.open(item)).item().replace('"version": 1', '"version": 9')
                buf = io.BytesIO()
                np.save(buf, np.array(meta))
                data = buf.getvalue()
            dst.writestr(item, data)
    with pytest.raises(ValueError, match="not an emran-standardized file of version 1"):
        Standardized.load(tmp_path / "v9.npz")


def test_a_kept_sample_the_learner_refuses_is_skipped_not_the_rest(monkeypatch):
    """The warm-up's samples are learned one by one when the maps are fixed: a refusal of one
    (as the controller would skip it) leaves the others learned."""
    net = fresh(warmup=6)
    seen, real = [], net.learner.learn_one

    def learn_one(x, y):
        seen.append(float(y[0]))
        if len(seen) == 3:
            raise LearnerRefusal("y is too far from the prediction")
        return real(x, y)

    monkeypatch.setattr(net.learner, "learn_one", learn_one)
    for k in range(6):
        net.learn_one([float(k)], [float(k) ** 2])
    assert net.ready and len(seen) == 6
    _, _, cy, sy = net.centers_and_scales
    np.testing.assert_allclose(np.array(seen) * sy[0] + cy[0], [k ** 2 for k in range(6)])


def test_forget_widens_the_learners_output_weights_in_standardised_units():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (300, 2))
    Y = 50.0 + 10.0 * np.sin(3 * X[:, :1])
    net = Standardized(EMRAN(2, 1, EMRANConfig.paper()), x_range=[[-1, -1], [1, 1]],
                       y_range=[[40.0], [60.0]])
    net.learn_many(X[:200], Y[:200])
    twin = copy.deepcopy(net)
    before = net.learner.covariance[0, 0]  # lambda_0's variance, standardised units
    net.forget(0.25)
    twin.learner.forget(0.25)
    assert net.learner.covariance[0, 0] == pytest.approx(before + 0.25, rel=1e-12)
    net.learn_many(X[200:], Y[200:])
    twin.learn_many(X[200:], Y[200:])
    np.testing.assert_array_equal(net.predict_many(X), twin.predict_many(X))
    with pytest.raises(ValueError, match="amount: expected a finite number >= 0"):
        net.forget(-1.0)
