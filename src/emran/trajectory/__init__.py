"""The discrete-time reference generator [71] and the paper's reference trajectories.

``ReferenceGenerator`` runs online, one sample at a time; ``generate`` computes a whole
``Reference`` ahead (with the two look-ahead samples the controller needs); ``paper_reference`` and
``training_references`` are the test and training sequences of the experiments (section IV);
``joint_space_reference`` builds the test sequence for any n-joint arm within its limits.
"""

from .generator import ReferenceGenerator
from .joint_space import joint_space_reference, reference_workspace
from .paper import (
    PAPER_MAX_ACCELERATION,
    PAPER_MAX_VELOCITY,
    WORKSPACE,
    paper_reference,
    training_references,
)
from .reference import Reference, generate, minimum_time, step_targets

__all__ = [
    "PAPER_MAX_ACCELERATION",
    "PAPER_MAX_VELOCITY",
    "WORKSPACE",
    "Reference",
    "ReferenceGenerator",
    "generate",
    "joint_space_reference",
    "minimum_time",
    "paper_reference",
    "reference_workspace",
    "step_targets",
    "training_references",
]
