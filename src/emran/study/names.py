"""The controllers' display names, declared once.

Every table, plot, settings file, sweep row and command line spells a controller as here; the
registry (:mod:`emran.study.registry`) declares the built-in kinds under these names, and every
module that picks one out (a table's column, a finding's pair) imports its constant instead of
retyping the string. The last three are not kinds of their own: a cold-started NN-SMC, the PID
with Table IV's gains retuned by one factor, and Table V's label for the NN-SMC.
"""

from __future__ import annotations

__all__ = ["AEKF_EMRAN_SMC", "BOUNDARY_LAYER_SMC", "COMPUTED_TORQUE", "EKF_EMRAN_SMC", "NN_SMC",
           "NN_SMC_COLD", "OLD_SPELLINGS", "PID", "PID_RETUNED", "SMC", "TDE_NN_SMC",
           "TDE_SMC", "VARIANT_OF"]

NN_SMC = "NN-SMC"
"""The paper's controller: the sliding mode law with an AEKF-EMRAN estimate of n(k)."""
EKF_EMRAN_SMC = "EKF-EMRAN SMC"
"""The same with the EMRAN trained by a plain EKF (Table V)."""
TDE_NN_SMC = "TDE+NN-SMC"
"""The ablation n_hat(k) = n(k-1) + h(chi(k))."""
SMC = "SMC"
"""The sliding mode law with no estimate (the paper's DT-SMC)."""
TDE_SMC = "TDE-SMC"
"""The sliding mode law with the time-delay estimate n_hat(k) = n(k-1)."""
BOUNDARY_LAYER_SMC = "Boundary-layer SMC"
PID = "PID"
COMPUTED_TORQUE = "Computed torque"

NN_SMC_COLD = "NN-SMC (cold start)"
"""The NN-SMC whose network starts empty at the test."""
PID_RETUNED = "PID (retuned)"
"""Table IV's gains times the factor chosen on a training reference."""
AEKF_EMRAN_SMC = "AEKF-EMRAN SMC"
"""Table V's name of the NN-SMC."""

VARIANT_OF = {NN_SMC_COLD: NN_SMC, PID_RETUNED: PID}
"""The run variants and the registered kind each one is (with other settings or another
start: an empty network, Table IV's gains times one factor)."""

OLD_SPELLINGS = {BOUNDARY_LAYER_SMC: ("boundary-layer SMC",), COMPUTED_TORQUE: ("computed torque",)}
"""Earlier spellings, which still find their controller (committed sweep specs and results
use them)."""
