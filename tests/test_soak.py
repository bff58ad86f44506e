"""The soak (emran.bench.soak) at 5 x 10^4 samples: the full 10^6 are a benchmark case."""

import pytest

from emran.bench.soak import soak


def test_a_long_nn_smc_run_stays_finite_bounded_and_flat():
    out = soak(5 * 10**4, coarse_bounds=True, max_neurons=20)
    assert out["samples"] == 5 * 10**4 and out["payload_changes"] > 0
    assert out["non_finite"] == 0
    assert max(out["max_neurons"]) <= 20
    # a loose bound that catches divergence (the arm would leave by tens of degrees); the
    # slower degradation of the uncapped network over 10^6 samples is the benchmark's to show
    assert max(out["max_error_deg"]) < 10.0
    if out["rss_growth_after_first_tenth_kib"] is not None:  # Linux
        assert out["rss_growth_after_first_tenth_kib"] < 1024


@pytest.mark.parametrize("kw, name", [({"n_samples": 5}, "n_samples"),
                                      ({"n_samples": 1e5}, "n_samples"),
                                      ({"n_samples": 100, "controller": "PID"}, "controller")])
def test_bad_soak_arguments_are_refused_naming_them(kw, name):
    with pytest.raises(ValueError, match=name):
        soak(**{"coarse_bounds": True, **kw})
