"""A robot's nominal model and simulated truth: the fast implementation where it has one.

Every arm is a :class:`~emran.robots.Robot`. Its general implementation is the rigid-body one
of its description: :class:`~emran.robots.PinocchioModel` as the nominal model and
:class:`~emran.robots.RobotPlant` (MuJoCo) as the truth, the ``robots`` extra. A robot that
also carries closed-form parameters (``robot.analytic``, the 2-link built-ins ``ericc_like`` and
``siciliano``) gets the analytic ones instead, chosen here and nowhere else:
:class:`~emran.robots.NominalModel` (the equations of section III-A) and
:class:`~emran.robots.AnalyticPlant` (their compiled RK4), on the base install and faster
(BENCHMARKS.md times both plants). The two are the same arm:
``tests/robots/test_robots_pinocchio.py`` checks the model against Pinocchio on the robot's
description and ``tests/robots/test_robots_implementation.py`` the plant against MuJoCo.
"""

from __future__ import annotations

from emran.robots.analytic import AnalyticPlant
from emran.robots.nominal import NominalModel
from emran.robots.robot_plant import RobotPlant

__all__ = ["IMPLEMENTATIONS", "implementation_of", "nominal_model", "truth_plant"]

IMPLEMENTATIONS = ("analytic", "rigid-body")
"""The two implementations of a robot: closed form (its ``analytic`` parameters) or its
description's rigid bodies (Pinocchio, MuJoCo)."""


def implementation_of(robot, prefer: str | None = None) -> str:
    """Which implementation runs ``robot``: ``prefer`` (one of :data:`IMPLEMENTATIONS`) if
    given, else the analytic one when the robot has it."""
    if prefer is None:
        return "analytic" if robot.analytic is not None else "rigid-body"
    if prefer not in IMPLEMENTATIONS:
        raise ValueError(f"prefer: expected one of {IMPLEMENTATIONS} or None, got {prefer!r}")
    if prefer == "analytic" and robot.analytic is None:
        raise ValueError(f"prefer: {robot.name!r} has no analytic implementation (its "
                         f"Robot.analytic is None); expected 'rigid-body' or None")
    return prefer


def nominal_model(robot, prefer: str | None = None):
    """The nominal model of ``robot`` (f and g of (24), the sector bounds of (32))."""
    if implementation_of(robot, prefer) == "analytic":
        return NominalModel(robot.analytic)
    # Pinocchio is the robots extra: imported when a rigid-body model is first built
    from emran.robots.pinocchio_model import PinocchioModel

    return PinocchioModel(robot)


def truth_plant(robot, uncertainty=None, dt: float = 0.01, seed: int = 0,
                prefer: str | None = None):
    """The simulated truth of ``robot`` under ``uncertainty``, sampled every ``dt`` s, its
    sensor noise seeded by ``seed``."""
    if implementation_of(robot, prefer) == "analytic":
        return AnalyticPlant(robot.analytic, uncertainty, dt=dt, seed=seed)
    return RobotPlant(robot, uncertainty, dt=dt, seed=seed)
