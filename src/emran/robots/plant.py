"""What both plants share: argument checks, the clock, the payload switch, the sensors."""

import numpy as np

from emran.robots._validation import N_JOINTS, check_scalar, joint_vector
from emran.robots.sensors import SensorModel
from emran.robots.uncertainty import Uncertainty


class SampledPlant:
    """Base of :class:`AnalyticPlant` and :class:`MujocoPlant`: a sampled arm driven by voltages.

    The command is held over each sample (zero-order hold), saturated at the amplifier,
    clip(u, -U_M, U_M), and the disturbance d(t) of the :class:`Uncertainty` is added after it:
    applied voltage = clip(u, -U_M, U_M) + d(t). The disturbance is a voltage in the armature
    circuit beyond the amplifier (supply ripple, an injected test signal), so the controller knows
    exactly the saturated command it applied (PAPER-NOTES 6), and d(t) is the paper's "disturbance
    added to the voltage inputs". Subclasses implement ``_set_state``, ``_true_state`` and
    ``_advance``.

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

    @property
    def time(self):
        """Time of the current sample (s)."""
        return self._steps * self.dt

    @property
    def payload_on(self):
        """Whether the tip carries the payload during the coming sample."""
        unc = self.uncertainty
        return unc.payload_mass > 0.0 and self.time >= unc.payload_time - 1e-9 * self.dt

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
        self._set_state(q, qd)
        return self._sensors.read(*self._true_state())

    def step(self, u):
        """Apply the voltages ``u`` (2,) for one sample; returns the next :class:`Measurement`."""
        u = joint_vector(u, "u")
        applied = np.clip(u, -self.voltage_limit, self.voltage_limit)
        self._advance(applied)
        self.applied_voltage = applied
        self._steps += 1
        return self._sensors.read(*self._true_state())
