"""The simulated arm (paper section III-A): parameters, nominal model, uncertainty, sensors, plants.

``robots`` imports nothing else of the package (numpy, numba, mujoco only).
"""

from emran.robots.analytic import AnalyticPlant
from emran.robots.calibration import calibration_figures
from emran.robots.mujoco_plant import MujocoPlant, arm_mjcf
from emran.robots.nominal import ModelBounds, NominalModel
from emran.robots.parameters import ERICC_WORKSPACE, ArmParameters, Workspace
from emran.robots.sensors import Measurement
from emran.robots.uncertainty import Uncertainty

__all__ = [
    "ERICC_WORKSPACE",
    "AnalyticPlant",
    "ArmParameters",
    "Measurement",
    "ModelBounds",
    "MujocoPlant",
    "NominalModel",
    "Uncertainty",
    "Workspace",
    "arm_mjcf",
    "calibration_figures",
]
