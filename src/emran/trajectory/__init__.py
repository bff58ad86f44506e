"""The discrete-time reference generator [71] and the paper's reference trajectories.

``ReferenceGenerator`` runs online, one sample at a time; ``generate`` computes a whole
``Reference`` ahead (with the two look-ahead samples the controller needs); ``paper_reference`` and
``training_references`` are the test and training sequences of the experiments (section IV).
"""

from .generator import ReferenceGenerator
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
    "minimum_time",
    "paper_reference",
    "step_targets",
    "training_references",
]
