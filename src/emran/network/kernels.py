"""The learner's compiled entry kernels, public for code that calls them from its own compiled
loop (:mod:`emran.study.compiled` fuses them into the closed loop of a sweep run).

They are the kernels :class:`~emran.EMRAN` calls for ``predict_one`` and ``learn_one``;
``tests/network/`` check them against the pure functions of ``rbf``, ``growth``,
``pruning`` and ``kalman``.

The buffer contract
-------------------
A learner's whole state is two flat buffers, ``fs`` (float64) and ``ist`` (int64), which
:meth:`EMRAN.kernel_buffers` hands out (the learner's own memory, not copies):

- ``predict(x, fs, ist, out) -> bool``: y_hat of (1) for the input x (m,) into ``out`` (n,);
  False, and nothing written, if x is not finite. Reads the buffers only.
- ``learn(x, y, fs, ist, out) -> int``: one observation (x (m,), y (n,)) in place; ``out``
  (2, n) receives the rows y_hat, e. A code >= 0 is ``grew + 2 gated + 4 pruned + 2**32 L``
  (L the neuron count after the step, also ``ist[N_NEURONS]``); -1 / -2: x / y not finite,
  -3: the step's filter failed, -4: ||e||^2 overflowed, and then nothing of the state changed.
  :meth:`EMRAN.learn_one` raises :class:`~emran.network.LearnerRefusal` (a ValueError)
  for -1, -2, -4 and ArithmeticError for -3.
- The buffers hold ``ist[CAPACITY]`` neurons. When a ``learn`` leaves ``ist[N_NEURONS] ==
  ist[CAPACITY]``, the caller returns to Python and calls :meth:`EMRAN.make_room` before the
  next ``learn`` (as ``learn_one`` does after such a step); the buffers are then new ones, so
  it takes them again from :meth:`EMRAN.kernel_buffers`. The buffers grow up to
  :attr:`EMRAN.capacity` (``max_neurons``, or the most the memory limit allows), never past
  it: once they hold it (:attr:`EMRAN.buffers_can_grow` False) they never need room.
- Only the ``"numba"`` backend's learner runs these kernels by itself; the ``"numpy"``
  backend computes the same maths with another rounding.
"""

from emran.network._kernels import learn, predict
from emran.network._state import CAPACITY, N_NEURONS

__all__ = ["CAPACITY", "N_NEURONS", "learn", "predict"]
