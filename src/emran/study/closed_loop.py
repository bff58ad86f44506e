"""One seeded closed-loop run on the simulated arm: the sampling time, the plant, the loop.

The one place ``reproduce``, the tuning, the benchmarks and the sweeps build and run a plant.
"""

from __future__ import annotations

from emran.robots import AnalyticPlant, MujocoPlant, Robot, RobotPlant
from emran.sim import simulate

__all__ = ["DT", "PLANT_KINDS", "make_plant", "run_closed_loop"]

DT = 0.01
"""The paper's sampling time (section IV-A), s."""
PLANT_KINDS = ("analytic", "mujoco")
"""The simulated arms: the numba RK4 model, or its independent MuJoCo twin."""


def make_plant(kind: str, params, uncertainty, seed: int, dt: float = DT):
    """The simulated arm: ``"analytic"`` (numba RK4) or ``"mujoco"`` (the independent twin)
    of the 2-link :class:`~emran.robots.ArmParameters` ``params``; for an n-joint
    :class:`~emran.robots.Robot`, its MuJoCo truth (``"mujoco"`` only). ``dt`` is the sampling
    time (default :data:`DT`, the paper's; ``emran conditions`` varies it)."""
    if kind not in PLANT_KINDS:
        raise ValueError(f"kind: expected one of {PLANT_KINDS}, got {kind!r}")
    if isinstance(params, Robot):
        if kind != "mujoco":
            raise ValueError(f"kind: an n-joint Robot runs on its MuJoCo truth ('mujoco'), "
                             f"got {kind!r}")
        return RobotPlant(params, uncertainty, dt=dt, seed=seed)
    cls = {"analytic": AnalyticPlant, "mujoco": MujocoPlant}[kind]
    return cls(params, uncertainty, dt=dt, seed=seed)


def run_closed_loop(controller, plant_kind: str, params, uncertainty, seed: int, reference):
    """One seeded run of ``controller`` along ``reference`` on the plant ``make_plant(
    plant_kind, params, uncertainty, seed, reference.dt)`` (``uncertainty`` is the truth it
    simulates; the plant samples as the reference does)."""
    return simulate(make_plant(plant_kind, params, uncertainty, seed, reference.dt), controller,
                    reference)
