"""The learner's compiled entry points, public for code that calls them from its own compiled
loop (:mod:`emran.study.compiled` fuses them into the closed loop of a sweep run).

They are the C library's step (``emran/export/c/emran_net.c``, the one ``emran export`` ships
and :class:`~emran.EMRAN` runs with ``backend="c"``) as ctypes functions, which numba calls in
nopython mode; ``tests/network/`` check that library against the pure functions of ``rbf``,
``growth``, ``pruning`` and ``kalman``.

The contract
------------
A learner's whole state is two flat buffers, ``fs`` (float64) and ``ist`` (int64); a C-stepped
one also has a ``handle`` (float64), the C learner bound to those buffers.
:meth:`EMRAN.kernel_handle` hands out ``(handle, ist)`` (the learner's own memory, not
copies). Every argument is a pointer, ``a.ctypes.data`` of a C-contiguous array:

- ``predict(handle, ist, x, out) -> int``: y_hat of (1) for the input x (m,) into ``out``
  (n,); 0, and nothing written, if x is not finite. Reads the state only.
- ``learn(handle, ist, x, y, out) -> int``: one observation (x (m,), y (n,)) in place; ``out``
  (2, n) receives the rows y_hat, e. A code >= 0 is ``grew + 2 gated + 4 pruned + 2**32 L``
  (L the neuron count after the step, also ``ist[N_NEURONS]``); -1 / -2: x / y not finite,
  -3: the step's filter failed, -4: ||e||^2 overflowed, -5: x beyond the learner's range, and
  then nothing of the state changed. :meth:`EMRAN.learn_one` raises
  :class:`~emran.network.LearnerRefusal` (a ValueError) for -1, -2, -4, -5 and ArithmeticError
  for -3.
- The buffers hold ``ist[CAPACITY]`` neurons. When a ``learn`` leaves ``ist[N_NEURONS] ==
  ist[CAPACITY]``, the caller returns to Python and calls :meth:`EMRAN.make_room` before the
  next ``learn`` (as ``learn_one`` does after such a step); the buffers are then new ones, so
  it takes them again from :meth:`EMRAN.kernel_handle`. The buffers grow up to
  :attr:`EMRAN.capacity` (``max_neurons``, or the most the memory limit allows), never past
  it: once they hold it (:attr:`EMRAN.buffers_can_grow` False) they never need room.
- The sizes are not checked here (the Python API checks them): x, y and out must have the
  learner's m, n and 2 n entries.
- Without the extension (an install on a machine with no C compiler, setup.py's optional
  build) both are None, and no learner has a handle.
"""

import ctypes

from emran.network._state import CAPACITY, N_NEURONS

__all__ = ["CAPACITY", "N_NEURONS", "learn", "predict"]

try:
    from emran._clib import LEARN_ADDRESS, PREDICT_ADDRESS
except ImportError:
    learn = predict = None
else:
    _P = ctypes.c_void_p
    learn = ctypes.CFUNCTYPE(ctypes.c_int64, _P, _P, _P, _P, _P)(LEARN_ADDRESS)
    predict = ctypes.CFUNCTYPE(ctypes.c_int64, _P, _P, _P, _P)(PREDICT_ADDRESS)
