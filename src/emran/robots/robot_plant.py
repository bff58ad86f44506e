"""The truth plant of an n-joint :class:`Robot` in MuJoCo, built from the same description.

The description's text is compiled by MuJoCo's own parser (``MjSpec``; URDF loads once its meshes
are dropped, see :mod:`emran.robots.description`), then edited from the actuation and the
:class:`Uncertainty`:

- each controlled joint gets the reflected rotor inertia as ``armature``, the viscous friction as
  ``damping`` and the truth's Coulomb friction as ``frictionloss`` (true stiction);
- a voltage joint gets a ``dcmotor`` actuator (gear k_r, resistance R_a, inductance L_a when
  nonzero, motor constant K = sqrt(k_t k_v) with the voltage scaled by sqrt(k_t / k_v), which
  gives the same torque and back-EMF as k_t, k_v); the voltage at the motor is
  k_a (clip(u) + d(t)), the amplifier gain times the saturated command plus the disturbance; a
  torque joint gets a ``motor`` actuator, tau = clip(u) + d(t);
- the payload is a point-mass body at the flange, its mass switched on at pick-up time;
- the mass and inertia errors scale every body joint j moves rigidly.

MuJoCo's dynamics (its own CRB, RNE and integrator) never touch Pinocchio's, so the comparison in
``tests/robots/test_robots_nominal_vs_plant.py`` can fail.
"""

import math

import mujoco
import numpy as np

from emran.robots._validation import check_scalar
from emran.robots.plant import ActuatorDelay
from emran.robots.sensors import SensorModel
from emran.robots.uncertainty import Uncertainty, disturbance_voltage

