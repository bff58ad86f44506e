"""The sliding mode law's compiled one-sample kernels, public for code that fuses them into a
compiled closed loop (:mod:`emran.study.compiled`). They are the ones
:class:`~emran.control.SlidingModeController` calls; ``tests/study/test_fast_paths.py`` checks them
against the pure functions of :mod:`emran.control.smc`."""

from emran.control._fast import (
    HIST_S,
    N_HIST,
    N_ROWS,
    ROW_CHI,
    ROW_N,
    ROW_N_HAT,
    ROW_U_OUT,
    surface_into,
    switching_into,
)

__all__ = ["HIST_S", "N_HIST", "N_ROWS", "ROW_CHI", "ROW_N", "ROW_N_HAT", "ROW_U_OUT",
           "surface_into", "switching_into"]
