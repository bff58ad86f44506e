"""The sliding mode controller as the C library runs it (``emran_smc`` of
``emran/export/c/emran_smc.c``): which Python controllers it implements, and one of them
compiled, for the sweeps' closed loop, so that the loop runs what ``emran export`` deploys.

:func:`c_estimator` names a controller's estimator as the C does; ``emran export`` writes the
settings from it, the compiled loop of :mod:`emran.study.compiled` builds a
:class:`DeployedController` from it.
"""

from __future__ import annotations

import ctypes

import numpy as np

from emran import clib
from emran.control.estimators import (
    DelayResidualEstimator,
    GuardedEstimator,
    TimeDelayEstimator,
)
from emran.control.smc import OUTSIDE_RULES, SlidingModeController
from emran.network import EMRAN

__all__ = ["ESTIMATOR_KINDS", "DeployedController", "c_estimator", "step_c"]

ESTIMATOR_KINDS = ("none", "tde", "nn", "tde+nn")
"""The C controller's estimators, in the order of its EMRAN_EST_* codes: none (the standard
DT-SMC), the time-delay estimate n(k-1), a network h(chi), n(k-1) plus a network that learns
the residual."""


def c_estimator(controller, fresh_guard: bool = True) -> tuple[str, bool, object | None]:
    """``(kind, guarded, network)``: the estimator of ``controller`` as the C library names it
    (:data:`ESTIMATOR_KINDS`), whether its network's output is guarded
    (:class:`~emran.control.GuardedEstimator`, ``emran_smc_settings.guarded``) and the learner
    it carries (None for "none" and "tde"); ValueError with the reason when the C library
    cannot run it. The types are matched exactly: a subclass may change the maths.

    With ``fresh_guard`` a guard must have no record: an exported controller's guard starts
    empty (PAPER-NOTES 25), and the shipped controllers wrap each test run's freshly loaded
    network in a new guard, so the deployed controller starts as they do. The compiled loop
    copies a record in instead (``fresh_guard=False``)."""
    if type(controller) is not SlidingModeController:
        raise ValueError(f"the C library implements the sliding mode law (27)-(33) only, not "
                         f"{type(controller).__name__}")
    estimator = controller.estimator
    if estimator is None:
        return "none", False, None
    if type(estimator) is TimeDelayEstimator:
        return "tde", False, None
    kind = "nn"
    if type(estimator) is DelayResidualEstimator:
        kind, estimator = "tde+nn", estimator.estimator
    guarded = type(estimator) is GuardedEstimator
    if guarded:
        if fresh_guard and estimator.state.any():
            raise ValueError("its guard has a record already (GuardedEstimator.state); the C "
                             "controller's guard starts empty: export before it runs")
        estimator = estimator.estimator
    if type(estimator) is not EMRAN:  # a wrapper (Standardized, say) changes what h is
        raise ValueError(f"its estimator {type(estimator).__name__} is not an EMRAN")
    return kind, guarded, estimator


class DeployedController:
    """``controller`` as an ``emran_smc`` of the extension, sharing its network's C learner
    (the network's own buffers: what the C step learns, the network has learned).

    The guard's record is copied in at construction and back by :meth:`guard_back`. The
    controller's history starts empty, as after ``controller.reset()``. Raises ValueError when
    the C cannot run ``controller`` (:func:`c_estimator`) or its network is not on the C
    backend.
    """

    def __init__(self, controller):
        ext = clib.extension()
        if ext is None:
            raise ValueError("a deployed controller needs the compiled extension emran._clib")
        kind, guarded, network = c_estimator(controller, fresh_guard=False)
        if network is not None and network.backend != "c":
            raise ValueError(f"its network runs on {network.backend!r}, not the C library")
        self.network = network
        self._guard = None
        if guarded:
            inner = (controller.estimator.estimator if kind == "tde+nn"
                     else controller.estimator)
            self._guard = inner.state
        self.buffer = np.zeros(ext.SMC_FLOATS)
        self._ext = ext
        c = controller
        ext.smc_init(self.buffer, c.n_joints, float(c.dt), np.ascontiguousarray(c.Lambda),
                     float(c.alpha), np.ascontiguousarray(c.theta, dtype=np.float64),
                     float(c.rho_s), float(c.g_norm),
                     np.ascontiguousarray(c.voltage_limit, dtype=np.float64),
                     OUTSIDE_RULES.index(c.outside), ESTIMATOR_KINDS.index(kind), guarded,
                     network.kernel_handle()[0] if network is not None else None)
        if guarded:
            ext.smc_guard(self.buffer, self._guard, True)

    def pointers(self) -> tuple[int, int, np.ndarray]:
        """(the controller's address, its learner's handle address or 0, the learner's int
        buffer): the first arguments of :data:`step_c`. Asked again after the network made
        room (its int buffer is then a new one)."""
        if self.network is None:
            return self.buffer.ctypes.data, 0, np.zeros(1, dtype=np.int64)
        handle, ist = self.network.kernel_handle()
        return self.buffer.ctypes.data, handle.ctypes.data, ist

    def guard_back(self) -> None:
        """Copy the C guard's record into the Python guard's state (after a run)."""
        if self._guard is not None:
            self._ext.smc_guard(self.buffer, self._guard, False)


_C = clib.extension()
if _C is None:
    step_c = None
else:
    _P = ctypes.c_void_p
    step_c = ctypes.CFUNCTYPE(ctypes.c_int64, _P, _P, _P, _P, _P, _P, _P, _P,
                              _P)(_C.SMC_STEP_ADDRESS)
"""``step_c(smc, net, ist, q, qd, q_ref, f, g, diag) -> code``: one ``emran_smc_step`` for a
compiled caller (pointers; :meth:`DeployedController.pointers` gives the first three). ``diag``
(3 n + 2) receives u, n(k-1), n_hat(k), ||sigma~(k)||, inside; the code is the step's error (<
0, nothing changed) or its fault bits (>= 0: 0 is a step without a fallback). None without the
extension."""
