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


def read_sensor(x, noise_std, step, rng):
    """One channel per joint: white Gaussian noise on the analogue signal, then ADC quantisation."""
    noisy = x + noise_std * rng.standard_normal(x.shape) if np.any(noise_std > 0.0) else x
    return quantize(noisy, step)


class SensorModel:
    """The arm's sensors for a given :class:`Uncertainty` (noise, resolution) and random generator.

    >>> from emran.robots import Uncertainty
    >>> sensors = SensorModel(Uncertainty(position_resolution=0.01), np.random.default_rng(0))
    >>> sensors.read(np.array([0.123, 0.5]), np.array([1.0, 2.0])).q
    array([0.12, 0.5 ])
    """

    def __init__(self, uncertainty, rng):
        self.position_noise = np.array(uncertainty.position_noise)
        self.velocity_noise = np.array(uncertainty.velocity_noise)
        self.position_resolution = np.array(uncertainty.position_resolution)
        self.velocity_resolution = np.array(uncertainty.velocity_resolution)
        self.rng = rng

    def read(self, q, qd):
        """The :class:`Measurement` of the true ``q``, ``qd`` (copies, never the plant's arrays)."""
        return Measurement(
            read_sensor(
                np.array(q, dtype=float), self.position_noise, self.position_resolution, self.rng
            ),
            read_sensor(
                np.array(qd, dtype=float), self.velocity_noise, self.velocity_resolution, self.rng
            ),
        )
