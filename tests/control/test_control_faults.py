"""Bad samples: every controller's output stays finite and within +-U_M, the step falls back and
is flagged, nothing bad is learned or remembered, and the next good sample recovers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emran import EMRAN
from emran.control import (
    BoundaryLayerSMC,
    ComputedTorqueController,
    DelayResidualEstimator,
    PIDController,
    SlidingModeController,
    TimeDelayEstimator,
)
from emran.network import _state
from emran.robots import ArmParameters, NominalModel

T = 0.01
LIMIT = 10.0
MODEL = NominalModel(ArmParameters.ericc_like())
SMC = dict(voltage_limit=LIMIT, rho_s=0.5, g_norm=12.0)


class Recorder:
    """An estimator that records what it is taught and predicts a fixed n_hat."""

    def __init__(self, n_hat=(0.0, 0.0)):
        self.n_hat, self.pairs = np.array(n_hat, dtype=float), []

    def predict_one(self, x):
        return self.n_hat.copy()

    def learn_one(self, x, y):
        self.pairs.append((np.array(x), np.array(y)))


CONTROLLERS = {
    "SMC": lambda: SlidingModeController(MODEL, T, **SMC),
    "TDE-SMC": lambda: SlidingModeController(MODEL, T, estimator=TimeDelayEstimator(2), **SMC),
    "NN-SMC": lambda: SlidingModeController(MODEL, T, estimator=Recorder(), **SMC),
    "PID": lambda: PIDController.paper(T, LIMIT),
    "CT": lambda: ComputedTorqueController.from_bandwidth(MODEL, T, LIMIT, bandwidth=10.0),
    "BL-SMC": lambda: BoundaryLayerSMC(MODEL, T, LIMIT, lambda_c=5.0, gain=20.0,
                                       boundary_layer=0.2),
}


def reference(k):
    t = T * np.arange(k, k + 3)[:, None]
    return 0.3 * np.sin(t + [0.0, 1.0]), 0.3 * np.cos(t + [0.0, 1.0])


def good_state(k):
    return np.array([0.01 * k, -0.02]), np.array([0.1, 0.05 * k])


@pytest.mark.parametrize("name", CONTROLLERS)
def test_a_non_finite_measurement_holds_the_last_voltage_and_the_next_sample_recovers(name):
    controller = CONTROLLERS[name]()
    for k in range(3):
        held = controller.step(*good_state(k), *reference(k))
    u = controller.step(np.array([np.nan, 0.0]), np.array([0.0, np.inf]), *reference(3))
    np.testing.assert_array_equal(u, held)
    assert controller.last.fault == "measurement"
    u = controller.step(*good_state(4), *reference(4))
    assert np.isfinite(u).all() and controller.last.fault == ""


@pytest.mark.parametrize("name", CONTROLLERS)
def test_a_bad_first_sample_gives_zero_volts(name):
    controller = CONTROLLERS[name]()
    np.testing.assert_array_equal(
        controller.step(np.full(2, np.nan), np.zeros(2), *reference(0)), [0.0, 0.0])


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)
measurement = st.lists(finite_or_not, min_size=4, max_size=4).map(np.array)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy's overflow notes on absurd input
@settings(deadline=None, max_examples=60)
@given(name=st.sampled_from(sorted(CONTROLLERS)), bad=measurement, at=st.integers(0, 3))
def test_whatever_the_measurement_the_voltage_is_finite_and_within_the_limit(name, bad, at):
    controller = CONTROLLERS[name]()
    for k in range(6):
        q, qd = (bad[:2], bad[2:]) if k == at else good_state(k)
        u = controller.step(q, qd, *reference(k))
        assert np.isfinite(u).all() and np.all(np.abs(u) <= LIMIT)
        assert np.isfinite(controller.last.u).all()


def test_the_issue_case_a_huge_velocity_leaves_tde_smc_working():
    """qd = 1e200: ||sigma~|| used to be inf and every later TDE step raised "x must be
    finite"."""
    smc = CONTROLLERS["TDE-SMC"]()
    for k in range(2):
        smc.step(*good_state(k), *reference(k))
    u = smc.step(np.zeros(2), np.full(2, 1e200), *reference(2))
    assert np.all(np.abs(u) <= LIMIT)
    for k in range(3, 30):
        u = smc.step(*good_state(k), *reference(k))
        assert np.isfinite(u).all()
        assert np.isfinite(smc.last.sigma_tilde_norm) and smc.last.fault == ""


