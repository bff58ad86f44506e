"""The tuning procedure of emran.experiments.tuning, on a tiny budget (structure, not results)."""

import math

import numpy as np
import pytest

from emran.experiments import tuning as tu
from emran.network import EMRANConfig
from emran.study import paper_setup, training
from emran.study.scenarios import ACCELERATION_MARGIN, SCENARIOS, SPEED_MARGIN
from emran.trajectory import PAPER_MAX_ACCELERATION, PAPER_MAX_VELOCITY, WORKSPACE

DURATION = 5.0


@pytest.fixture(scope="module")
def experiment():
    """The reproduction's experiment, with its sectors on a coarse workspace grid (speed only:
    the procedure is what is tested here)."""
    def coarse_bounds(model, uncertainty, dt):
        return model.bounds(WORKSPACE[:, 0], WORKSPACE[:, 1],
                            np.full(2, SPEED_MARGIN * PAPER_MAX_VELOCITY), uncertainty, dt=dt,
                            qdd_max=np.full(2, ACCELERATION_MARGIN * PAPER_MAX_ACCELERATION),
                            n_grid=3, n_speed_grid=2)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(paper_setup, "sector_bounds", coarse_bounds)
        return paper_setup.PaperSetup("analytic", quick=True)


@pytest.fixture(scope="module")
def searched(experiment):
    grid = (("payloads", [(0.0, 1.0, 2.0), (0.0,)]),)
    return tu.tune(True, grid, exp=experiment, n_training=1, duration=DURATION)


def test_candidate_defaults_are_table_one():
    assert tu.Candidate().config(True) == EMRANConfig.paper()
    assert tu.Candidate().config(False) == EMRANConfig.paper(adaptive=False)
    # the first value of every coordinate is Table I (or the untuned protocol)
    for name, values in tu.COORDINATES:
        assert tu.Candidate().with_value(name, values[0]) == tu.Candidate()


def test_noise_coordinate_means_floor_for_aekf_and_constant_q_for_ekf():
    c = tu.Candidate().with_value("process_noise", 1e-4)
    assert c.config(True).process_noise_floor == 1e-4
    assert c.config(True).process_noise0 == EMRANConfig.paper().process_noise0
    assert c.config(False).process_noise0 == 1e-4
    assert c.config(False).process_noise_floor == 0.0


def test_objective_penalises_neurons_and_divergence():
    assert tu.objective([[1.0, 1.0]], [[1.0, 2.0]], 20) == pytest.approx(1.5)
    assert tu.objective([[1.0, 1.0]], [[1.0, 2.0]], 25) == pytest.approx(1.5 * 1.5)
    assert tu.objective([[math.inf, 1.0]], [[1.0, 2.0]], 5) == math.inf


def test_search_evaluates_each_candidate_once_and_keeps_the_best(searched):
    best, history = searched
    # Table I start plus the one new value of the grid; the start is not run twice
    assert len(history) == 2
    assert len({ev.candidate for ev in history}) == 2
    assert best.objective == min(ev.objective for ev in history)
    for ev in history:
        assert set(ev.iae) == set(SCENARIOS) and set(ev.total_variation) == set(SCENARIOS)
        assert all(np.isfinite(ev.iae[sc]).all() for sc in SCENARIOS)
        assert 0 <= ev.mean_neurons <= ev.max_neurons <= tu.SAFETY_CAP
        assert np.isfinite(ev.objective) and ev.objective > 0


def test_search_never_uses_the_test_reference(experiment, monkeypatch):
    """Only the training family: building the test reference would fail the search."""
    def forbidden(*args, **kwargs):
        raise AssertionError("the tuning used paper_reference")

    monkeypatch.setattr(paper_setup, "paper_reference", forbidden)
    monkeypatch.setattr(tu, "training_references", _only_tuning_seeds(tu.training_references))
    tu.tune(False, (("p0", [0.2]),), exp=experiment, n_training=1, duration=2.0)


def _only_tuning_seeds(original):
    def wrapped(seed, *args, **kwargs):
        assert seed in (tu.TRAINING_SEED, tu.VALIDATION_SEED)
        return original(seed, *args, **kwargs)
    return wrapped


def test_training_payloads_end_with_the_protocols_last():
    assert training.training_payloads(3, (0.0, 1.0, 2.0)) == [0.0, 1.0, 2.0]
    assert training.training_payloads(4, (1.0, 2.0, 0.0)) == [0.0, 1.0, 2.0, 0.0]
    assert training.training_payloads(2, (0.0,)) == [0.0, 0.0]
