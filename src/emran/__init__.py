"""emran: online minimal resource allocating RBF networks and neural sliding mode control.

The learner of the paper's section II is :class:`EMRAN`, configured by :class:`EMRANConfig`.
"""

from emran.network import EMRAN, EMRANConfig, LearnStep

__version__ = "0.1.0"
__all__ = ["EMRAN", "EMRANConfig", "LearnStep", "__version__"]