def test_the_sector_norm_is_scaled_so_it_cannot_overflow():
    smc = SlidingModeController(MODEL, T, **SMC)
    smc.step(np.zeros(2), np.full(2, 1e160), *reference(0))
    # squared, sigma~ ~ 1e328 would overflow; the scaled norm is the exact sqrt(2) max |x|
    assert smc.last.fault == ""
    np.testing.assert_allclose(smc.last.sigma_tilde_norm,
                               np.sqrt(2.0) * np.abs(smc.last.sigma_tilde).max(), rtol=1e-12)
    np.testing.assert_allclose(smc.last.sigma_tilde_norm, np.linalg.norm(
        smc.last.sigma_tilde / 1e150) * 1e150, rtol=1e-12)


def test_a_bad_measurement_is_never_learned_and_breaks_the_pair_chain():
    estimator = Recorder()
    smc = SlidingModeController(MODEL, T, estimator=estimator, **SMC)
    for k in range(3):
        smc.step(*good_state(k), *reference(k))
    assert len(estimator.pairs) == 2
    smc.step(np.array([np.nan, 0.0]), np.zeros(2), *reference(3))
    smc.step(*good_state(4), *reference(4))  # restarts: the pair (chi(3), n(3)) does not exist
    assert len(estimator.pairs) == 2
    smc.step(*good_state(5), *reference(5))
    assert len(estimator.pairs) == 3
    for x, y in estimator.pairs:
        assert np.isfinite(x).all() and np.isfinite(y).all()


def test_after_a_bad_sample_the_controller_continues_as_after_a_reset():
    smc, fresh = CONTROLLERS["TDE-SMC"](), CONTROLLERS["TDE-SMC"]()
    for k in range(3):
        smc.step(*good_state(k), *reference(k))
    smc.step(np.full(2, np.inf), np.zeros(2), *reference(3))
    for k in range(4, 8):
        np.testing.assert_array_equal(smc.step(*good_state(k), *reference(k)),
                                      fresh.step(*good_state(k), *reference(k)))


class Failing(Recorder):
    def __init__(self, where):
        super().__init__((0.02, -0.01))
        self.where = where

    def predict_one(self, x):
        if self.where == "predict":
            raise FloatingPointError("overflow in the filter")
        return super().predict_one(x)

    def learn_one(self, x, y):
        if self.where == "learn":
            raise np.linalg.LinAlgError("S is not positive definite")
        super().learn_one(x, y)


@pytest.mark.parametrize("where, fault", [("learn", "learning"), ("predict", "estimate")])
def test_an_estimator_that_raises_is_skipped_for_the_step(where, fault):
    smc = SlidingModeController(MODEL, T, estimator=Failing(where), **SMC)
    ok = SlidingModeController(MODEL, T, estimator=Failing("nowhere"), **SMC)
    plain = SlidingModeController(MODEL, T, **SMC)
    for k in range(4):
        u = smc.step(*good_state(k), *reference(k))
        expected = (ok if where == "learn" else plain).step(*good_state(k), *reference(k))
        np.testing.assert_array_equal(u, expected)
        assert smc.last.fault == ("" if k == 0 and where == "learn" else fault)


def test_an_estimate_so_large_that_the_law_overflows_is_replaced_by_zero():
    smc = SlidingModeController(MODEL, T, estimator=Recorder((1e307, 1e307)), **SMC)
    plain = SlidingModeController(MODEL, T, **SMC)
    q, qd = np.zeros(2), np.zeros(2)
    ref = (np.zeros((3, 2)), np.zeros((3, 2)))  # at rest on the reference: inside the sector
    u = smc.step(q, qd, *ref)
    assert smc.last.inside and smc.last.fault == "estimate"
    np.testing.assert_array_equal(u, plain.step(q, qd, *ref))


def test_a_held_step_records_nan_diagnostics_of_the_right_shapes():
    smc = CONTROLLERS["NN-SMC"]()
    held = smc.step(*good_state(0), *reference(0))
    smc.step(np.array([np.nan, 0.0]), np.zeros(2), *reference(1))
    last = smc.last
    assert last.fault == "measurement" and last.inside is False and last.saturated is False
    assert np.isnan(last.sigma_tilde_norm)
    assert last.chi.shape == (6,) and np.isnan(last.chi).all()
    for name in ("s", "sigma", "sigma_tilde", "u_eq", "u_n", "n", "n_hat"):
        assert getattr(last, name).shape == (2,) and np.isnan(getattr(last, name)).all(), name
    np.testing.assert_array_equal(last.u, held)


class Shaped:
    """A model or estimator whose output has the wrong shape."""

    def __init__(self, which):
        self.which = which

    def f(self, q, qd):
        return np.zeros(3) if self.which == "f" else np.zeros(2)

    def g(self, q):
        return np.eye(3) if self.which == "g" else np.eye(2)

    def predict_one(self, x):
        return np.zeros(3)

    def learn_one(self, x, y):
        pass


