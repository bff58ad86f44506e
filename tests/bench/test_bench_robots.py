"""The n-joint robot benchmark: its network holds the size it claims, its section is complete."""

import numpy as np

from emran.bench import robots


def test_benchmark_network_holds_exactly_its_neurons_while_learning():
    net = robots.network_with(18, 6, 20)
    rng = np.random.default_rng(1)
    for _ in range(200):
        step = net.learn_one(rng.uniform(-1, 1, 18), rng.uniform(-1, 1, 6))
        assert step.n_neurons == 20 and not step.grew and step.pruned == 0


def test_quick_section_reports_every_case_against_its_target():
    section = robots.run(quick=True)
    assert set(section.data["f_and_g_us"]) == {"puma560", "ur5", "panda"}
    for case in ("PinocchioModel.f_and_g", "NN-SMC step", "60 s Puma 560"):
        assert case in section.text
    assert section.text.count("target <=") == 6
    assert all(np.isfinite(v[0]) and v[0] > 0 for v in section.data["f_and_g_us"].values())