_INTEGRATORS = {"RK4": mujoco.mjtIntegrator.mjINT_RK4, "Euler": mujoco.mjtIntegrator.mjINT_EULER,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
PAYLOAD_BODY = "emran_payload"


def robot_spec(robot, uncertainty, timestep=0.001, integrator="RK4"):
    """The ``MjSpec`` of the true ``robot`` (payload body massless; the plant switches it)."""
    spec = mujoco.MjSpec.from_string(robot.text)
    spec.compiler.fusestatic = False  # keep the flange a body of its own
    spec.option.timestep = timestep
    spec.option.integrator = _INTEGRATORS[integrator]
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    act = robot.actuation
    inductance = np.array(getattr(act, "armature_inductances", (0.0,) * robot.n_joints))
    inductance = inductance + np.array(uncertainty.armature_inductance)
    for j, name in enumerate(robot.joints):
        joint = spec.joint(name)
        joint.armature = act.armature[j]
        joint.damping[0] = act.viscous_damping[j] * (1.0 + uncertainty.friction_error[j])
        joint.frictionloss = uncertainty.coulomb_friction[j]
        actuator = spec.add_actuator()
        actuator.name = f"drive_{name}"
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.target = name
        if act.kind == "voltage":
            actuator.set_to_dcmotor(
                motorconst=[act.torque_constants[j], act.back_emf_constants[j]],
                resistance=act.armature_resistances[j], inductance=[inductance[j], 0.0])
            actuator.gear[0] = act.gear_ratios[j]
        else:
            actuator.set_to_motor()
    payload = spec.body(robot.flange).add_body()
    payload.name = PAYLOAD_BODY
    payload.explicitinertial = True
    payload.mass = 0.0
    payload.inertia = [0.0, 0.0, 0.0]
    return spec


class RobotPlant:
    """A sampled n-joint arm simulated by MuJoCo: the truth for a :class:`Robot`.

    The same interface as :class:`AnalyticPlant` (``reset``, ``step``, ``state``, ``time``,
    ``dt``, ``payload_on``, ``applied_voltage``): the command is held over each sample, clipped at
    the actuation's limits, the disturbance added, and the sensors read the true state (noise,
    quantisation) of the :class:`Uncertainty`.

    Parameters
    ----------
    robot : Robot
    uncertainty : Uncertainty with ``n_joints = robot.n_joints``, default none.
    dt : float, sample time (s), a whole number of ``timestep``.
    seed : int or None, for the sensor noise.
    timestep : float, MuJoCo's timestep (s); 2 ms by default: RK4's error there is far below the
        sensors' resolution (``tests/robots/test_robots_nominal_vs_plant.py``), the mechanical time
        constants are tens of ms, and MuJoCo integrates a dcmotor's current exactly over a step.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}

    Examples
    --------
    >>> from emran.robots import load
    >>> plant = RobotPlant(load("ur5"), seed=0)
    >>> m = plant.reset(load("ur5").home)
    >>> m = plant.step(np.zeros(6))
    >>> m.q.shape, plant.time
    ((6,), 0.01)
    """

    def __init__(self, robot, uncertainty=None, dt=0.01, seed=None, timestep=0.002,
                 integrator="RK4"):
        n = robot.n_joints
        uncertainty = Uncertainty(n_joints=n) if uncertainty is None else uncertainty
        if not isinstance(uncertainty, Uncertainty) or uncertainty.n_joints != n:
            raise ValueError(f"uncertainty must be an Uncertainty with n_joints={n}")
        if integrator not in _INTEGRATORS:
            raise ValueError(f"integrator must be one of {tuple(_INTEGRATORS)}, got "
                             f"{integrator!r}")
        if uncertainty.has_stribeck:
            raise ValueError("uncertainty: the MuJoCo truth has no Stribeck term (frictionloss is "
                             "Coulomb only); the analytic 2-link plant has it (PAPER-NOTES 28)")
        self.robot = robot
        self.uncertainty = uncertainty
        self.n_joints = n
        self.dt = check_scalar(dt, "dt", positive=True)
        timestep = check_scalar(timestep, "timestep", positive=True)
        substeps = self.dt / timestep
        if abs(substeps - round(substeps)) > 1e-9 * substeps:
            raise ValueError(f"dt must be a whole number of timesteps, got dt={dt}, "
                             f"timestep={timestep}")
        self.substeps = round(substeps)
        self.spec = robot_spec(robot, uncertainty, timestep, integrator)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._scale_bodies()
        self._payload = self.model.body(PAYLOAD_BODY).id
        ids = [self.model.joint(name).id for name in robot.joints]
        self._qpos = np.array([self.model.jnt_qposadr[i] for i in ids])
        self._qvel = np.array([self.model.jnt_dofadr[i] for i in ids])
        self._actuators = np.array([self.model.actuator(f"drive_{name}").id
                                    for name in robot.joints])
        act = robot.actuation
        self.voltage_limit = np.array(act.input_limit)
        if act.kind == "voltage":
            kt, kv = np.array(act.torque_constants), np.array(act.back_emf_constants)
            self._ctrl_scale = np.array(act.amplifier_gains) * np.sqrt(kt / kv)
        else:
            self._ctrl_scale = np.ones(n)
        self._amp, self._omega, self._phase = uncertainty.disturbance_arrays()
        self._disturbed = uncertainty.has_disturbance
        self._sensors = SensorModel(uncertainty, np.random.default_rng(seed))
        self._steps = 0
        self.applied_voltage = np.zeros(n)
        self._delay = ActuatorDelay(uncertainty.actuator_delay, n)
        self._payload_step = (max(0, math.ceil(uncertainty.payload_time / self.dt - 1e-9))
                              if uncertainty.payload_mass > 0.0 else math.inf)

    def _scale_bodies(self):
        """Apply the mass and inertia errors to every body each controlled joint moves."""
        model = self.model
        owner = {model.jnt_bodyid[model.joint(name).id]: j
                 for j, name in enumerate(self.robot.joints)}
        for body in range(1, model.nbody):
            ancestor = body
            while ancestor and ancestor not in owner:
                ancestor = model.body_parentid[ancestor]
            if ancestor:
                j = owner[ancestor]
                model.body_mass[body] *= 1.0 + self.uncertainty.mass_error[j]
                model.body_inertia[body] *= 1.0 + self.uncertainty.inertia_error[j]

    @property
    def time(self):
        """Time of the current sample (s)."""
        return self._steps * self.dt

    @property
    def payload_on(self):
        """Whether the flange carries the payload during the coming sample."""
        return self._steps >= self._payload_step

    @property
    def state(self):
        """The true (q, qd), copies: for metrics only."""
        return self.data.qpos[self._qpos].copy(), self.data.qvel[self._qvel].copy()

    def _read(self):
        return self._sensors.read(self.data.qpos[self._qpos], self.data.qvel[self._qvel])

    def _joint_vector(self, value, name):
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a float array of shape ({self.n_joints},)") from None
        if arr.shape != (self.n_joints,):
            raise ValueError(f"{name} must have shape ({self.n_joints},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite, got {arr}")
        return arr

    def reset(self, q, qd=None):
        """Put the arm at (q, qd) (at rest by default) at time 0; return the reading."""
        q = self._joint_vector(q, "q")
        qd = np.zeros(self.n_joints) if qd is None else self._joint_vector(qd, "qd")
        self._steps = 0
        self.applied_voltage = np.zeros(self.n_joints)
        self._delay.reset()
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qpos] = q
        self.data.qvel[self._qvel] = qd
        self._update_payload()
        if self.model.na and self.robot.kind == "voltage":
            # quasi-static currents (scaled as the voltage is): no start-up transient
            act = self.robot.actuation
            kv = np.array(act.gear_ratios) * np.array(act.back_emf_constants)
            current = -kv * qd / np.array(act.armature_resistances)
            scale = np.sqrt(np.array(act.torque_constants) / np.array(act.back_emf_constants))
            for j, a in enumerate(self._actuators):
                if self.model.actuator_actnum[a]:
                    self.data.act[self.model.actuator_actadr[a]] = current[j] * scale[j]
        mujoco.mj_forward(self.model, self.data)
        return self._read()

    def _update_payload(self):
        self.model.body_mass[self._payload] = (self.uncertainty.payload_mass if self.payload_on
                                               else 0.0)

    def step(self, u):
        """Apply the command ``u`` (n,) for one sample; returns the next :class:`Measurement`."""
        applied = np.clip(self._joint_vector(u, "u"), -self.voltage_limit, self.voltage_limit)
        acted = self._delay.push(applied)  # the command the actuators act on (PAPER-NOTES 28)
        self._update_payload()
        ctrl = self.data.ctrl
        if not self._disturbed:
            ctrl[self._actuators] = acted * self._ctrl_scale
            mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        else:
            h = self.dt / self.substeps
            for i in range(self.substeps):
                d = disturbance_voltage(self._amp, self._omega, self._phase, self.time + i * h)
                ctrl[self._actuators] = (acted + d) * self._ctrl_scale
                mujoco.mj_step(self.model, self.data)
        self.applied_voltage = applied
        self._steps += 1
        return self._read()
