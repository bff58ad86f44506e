"""The simulated arm (paper section III-A): parameters, nominal model, uncertainty, sensors, plants.

``robots`` imports nothing else of the package (numpy, numba, mujoco; pinocchio for
:class:`PinocchioModel`, the ``robots`` extra). An n-joint arm is a :class:`Robot` (a URDF or
MJCF description plus a :class:`VoltageActuation` or :class:`TorqueActuation`); ``load(name)``
gives the built-in ones.
"""

from emran.robots.actuation import TorqueActuation, VoltageActuation
from emran.robots.analytic import AnalyticPlant
from emran.robots.builtin import NAMES as BUILT_IN_ROBOTS
from emran.robots.builtin import catalogue, load
from emran.robots.calibration import calibration_figures
from emran.robots.description import Robot
from emran.robots.mujoco_plant import MujocoPlant, arm_mjcf
from emran.robots.nominal import ModelBounds, NominalModel
from emran.robots.parameters import ERICC_WORKSPACE, TWO_LINK_ARMS, ArmParameters, Workspace
from emran.robots.robot_plant import RobotPlant
from emran.robots.sensors import Measurement
from emran.robots.uncertainty import Uncertainty

__all__ = [
    "BUILT_IN_ROBOTS",
    "ERICC_WORKSPACE",
    "AnalyticPlant",
    "ArmParameters",
    "Measurement",
    "ModelBounds",
    "MujocoPlant",
    "NominalModel",
    "PinocchioModel",
    "Robot",
    "RobotPlant",
    "TWO_LINK_ARMS",
    "TorqueActuation",
    "Uncertainty",
    "VoltageActuation",
    "Workspace",
    "arm_mjcf",
    "calibration_figures",
    "catalogue",
    "load",
]


def __getattr__(name):
    # Pinocchio is the optional ``robots`` extra: imported when the nominal model is first used
    if name == "PinocchioModel":
        from emran.robots.pinocchio_model import PinocchioModel

        return PinocchioModel
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
