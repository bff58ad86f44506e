"""The soak (emran.bench.soak) at 10^5 samples: the full 10^6 are a benchmark case."""

import pytest

from emran.bench.soak import ERROR_GROWTH, checks, soak
from emran.study.controllers import network_config, new_network

pytestmark = pytest.mark.slow  # long runs: the long tier


def test_a_long_nn_smc_run_stays_finite_bounded_and_flat():
    """The experiments' network as shipped (no cap), learning through 17 laps with payload
    changes: its error stays within the bound set by its first tenth (PAPER-NOTES 21)."""
    out = soak(10**5, coarse_bounds=True)
    assert out["samples"] == 10**5 and out["payload_changes"] > 0
    assert out["non_finite"] == 0
    assert out["error_bounded"], out["max_error_deg"]
    assert max(out["max_error_deg"]) <= ERROR_GROWTH * out["max_error_deg"][0]
    if out["rss_growth_after_first_tenth_kib"] is not None:  # Linux
        assert out["rss_growth_after_first_tenth_kib"] < 1024


def test_a_capped_network_never_exceeds_its_cap():
    out = soak(2 * 10**4, coarse_bounds=True, max_neurons=5)
    assert max(out["max_neurons"]) <= 5 and out["final_neurons"] <= 5


def test_the_checks_follow_the_figures():
    # hand-made tenths: at the bound is within it, above it is not; a network larger in the
    # second half than ever in the first is still growing
    assert checks([2.0, 2.0 * ERROR_GROWTH], [4, 4]) == {
        "error_bound_deg": 2.0 * ERROR_GROWTH, "error_bounded": True, "neurons_bounded": True}
    assert not checks([1.0, 1.01 * ERROR_GROWTH], [4, 4])["error_bounded"]
    assert not checks([1.0, 1.0, 1.0, 1.0], [3, 4, 5, 3])["neurons_bounded"]
    # a capped network reaching its cap late is bounded; above the cap it would not be
    assert checks([1.0, 1.0, 1.0, 1.0], [3, 4, 5, 5], cap=5)["neurons_bounded"]
    assert not checks([1.0, 1.0, 1.0, 1.0], [3, 4, 6, 5], cap=5)["neurons_bounded"]


def test_a_given_network_is_the_one_that_runs():
    net = new_network(seed=0, config=network_config().replace(max_neurons=3))
    out = soak(600, coarse_bounds=True, network=net)
    assert out["final_neurons"] == net.n_neurons <= 3 and net.n_neurons > 0


@pytest.mark.parametrize("kw, name", [({"n_samples": 5}, "n_samples"),
                                      ({"n_samples": 1e5}, "n_samples"),
                                      ({"n_samples": 100, "controller": "PID"}, "controller"),
                                      ({"n_samples": 100, "controller": "TDE-SMC",
                                        "network": new_network()}, "network"),
                                      ({"n_samples": 100, "network": object()}, "network")])
def test_bad_soak_arguments_are_refused_naming_them(kw, name):
    with pytest.raises(ValueError, match=name):
        soak(**{"coarse_bounds": True, **kw})
