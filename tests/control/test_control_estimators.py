"""The simple estimators of emran.control.estimators."""

from types import SimpleNamespace

import numpy as np
import pytest

from emran.control import (
    GUARD_WINDOW,
    DelayResidualEstimator,
    GuardedEstimator,
    TimeDelayEstimator,
    ZeroEstimator,
)


class Recorder:
    def __init__(self, output):
        self.output, self.learned = np.asarray(output), []

    def predict_one(self, x):
        return self.output

    def learn_one(self, x, y):
        self.learned.append((np.array(x), np.array(y)))
        return "step"


CHI = np.array([0.1, 0.2, 1.0, -1.0, 0.003, -0.004])  # [q, u_n(k-1), n(k-1)]


def test_time_delay_returns_a_copy_of_the_last_uncertainty():
    est = TimeDelayEstimator(2)
    out = est.predict_one(CHI)
    np.testing.assert_array_equal(out, [0.003, -0.004])
    out[0] = 99.0
    assert CHI[4] == 0.003
    assert est.learn_one(CHI, [1.0, 2.0]) is None


def test_delay_residual_adds_the_correction_and_learns_the_change():
    inner = Recorder([0.001, 0.002])
    est = DelayResidualEstimator(inner, 2)
    np.testing.assert_allclose(est.predict_one(CHI), [0.004, -0.002])
    assert est.learn_one(CHI, [0.005, -0.001]) == "step"
    x, y = inner.learned[0]
    np.testing.assert_array_equal(x, CHI)
    np.testing.assert_allclose(y, [0.002, 0.003])


def test_zero_estimator():
    np.testing.assert_array_equal(ZeroEstimator(3).predict_one(np.ones(9)), np.zeros(3))


@pytest.mark.parametrize("factory", [TimeDelayEstimator, ZeroEstimator])
@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_bad_n_outputs(factory, n):
    with pytest.raises(ValueError, match="n_outputs"):
        factory(n)


def test_bad_inputs():
    with pytest.raises(ValueError, match="x"):
        TimeDelayEstimator(4).predict_one(np.ones(3))
    with pytest.raises(ValueError, match="estimator"):
        DelayResidualEstimator(object(), 2)
    with pytest.raises(ValueError, match="estimator"):
        DelayResidualEstimator(Recorder([np.nan, 0.0]), 2).predict_one(CHI)
    inner = Recorder([0.0, 0.0])
    with pytest.raises(ValueError, match="y"):
        DelayResidualEstimator(inner, 2).learn_one(CHI, [np.nan, 0.0])
    assert inner.learned == []


def test_the_guard_clips_to_the_largest_target_learned():
    inner = Recorder([0.5, -0.3])
    est = GuardedEstimator(inner, 2)
    np.testing.assert_array_equal(est.predict_one(CHI), [0.0, 0.0])  # nothing learned yet
    est.learn_one(CHI, [0.6, -0.25])  # error (0.1, 0.05) against the prior's (0.6, -0.25)
    assert est.trusted
    np.testing.assert_allclose(est.bound, [0.6, 0.25])
    np.testing.assert_allclose(est.predict_one(CHI), [0.5, -0.25])  # -0.3 clipped
    x, y = inner.learned[-1]
    np.testing.assert_array_equal(y, [0.6, -0.25])  # the target goes through unchanged


def test_the_guard_uses_the_learner_only_while_it_beats_the_prior():
    """Running mean squares with weight w = 1 / GUARD_WINDOW, by hand: after a pair with
    error e and target y, s_h = w |e|^2 and s_0 = w |y|^2; the output is used while s_h < s_0."""
    w = 1.0 / GUARD_WINDOW
    est = GuardedEstimator(Recorder([0.5, -0.3]), 2)
    est.learn_one(CHI, [0.6, -0.25])
    np.testing.assert_allclose(est.state[3:], [w * 0.0125, w * 0.4225])
    # targets at 0 from now on: h's error stays |(0.5, -0.3)|^2 = 0.34, the prior's is 0
    for k in range(1, 200):
        est.learn_one(CHI, [0.0, 0.0])
        s_h = (1 - w) ** k * w * 0.0125 + (1 - (1 - w) ** k) * 0.34
        s_0 = (1 - w) ** k * w * 0.4225
        assert est.trusted == (s_h < s_0)
    assert not est.trusted
    np.testing.assert_array_equal(est.predict_one(CHI), [0.0, 0.0])


