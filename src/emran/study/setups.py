"""Which setup runs a robot: one registry the run core, the sweeps and the conditions study
ask (issue 23, item 5).

A setup answers, for one robot: its plant parameters and nominal model, its scenarios and
sectors, its input limit, its test and training references, the network trained online for
the NN controllers, and each built-in controller for a spec. A 2-link arm that has the
paper's definitions runs with them (:class:`~emran.study.paper_arm.PaperArmSetup`); every
other robot with the rules of :class:`~emran.study.robot_setup.RobotSetup`.

>>> setup_class("ericc_like").__name__, setup_class("puma560").__name__
('PaperArmSetup', 'RobotSetup')
>>> setup_for("puma560").n_joints
6
"""

from __future__ import annotations

import functools

from emran.robots import BUILT_IN_ROBOTS, TWO_LINK_ARMS
from emran.study.paper_arm import PaperArmSetup
from emran.study.robot_setup import RobotSetup

__all__ = ["SETUPS", "setup_class", "setup_for"]

SETUPS = {name: PaperArmSetup for name in TWO_LINK_ARMS}
"""The robots that do not run with :class:`RobotSetup`, by name: the 2-link arms, whose
setup is the paper's."""


def setup_class(robot: str) -> type:
    """The setup class of the built-in robot ``robot``; ValueError naming it otherwise."""
    if robot not in BUILT_IN_ROBOTS:
        raise ValueError(f"robot: expected one of {list(BUILT_IN_ROBOTS)}, got {robot!r}")
    return SETUPS.get(robot, RobotSetup)


@functools.lru_cache(maxsize=8)
def setup_for(robot: str):
    """The setup of ``robot`` (built once per process)."""
    return setup_class(robot)(robot)
