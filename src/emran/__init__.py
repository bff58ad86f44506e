"""emran: online minimal resource allocating RBF networks and neural sliding mode control.

The learner of the paper's section II is :class:`EMRAN`, configured by :class:`EMRANConfig`;
:class:`Standardized` puts one behind online standardisation, for data of any scale.
"""

from emran.network import EMRAN, EMRANConfig, LearnStep, Standardized

__version__ = "0.1.0"
__all__ = ["EMRAN", "EMRANConfig", "LearnStep", "Standardized", "__version__"]
