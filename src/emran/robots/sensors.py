"""Potentiometers and tachometers: what the controller reads of the true state."""

from typing import NamedTuple

import numpy as np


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
        y = np.array(x, dtype=float)
        if self.noisy:
            y += self.noise_std * rng.standard_normal(y.shape)
        if self.quantised:
            y = quantize(y, self.step)
        return y


class SensorModel:
    """The arm's sensors for a given :class:`Uncertainty` (noise, resolution) and random generator.

    >>> from emran.robots import Uncertainty
    >>> sensors = SensorModel(Uncertainty(position_resolution=0.01), np.random.default_rng(0))
    >>> sensors.read(np.array([0.123, 0.5]), np.array([1.0, 2.0])).q
    array([0.12, 0.5 ])
    """

    def __init__(self, uncertainty, rng):
        self.position = Channel(uncertainty.position_noise, uncertainty.position_resolution)
        self.velocity = Channel(uncertainty.velocity_noise, uncertainty.velocity_resolution)
        self.rng = rng

    def read(self, q, qd):
        """The :class:`Measurement` of the true ``q``, ``qd`` (copies, never the plant's arrays)."""
        return Measurement(self.position.read(q, self.rng), self.velocity.read(qd, self.rng))