def test_a_pair_the_inner_estimator_refuses_leaves_the_bound():
    class Refusing(Recorder):
        def learn_one(self, x, y):
            raise ArithmeticError("filter failed")

    est = GuardedEstimator(Refusing([1.0, 1.0]), 2)
    with pytest.raises(ArithmeticError):
        est.learn_one(CHI, [0.5, 0.5])
    np.testing.assert_array_equal(est.state, np.zeros(5))
    with pytest.raises(ValueError, match="y must be finite"):
        est.learn_one(CHI, [np.nan, 0.0])


def test_after_a_gated_pair_the_guard_gives_the_prior_until_a_pair_is_learned():
    class Gating(Recorder):
        gate = False

        def learn_one(self, x, y):
            super().learn_one(x, y)
            return SimpleNamespace(gated=self.gate)

    inner = Gating([0.3, 0.3])
    est = GuardedEstimator(inner, 2)
    est.learn_one(CHI, [0.35, 0.35])
    np.testing.assert_allclose(est.predict_one(CHI), [0.3, 0.3])
    inner.gate = True
    est.learn_one(CHI, [9.0, -9.0])  # an outlier by the learner's own gate
    assert not est.trusted
    np.testing.assert_array_equal(est.predict_one(CHI), [0.0, 0.0])
    np.testing.assert_allclose(est.bound, [0.35, 0.35])  # a gated target does not widen it
    # under the time-delay prior a rejecting guard leaves the time-delay estimate
    np.testing.assert_allclose(DelayResidualEstimator(est, 2).predict_one(CHI), CHI[4:])
    inner.gate = False
    est.learn_one(CHI, [0.3, 0.3])
    assert est.trusted
    np.testing.assert_allclose(est.predict_one(CHI), [0.3, 0.3])


def test_the_guard_refuses_a_non_estimator_and_a_bad_estimate():
    with pytest.raises(ValueError, match="estimator"):
        GuardedEstimator(object(), 2)
    with pytest.raises(ValueError, match="n_outputs"):
        GuardedEstimator(Recorder([0.0]), 0)
    with pytest.raises(ValueError, match=r"estimator.predict_one\(x\)"):
        GuardedEstimator(Recorder([np.inf, 0.0]), 2).predict_one(CHI)


class Reporting(Recorder):
    """A learner whose learn_one reports the pair's error, honestly or not, and counts the
    predictions asked of it."""

    def __init__(self, output, lie=0.0):
        super().__init__(output)
        self.lie, self.predictions = lie, 0

    def predict_one(self, x):
        self.predictions += 1
        return self.output

    def learn_one(self, x, y):
        super().learn_one(x, y)
        return SimpleNamespace(error=np.asarray(y, float) - self.output + self.lie, gated=False)


def test_the_guard_takes_the_error_a_learner_reports_once_it_has_checked_it():
    w = 1.0 / GUARD_WINDOW
    honest = Reporting([0.5, -0.3])
    est = GuardedEstimator(honest, 2)
    est.learn_one(CHI, [0.6, -0.25])  # the first pair predicts, and checks the step's error
    assert honest.predictions == 1
    est.learn_one(CHI, [0.6, -0.25])  # then the step's error stands in for a prediction
    assert honest.predictions == 1
    s_h = (1 - w) * w * 0.0125 + w * 0.0125
    np.testing.assert_allclose(est.state[3], s_h)
    # a learner whose reported error is not y - h(x) before learning is asked every time,
    # and the record is the predicted error's
    liar = Reporting([0.5, -0.3], lie=1.0)
    est = GuardedEstimator(liar, 2)
    for _ in range(3):
        est.learn_one(CHI, [0.6, -0.25])
    assert liar.predictions == 3
    np.testing.assert_allclose(est.state[3], w * 0.0125 * sum((1 - w) ** k for k in range(3)))


def test_the_guard_over_an_emran_predicts_once_a_step_and_matches_predicting_again():
    from emran import EMRAN, EMRANConfig

    rng = np.random.default_rng(3)
    X, Y = rng.uniform(-1, 1, (300, 6)), rng.uniform(-1, 1, (300, 2))
    Y[:, 0] += np.sin(3 * X[:, 0])

    class WithoutError:  # the same learner, its steps stripped of their error
        def __init__(self, net):
            self.net = net

        def predict_one(self, x):
            return self.net.predict_one(x)

        def learn_one(self, x, y):
            return SimpleNamespace(gated=self.net.learn_one(x, y).gated)

    def run(wrap):
        est = GuardedEstimator(wrap(EMRAN(6, 2, EMRANConfig.paper(), seed=0)), 2)
        for x, y in zip(X, Y, strict=True):
            est.learn_one(x, y)
        return est.state.copy()

    np.testing.assert_array_equal(run(lambda net: net), run(WithoutError))


