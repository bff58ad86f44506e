"""Potentiometers and tachometers: what the controller reads of the true state."""

from typing import NamedTuple

import numpy as np
from numba import njit


class Measurement(NamedTuple):
    """One sensor reading: joint positions ``q`` (rad) and speeds ``qd`` (rad/s), each (2,)."""

    q: np.ndarray
    qd: np.ndarray


def quantize(x, step):
    """Round ``x`` to the nearest multiple of ``step`` per joint (the ADC); step 0 leaves x as is.

    >>> quantize(np.array([0.26, -0.26]), np.array([0.1, 0.0]))
    array([ 0.3 , -0.26])
    """
    safe = np.where(step > 0.0, step, 1.0)
    return np.where(step > 0.0, np.round(x / safe) * safe, x)


@njit(cache=True)
def reading_into(x, noise_std, step, z, offset, out):
    """Write quantize(x + noise_std z[offset:offset + n], step) into ``out`` (n,).

    The compiled form of a :class:`Channel` reading (``tests/study/test_fast_paths.py`` checks it
    against :func:`quantize`); ``offset`` < 0 means no noise. ``np.round`` rounds half to even in
    both.
    """
    for j in range(x.shape[0]):
        y = x[j]
        if offset >= 0:
            y += noise_std[j] * z[offset + j]
        if step[j] > 0.0:
            y = np.round(y / step[j]) * step[j]
        out[j] = y


@njit(cache=True)
def readings_into(q, qd, noise_std, step, draws, row, offsets, out):
    """Both channels' readings into ``out`` (2, n): positions, speeds, with the noise of
    ``draws[row]``; rows 0 (positions) and 1 (speeds) of ``noise_std``, ``step``, ``offsets``."""
    reading_into(q, noise_std[0], step[0], draws[row], offsets[0], out[0])
    reading_into(qd, noise_std[1], step[1], draws[row], offsets[1], out[1])


_NO_DRAWS = np.zeros(0)

#: Readings whose noise is drawn in one call; the stream is the same as one draw per reading.
NOISE_BLOCK = 256


class Channel:
    """One kind of sensor on every joint: white Gaussian noise on the analogue signal, then the ADC.

    >>> Channel(np.zeros(2), np.array([0.1, 0.1])).read(np.array([0.26, -0.06]), None)
    array([ 0.3, -0.1])
    """

    def __init__(self, noise_std, step):
        self.noise_std = np.asarray(noise_std, dtype=float)
        self.step = np.asarray(step, dtype=float)
        self.noisy = bool(np.any(self.noise_std > 0.0))
        self.quantised = bool(np.any(self.step > 0.0))

    def read(self, x, rng):
        """The reading (2,) of the true values ``x`` (2,), a new array."""
        x = np.asarray(x, dtype=float)
        y = np.empty(x.shape)
        z = rng.standard_normal(x.shape) if self.noisy else _NO_DRAWS
        reading_into(x, self.noise_std, self.step, z, 0 if self.noisy else -1, y)
        return y


class SensorModel:
    """The arm's sensors for a given :class:`Uncertainty` (noise, resolution) and random generator.

    The noise of ``NOISE_BLOCK`` readings is drawn in one call (positions first in each reading):
    the readings are those of one draw per channel and reading, but ``rng`` runs ahead of them,
    so give the model a generator of its own.

    >>> from emran.robots import Uncertainty
    >>> sensors = SensorModel(Uncertainty(position_resolution=0.01), np.random.default_rng(0))
    >>> sensors.read(np.array([0.123, 0.5]), np.array([1.0, 2.0])).q
    array([0.12, 0.5 ])
    """

    def __init__(self, uncertainty, rng):
        self.position = Channel(uncertainty.position_noise, uncertainty.position_resolution)
        self.velocity = Channel(uncertainty.velocity_noise, uncertainty.velocity_resolution)
        self.rng = rng
        n = self.position.noise_std.shape[0]
        self._noise_std = np.array([self.position.noise_std, self.velocity.noise_std])
        self._step = np.array([self.position.step, self.velocity.step])
        self._offsets = np.array([0 if self.position.noisy else -1,
                                  n * self.position.noisy if self.velocity.noisy else -1])
        self._n_draws = n * (self.position.noisy + self.velocity.noisy)
        self._draws = np.zeros((0, self._n_draws))
        self._row = 0

    def read(self, q, qd):
        """The :class:`Measurement` of the true ``q``, ``qd`` (copies, never the plant's arrays)."""
        if self._row == self._draws.shape[0]:
            self._draws = self.rng.standard_normal((NOISE_BLOCK, self._n_draws))
            self._row = 0
        out = np.empty((2, q.shape[0]))
        readings_into(q, qd, self._noise_std, self._step, self._draws, self._row, self._offsets,
                      out)
        self._row += 1
        return Measurement(out[0], out[1])
