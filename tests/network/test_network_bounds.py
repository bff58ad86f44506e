"""Bounded cost (issue 26): growth stays within a finite capacity in every preset, also without
``max_neurons`` (the memory limit is the capacity), and the learner keeps learning there."""

import inspect

import numpy as np
import pytest

from emran import EMRAN, EMRANConfig, compat
from emran.network import emran as emran_module
from emran.network.config import DEFAULT_CAPACITY

PRESETS = sorted(name for name, member in vars(EMRANConfig).items()
                 if isinstance(member, classmethod) and name not in ("from_json", "compose"))


def noise(seed, N, m, n):
    """Inputs and targets independent of each other: nothing to learn, everything novel."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (N, m)), rng.normal(0.0, 1.0, (N, n))


def test_the_presets_are_every_classmethod_that_makes_a_config():
    assert PRESETS == ["mran", "online", "paper", "ran", "trajectory"]
    assert sorted(compat.PRESETS) == PRESETS  # the adapters' names find every preset
    for name in PRESETS:
        assert isinstance(getattr(EMRANConfig, name)(), EMRANConfig)


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_has_a_finite_default_capacity_stated_in_its_docstring(preset):
    make = getattr(EMRANConfig, preset)
    capacity = make().max_neurons
    assert isinstance(capacity, int) and 1 <= capacity <= DEFAULT_CAPACITY
    assert str(capacity) in inspect.getdoc(make)
    assert EMRAN(6, 2, make()).capacity == capacity


@pytest.mark.parametrize("preset, m", [("paper", 6), ("ran", 3), ("online", 6)])
def test_a_preset_at_its_default_capacity_fed_pure_noise_stops_growing_and_keeps_learning(
        preset, m):
    """The issue's case: 20 000 samples of noise grew ran() to 4156 neurons and paper() to
    4997. Each now fills its capacity, then keeps answering and adapting its neurons."""
    config = getattr(EMRANConfig, preset)()
    net = EMRAN(m, 2, config, seed=0)
    X, Y = noise(1, 20_000, m, 2)
    counts = np.array([net.learn_one(x, y).n_neurons for x, y in zip(X, Y, strict=True)])
    assert counts.max() == config.max_neurons  # reached, never passed
    full = np.flatnonzero(counts == config.max_neurons)[0]
    assert full < 19_000
    weights = net.weights
    for x, y in zip(X[:200], Y[:200], strict=True):
        step = net.learn_one(x, y)
        assert np.isfinite(step.prediction).all() and step.n_neurons <= config.max_neurons
    assert not np.array_equal(net.weights[: min(len(weights), net.n_neurons)],
                              weights[: min(len(weights), net.n_neurons)])


@pytest.mark.parametrize("backend, N", [("c", 20_000), ("numpy", 150)])
@pytest.mark.parametrize("preset", PRESETS)
def test_a_learner_of_every_preset_at_a_small_capacity_stays_there_and_keeps_answering(
        preset, backend, N):
    config = getattr(EMRANConfig, preset)(max_neurons=6)
    net = EMRAN(2, 1, config, backend=backend)
    X, Y = noise(2, N, 2, 1)
    counts = [net.learn_one(x, y).n_neurons for x, y in zip(X, Y, strict=True)]
    assert max(counts) == 6
    assert np.isfinite(net.predict_many(X[:50])).all()


@pytest.fixture
def limit(monkeypatch):
    """A memory limit of 256 KiB, so that an uncapped learner meets it within a test's time."""
    monkeypatch.setattr(emran_module, "MAX_STATE_BYTES", 2**18)
    return 2**18


def state_bytes(net):
    return sum(b.nbytes for b in net.kernel_buffers())


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_an_uncapped_learner_grows_its_buffers_only_up_to_the_memory_limit(limit,
                                                                           backend):
    """max_neurons=None: the buffers double while the network grows and stop at the most
    neurons that fit in the limit the constructor applies (here MRAN's full covariance
    meets it at a few dozen neurons; a small constant E3 grows one nearly every sample);
    there the learner stops growing and keeps learning."""
    config = EMRANConfig.mran(max_neurons=None, distance_decay=None, distance_threshold=0.01)
    net = EMRAN(2, 1, config, backend=backend)
    assert 16 < net.capacity < 200
    assert net._state_bytes(net.capacity) <= limit < net._state_bytes(net.capacity + 1)
    X, Y = noise(3, 150, 2, 1)
    counts = [net.learn_one(x, y).n_neurons for x, y in zip(X, Y, strict=True)]
    assert max(counts) == net.capacity
    assert not net.buffers_can_grow and not net.make_room()
    assert state_bytes(net) - net.kernel_buffers()[1].nbytes <= limit


def test_learn_many_of_an_uncapped_learner_stops_at_the_memory_limit(limit):
    net = EMRAN(2, 1, EMRANConfig.mran(max_neurons=None))
    batch = net.learn_many(*noise(4, 1500, 2, 1))
    assert batch.n_neurons.max() == net.capacity and not net.buffers_can_grow
    assert net.kernel_buffers()[0].nbytes <= limit


def test_a_capacity_above_the_initial_buffers_is_grown_into_not_allocated_up_front():
    """The buffers start at 16 neurons and double up to the cap: a large default capacity costs
    memory only once the network holds that many."""
    small = EMRAN(6, 2, EMRANConfig.mran(max_neurons=16))
    large = EMRAN(6, 2, EMRANConfig.mran())
    assert large.capacity == DEFAULT_CAPACITY and large.buffers_can_grow
    assert [b.shape for b in large.kernel_buffers()] == [b.shape for b in small.kernel_buffers()]
