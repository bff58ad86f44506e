"""The C real-time bench case: its controller holds 12 neurons and its footprint formula is the
library's."""

import pytest

from emran.bench import c_speed
from emran.export.build import find_compiler


@pytest.fixture(scope="module", autouse=True)
def _compiler():
    try:
        find_compiler()
    except RuntimeError as err:
        pytest.skip(str(err))


@pytest.mark.parametrize("n_joints", [2, 6])
def test_timed_controller_holds_its_size_and_reports_the_library_memory(n_joints):
    r = c_speed.time_controller(n_joints, steps=3000)
    assert r["steps"] == 3000 and r["joints"] == n_joints
    assert r["neurons"] == c_speed.N_NEURONS  # neither grew nor pruned while timed
    assert r["inside"] > 0  # the law's cancelling branch (the network's estimate) was used
    assert 0 < r["median_ns"] <= r["p99_ns"] <= r["max_ns"]
    winner = [f for f in c_speed.footprints(n_joints, r["sizeof_net"], r["sizeof_smc"])
              if f["capacity"] == c_speed.N_NEURONS and f["winner_only"]]
    assert winner[0]["bytes"] == r["sizeof_net"] + r["net_memory"] + r["sizeof_smc"]
