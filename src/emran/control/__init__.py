"""Controllers mapping measurements to joint voltages (paper section III-B, Tables II and IV).

All controllers share one step: ``u = controller.step(q, qd, q_ref, qd_ref)`` with the measured
q, qd (n,) at sample k and the reference q_ref, qd_ref (3, n) at k, k+1, k+2; ``reset()`` clears
the state and ``last`` holds the diagnostics of the last step. The sliding mode controller uses a
nominal model and an uncertainty estimator only through small protocols (``f``/``g`` and
``predict_one``/``learn_one``), so this package imports nothing else of ``emran`` but the
learner's :class:`~emran.network.LearnerRefusal`, one of the estimator failures a step absorbs.
"""

from emran.control.boundary_layer import BoundaryLayerSMC, BoundaryLayerStep
from emran.control.computed_torque import ComputedTorqueController, ComputedTorqueStep
from emran.control.estimators import (
    GUARD_WINDOW,
    DelayResidualEstimator,
    DisturbanceObserver,
    Estimator,
    GuardedEstimator,
    SecondOrderDelayEstimator,
    TimeDelayEstimator,
    ZeroEstimator,
)
from emran.control.pid import PAPER_TABLE4, PIDController, PIDStep
from emran.control.smc import PAPER_RHO_S, PAPER_TABLE2, Model, SlidingModeController, SMCStep

__all__ = [
    "GUARD_WINDOW",
    "PAPER_RHO_S",
    "PAPER_TABLE2",
    "PAPER_TABLE4",
    "BoundaryLayerSMC",
    "BoundaryLayerStep",
    "ComputedTorqueController",
    "ComputedTorqueStep",
    "DelayResidualEstimator",
    "DisturbanceObserver",
    "Estimator",
    "Model",
    "PIDController",
    "PIDStep",
    "GuardedEstimator",
    "SMCStep",
    "SecondOrderDelayEstimator",
    "SlidingModeController",
    "TimeDelayEstimator",
    "ZeroEstimator",
]
