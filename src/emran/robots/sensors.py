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

    The compiled form of a :class:`Channel` reading (``tests/test_fast_paths.py`` checks it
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


_NO_DRAWS = np.zeros(0)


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

    Both channels' noise is drawn in one call, positions first, the same stream as one draw per
    channel.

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
        self._offsets = (0 if self.position.noisy else -1,
                         n * self.position.noisy if self.velocity.noisy else -1)
        self._n_draws = n * (self.position.noisy + self.velocity.noisy)

    def read(self, q, qd):
        """The :class:`Measurement` of the true ``q``, ``qd`` (copies, never the plant's arrays)."""
        z = self.rng.standard_normal(self._n_draws) if self._n_draws else _NO_DRAWS
        q_read, qd_read = np.empty(q.shape), np.empty(qd.shape)
        pos, vel = self.position, self.velocity
        reading_into(q, pos.noise_std, pos.step, z, self._offsets[0], q_read)
        reading_into(qd, vel.noise_std, vel.step, z, self._offsets[1], qd_read)
        return Measurement(q_read, qd_read)
