"""What both plants share: argument checks, the clock, the payload switch, the sensors."""

import math

import numpy as np

from emran.robots._fast import saturate_into
from emran.robots._validation import N_JOINTS, check_scalar, joint_vector
from emran.robots.sensors import SensorModel
from emran.robots.uncertainty import Uncertainty


class ActuatorDelay:
    """The actuator delay of an :class:`Uncertainty` (``actuator_delay`` samples, PAPER-NOTES
    27): :meth:`push` takes the command of sample k and returns the one the actuator acts on
    over it, that of sample k - delay (zeros before the first); delay 0 passes it through.

    >>> line = ActuatorDelay(1, 2)
    >>> line.push(np.array([1.0, 2.0])), line.push(np.array([3.0, 4.0]))
    (array([0., 0.]), array([1., 2.]))
    """

    def __init__(self, delay: int, n_joints: int):
        self.delay = int(delay)
        self._buffer = np.zeros((self.delay, n_joints))
        self._next = 0

    def reset(self) -> None:
        """Forget the commands held (zeros again)."""
        self._buffer[:] = 0.0
        self._next = 0

    def push(self, u: np.ndarray) -> np.ndarray:
        """The command to act on now, given this sample's ``u`` (n,)."""
        if self.delay == 0:
            return u
        out = self._buffer[self._next].copy()
        self._buffer[self._next] = u
        self._next = (self._next + 1) % self.delay
        return out


class SampledPlant:
    """Base of :class:`AnalyticPlant` and :class:`MujocoPlant`: a sampled arm driven by voltages.

    The command is held over each sample (zero-order hold), saturated at the amplifier,
    clip(u, -U_M, U_M), and the disturbance d(t) of the :class:`Uncertainty` is added after it:
    applied voltage = clip(u, -U_M, U_M) + d(t). The disturbance is a voltage in the armature
    circuit beyond the amplifier (supply ripple, an injected test signal), so the controller knows
    exactly the saturated command it applied (PAPER-NOTES 6), and d(t) is the paper's "disturbance
    added to the voltage inputs". With an ``actuator_delay`` of d samples the arm acts over
    sample k on the command of sample k - d (:class:`ActuatorDelay`); ``applied_voltage`` stays
    the command sent, the one the controller knows. Subclasses implement ``_set_state``,
    ``_true_state`` and ``_advance``.

    Attributes
    ----------
    applied_voltage : (2,) the saturated command of the last step (V), the u(k) of PAPER-NOTES 6.
    truth_params : ArmParameters of the true arm (errors applied, payload excluded).
    params, uncertainty, dt, voltage_limit, n_joints : as given / derived.
    """

    n_joints = N_JOINTS

    def __init__(self, params, uncertainty, dt, seed):
        if uncertainty is None:
            uncertainty = Uncertainty()
        if not isinstance(uncertainty, Uncertainty):
            raise ValueError(
                f"uncertainty must be an Uncertainty, got {type(uncertainty).__name__}"
            )
        self.params = params
        self.uncertainty = uncertainty
        self.dt = check_scalar(dt, "dt", positive=True)
        self.voltage_limit = params.voltage_limit
        self.truth_params = uncertainty.truth_parameters(params)
        self._sensors = SensorModel(uncertainty, np.random.default_rng(seed))
        self._steps = 0
        self.applied_voltage = np.zeros(N_JOINTS)
        self._delay = ActuatorDelay(uncertainty.actuator_delay, N_JOINTS)
        # the first sample index with the payload on (see payload_on), so no float test per step
        self._drop_step = math.inf
        if uncertainty.payload_mass > 0.0:
            self._payload_step = max(0, math.ceil(uncertainty.payload_time / self.dt - 1e-9))
            if uncertainty.payload_drop_time is not None:
                self._drop_step = math.ceil(uncertainty.payload_drop_time / self.dt - 1e-9)
        else:
            self._payload_step = math.inf

    @property
    def time(self):
        """Time of the current sample (s)."""
        return self._steps * self.dt

    @property
    def payload_on(self):
        """Whether the tip carries the payload during the coming sample: from the first sample at
        or after ``payload_time`` to the last before ``payload_drop_time`` (to 1e-9 of a
        sample)."""
        return self._payload_step <= self._steps < self._drop_step

    @property
    def state(self):
        """The true (q, qd), copies: for metrics only, a controller reads :meth:`step`'s output."""
        q, qd = self._true_state()
        return np.array(q, dtype=float), np.array(qd, dtype=float)

    def reset(self, q, qd=None):
        """Put the arm at (q, qd) (rad, rad/s; at rest by default) at time 0; return the reading."""
        q = joint_vector(q, "q")
        qd = np.zeros(N_JOINTS) if qd is None else joint_vector(qd, "qd")
        self._steps = 0
        self.applied_voltage = np.zeros(N_JOINTS)
        self._delay.reset()
        self._set_state(q, qd)
        return self._sensors.read(*self._true_state())

    def step(self, u):
        """Apply the voltages ``u`` (2,) for one sample; returns the next :class:`Measurement`."""
        try:
            u = np.asarray(u, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"u must be a float array of shape ({N_JOINTS},)") from None
        if u.shape != (N_JOINTS,):
            raise ValueError(f"u must have shape ({N_JOINTS},), got {u.shape}")
        applied = np.empty(N_JOINTS)
        if not saturate_into(u, self.voltage_limit, applied):
            raise ValueError(f"u must be finite, got {u}")
        self._advance(self._delay.push(applied))
        self.applied_voltage = applied
        self._steps += 1
        return self._sensors.read(*self._true_state())
