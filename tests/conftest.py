"""Fixtures more than one test module needs."""

from types import SimpleNamespace

import pytest

import emran.experiments
from emran.cli import main
from emran.study import paper_setup
from emran.trajectory import paper_reference, training_references


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """``emran reproduce --quick --seeds 1`` end to end, on short references (15-s test, 5-s
    training): ``code``, ``out`` (what the command wrote) and ``deployable`` (the controllers
    it handed to ``write_outputs``, before any of them ran: what ``emran export --from``
    deploys). One run shared by the modules that read what the command writes."""
    out = tmp_path_factory.mktemp("reproduce")
    handed = {}
    write_outputs = emran.experiments.write_outputs

    def spy(results, runs, folder, deployable=None):
        handed["deployable"] = deployable
        return write_outputs(results, runs, folder, deployable)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(paper_setup, "paper_reference", lambda dt: paper_reference(dt, duration=15.0))
        mp.setattr(paper_setup, "training_references",
                   lambda seed, n, dt, duration: training_references(seed, n=1, dt=dt,
                                                                     duration=5.0))
        mp.setattr(emran.experiments, "write_outputs", spy)
        code = main(["reproduce", "--quick", "--seeds", "1", "--out", str(out)])
    return SimpleNamespace(code=code, out=out, deployable=handed.get("deployable"))