class Linear(Recorder):
    """h(chi) = offset + chi[:2]: an estimate that depends on the pattern it is given."""

    def predict_one(self, x):
        return self.output + np.asarray(x)[:2]


def test_the_guard_clips_from_above_and_below_what_the_learner_predicts_for_this_pattern():
    est = GuardedEstimator(Linear([0.0, 0.0]), 2)
    est.learn_one([0.01, 0.01, 0, 0, 0, 0], [0.01, 0.01])  # error 0 against the prior's |y|^2
    assert est.trusted
    np.testing.assert_allclose(est.bound, [0.01, 0.01])
    inside = np.array([0.004, -0.002, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(est.predict_one(inside), [0.004, -0.002])
    beyond = np.array([0.5, -0.5, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(est.predict_one(beyond), [0.01, -0.01])
    np.testing.assert_allclose(est.predict_one(-beyond), [-0.01, 0.01])


def test_the_guard_names_the_learner_when_its_prediction_before_a_pair_is_not_finite():
    est = GuardedEstimator(Recorder([np.nan, 0.0]), 2)
    with pytest.raises(ValueError, match=r"^estimator\.predict_one\(x\) must be finite"):
        est.learn_one(CHI, [0.1, 0.1])
    np.testing.assert_array_equal(est.state, np.zeros(5))


class Halving(Linear):
    """A learner that moves its offset half-way to each target, predicting h = offset + chi[:2];
    its steps report the error before learning while ``report`` holds, then ``report`` itself
    (a step with no usable error: absent, of another shape or dtype, not an array)."""

    def __init__(self, output, report):
        super().__init__(output)
        self.output = self.output.astype(float)
        self.report, self.reports_left, self.predictions = report, 1, 0

    def predict_one(self, x):
        self.predictions += 1
        return super().predict_one(x)

    def learn_one(self, x, y):
        error = np.asarray(y, float) - (self.output + np.asarray(x)[:2])
        self.output = self.output + 0.5 * error
        if self.reports_left:
            self.reports_left -= 1
            return SimpleNamespace(error=error, gated=False)
        step = SimpleNamespace(gated=False)
        if self.report is not None:
            step.error = self.report
        return step


@pytest.mark.parametrize("report", [None, np.zeros(3), np.zeros(2, np.float32), [0.0, 0.0]],
                         ids=["absent", "shape", "dtype", "list"])
def test_a_learner_that_stops_reporting_its_error_is_asked_for_it_from_then_on(report):
    """By hand: the first pair predicts and takes the step's (checked) error, the second its
    error after learning (the step has none to give), every later pair the prediction before
    learning; the running mean square has weight w = 1 / GUARD_WINDOW."""
    w, x, y = 1.0 / GUARD_WINDOW, CHI, np.array([0.4, -0.2])
    inner = Halving([0.1, 0.1], report)
    est = GuardedEstimator(inner, 2)
    offset, s_h, errors = np.array([0.1, 0.1]), 0.0, []
    errors.append(y - (offset + x[:2]))  # pair 1: before learning, which the step reports
    offset = offset + 0.5 * errors[-1]
    offset = offset + 0.5 * (y - (offset + x[:2]))  # pair 2 learns, then is asked
    errors.append(y - (offset + x[:2]))
    for _ in range(2):  # pairs 3 and 4: asked before learning
        errors.append(y - (offset + x[:2]))
        offset = offset + 0.5 * errors[-1]
    for k, e in enumerate(errors):
        est.learn_one(x, y)
        s_h += w * (float(e @ e) - s_h)
        np.testing.assert_allclose(est.state[3], s_h, rtol=1e-14, err_msg=f"pair {k + 1}")
    assert inner.predictions == 4


def test_the_guard_names_the_learner_when_its_prediction_after_a_pair_is_not_finite():
    class Diverging(Halving):  # its second pair leaves it predicting inf
        def learn_one(self, x, y):
            step = super().learn_one(x, y)
            if not self.reports_left and not hasattr(step, "error"):
                self.output = np.array([np.inf, 0.0])
            return step

    est = GuardedEstimator(Diverging([0.1, 0.1], None), 2)
    est.learn_one(CHI, [0.4, -0.2])  # reported and checked
    state = est.state.copy()
    with pytest.raises(ValueError, match=r"^estimator\.predict_one\(x\) must be finite"):
        est.learn_one(CHI, [0.4, -0.2])
    np.testing.assert_array_equal(est.state, state)