@pytest.mark.parametrize("make, args, name", [
    (lambda: SlidingModeController(Shaped("f"), T, **SMC), None, r"model\.f"),
    (lambda: SlidingModeController(Shaped("g"), T, **SMC), None, r"model\.g"),
    (lambda: SlidingModeController(MODEL, T, estimator=Shaped(""), **SMC), None,
     r"estimator\.predict_one"),
    (lambda: SlidingModeController(MODEL, T, **SMC),
     (np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros((2, 2))), "qd_ref"),
])
def test_outputs_and_arguments_of_the_wrong_shape_are_named(make, args, name):
    smc = make()
    args = args or (np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=name):
        smc.step(*args)


def test_a_measurement_that_overflows_the_law_is_a_measurement_fault():
    smc = SlidingModeController(MODEL, T, **SMC)
    u = smc.step(np.zeros(2), np.full(2, 1e306), *reference(0))  # T^-2 qd overflows (30)
    assert smc.last.fault == "measurement"
    np.testing.assert_array_equal(u, [0.0, 0.0])


def test_a_non_finite_lambda_matrix_is_refused_naming_it():
    with pytest.raises(ValueError, match="lambda_"):
        SlidingModeController(MODEL, T, lambda_=[[np.nan, 0.0], [0.0, 0.5]], **SMC)


def _learned_state(net):
    return {k: v.copy() for k, v in net.state_arrays().items()}


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the numpy learner's overflow notes
@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("delayed", [False, True], ids=["NN-SMC", "TDE+NN-SMC"])
def test_a_huge_finite_measurement_the_learner_refuses_leaves_the_nn_smc_working(backend,
                                                                                 delayed):
    """Issue 26 (2): qd = 1e300 gives a target n(k-1) whose squared error overflows; the
    learner refuses the pair (state unchanged) and the step goes on without it instead of
    raising out of the controller."""
    net = EMRAN(6, 2, backend=backend)
    estimator = DelayResidualEstimator(net, 2) if delayed else net
    smc = SlidingModeController(MODEL, T, estimator=estimator, **SMC)
    for k in range(3):
        smc.step(*good_state(k), *reference(k))
    before, seen = _learned_state(net), net._is[_state.N_SEEN]
    u = smc.step(np.zeros(2), np.full(2, 1e300), *reference(3))
    assert np.isfinite(u).all() and np.all(np.abs(u) <= LIMIT)
    assert smc.last.fault == "learning"
    after = _learned_state(net)
    for key in before:
        np.testing.assert_array_equal(after[key], before[key], err_msg=key)
    u = smc.step(np.full(2, 1e200), np.full(2, 1e300), *reference(4))
    assert np.isfinite(u).all() and np.all(np.abs(u) <= LIMIT)
    for k in range(5, 12):
        u = smc.step(*good_state(k), *reference(k))
        assert np.isfinite(u).all() and np.all(np.abs(u) <= LIMIT)
        assert smc.last.fault == ""
    assert net._is[_state.N_SEEN] > seen  # the good pairs after it are learned again


def test_a_plain_value_error_of_an_estimator_is_not_absorbed():
    """Only the learner's refusal of a sample is skipped: any other ValueError (a wrong shape,
    a bug of the caller) still stops the controller."""

    class Wrong(Recorder):
        def learn_one(self, x, y):
            raise ValueError("x must have shape (6,)")

    smc = SlidingModeController(MODEL, T, estimator=Wrong(), **SMC)
    smc.step(*good_state(0), *reference(0))
    with pytest.raises(ValueError, match="shape"):
        smc.step(*good_state(1), *reference(1))


def test_a_law_that_fails_even_without_its_estimate_holds_the_last_voltage(monkeypatch):
    from emran.control import law

    controller = SlidingModeController(MODEL, T, estimator=Recorder((0.1, -0.1)), **SMC)
    for k in range(3):
        held = controller.step(*good_state(k), *reference(k))
    real = law.switching
    calls = []

    def failing(*args):  # as a failing (31) does: the history untouched, the row not to be used
        calls.append(args[3].copy())
        args[11][...] = np.nan
        return law.E_UN, False

    monkeypatch.setattr(law, "switching", failing)
    u = controller.step(*good_state(3), *reference(3))
    np.testing.assert_array_equal(u, held)
    assert controller.last.fault == "law" and len(calls) == 2
    np.testing.assert_array_equal(calls[1], np.zeros(2))  # the retry was the law with n_hat = 0
    monkeypatch.setattr(law, "switching", real)
    u = controller.step(*good_state(4), *reference(4))
    assert np.isfinite(u).all() and controller.last.fault == ""
