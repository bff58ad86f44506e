"""The learner of the paper's section II: growing and pruning Gaussian RBF networks (RAN, MRAN,
EMRAN) trained by an EKF or the adaptive EKF."""

from emran.network._validation import LearnerRefusal
from emran.network.config import EMRANConfig
from emran.network.emran import EMRAN, LearnStep, state_checksum
from emran.network.standardized import Standardized

__all__ = ["EMRAN", "EMRANConfig", "LearnStep", "LearnerRefusal", "Standardized",
           "state_checksum"]
