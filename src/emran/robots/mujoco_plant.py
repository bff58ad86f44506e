"""The same arm in MuJoCo: a generated MJCF model with ``dcmotor`` actuators, an independent path.

What maps to what (truth parameters, i.e. after the :class:`Uncertainty`'s errors):

- links: bodies with explicit ``<inertial>`` (mass m_l at l along the link, inertia I_l about the
  axis normal to the plane), hinges about -y so that q is counter-clockwise from the horizontal in
  the x-z plane, gravity along -z; the elbow motor is a welded body on link 2 at the elbow (mass
  m_m, rotor inertia I_m2: b11's I_m2 + m_m a1^2); the payload a welded point mass at the tip, whose
  ``body_mass`` is switched at pick-up time.
- motors: joint ``armature`` k_r^2 I_m, joint ``damping`` k_r^2 F_m, joint ``frictionloss`` the
  Coulomb friction, and a ``dcmotor`` actuator (gear k_r, resistance R_a, motor constant K,
  inductance L_a when nonzero). MuJoCo's dcmotor has one motor constant for torque and back-EMF
  (K_t = K_e, as in SI units); for k_t != k_v it uses K = sqrt(k_t k_v) and the plant scales the
  voltage by sqrt(k_t / k_v), which gives the same torque and back-EMF, also with inductance.
- not expressible: the elbow rotor's gyroscopic coupling k_r I_m in b12 (joint armature is
  diagonal), so :class:`ArmParameters` leaves it out by default in both plants and this plant
  refuses ``rotor_coupling=True``.

MuJoCo's frictionloss is a soft constraint (true stiction), the analytic plant smooths Coulomb
friction with tanh; with inductance, MuJoCo integrates the current exactly over its timestep and
uses it at once (``actearly``). Both differences vanish in the cross-check's "no extras" setting.
Checked with mujoco 4.0.1.
"""

import math

import mujoco
import numpy as np

from emran.robots._validation import N_JOINTS, check_scalar
from emran.robots.plant import SampledPlant

_INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
# geoms for the eye only: no contacts, no mass (inertias are explicit)
_VISUAL = 'contype="0" conaffinity="0"'


def arm_mjcf(params, uncertainty, timestep=0.001, integrator="RK4", payload_on=None):
    """The MJCF text (str) of the true arm: ``params`` changed by ``uncertainty``.

    ``payload_on`` sets the payload body's mass (default: carried from t = 0).

    >>> from emran.robots import ArmParameters, Uncertainty
    >>> xml = arm_mjcf(ArmParameters.siciliano(), Uncertainty())
    >>> model = mujoco.MjModel.from_xml_string(xml)
    >>> model.nu, model.nq
    (2, 2)
    """
    truth = uncertainty.truth_parameters(params)
    if payload_on is None:
        payload_on = uncertainty.payload_time == 0.0
    payload = uncertainty.payload_mass if payload_on else 0.0
    a1, a2 = truth.lengths
    l1, l2 = truth.com_distances
    m1, m2 = truth.link_masses
    i1, i2 = truth.link_inertias
    im = truth.rotor_inertias
    kr = truth.gear_ratios
    joints = []
    actuators = []
    for j, name in enumerate(("q2", "q3")):
        joints.append(
            f'axis="0 -1 0" armature="{kr[j] ** 2 * im[j]!r}" '
            f'damping="{kr[j] ** 2 * truth.motor_friction[j]!r}" '
            f'frictionloss="{uncertainty.coulomb_friction[j]!r}"'
        )
        const = math.sqrt(truth.torque_constants[j] * truth.back_emf_constants[j])
        inductance = uncertainty.armature_inductance[j]
        extra = f' inductance="{inductance!r}"' if inductance > 0.0 else ""
        actuators.append(
            f'<dcmotor name="motor_{name}" joint="{name}" gear="{kr[j]!r}" '
            f'motorconst="{const!r}" resistance="{truth.armature_resistances[j]!r}"{extra}/>'
        )
    return f"""<mujoco model="two_link_vertical_arm">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{timestep!r}" integrator="{integrator}" gravity="0 0 {-truth.gravity!r}"/>
  <worldbody>
    <body name="link2">
      <joint name="q2" type="hinge" {joints[0]}/>
      <inertial pos="{l1!r} 0 0" mass="{m1!r}" diaginertia="{i1!r} {i1!r} {i1!r}"/>
      <geom type="capsule" fromto="0 0 0 {a1!r} 0 0" size="{0.05 * a1!r}" {_VISUAL}/>
      <body name="elbow_motor" pos="{a1!r} 0 0">
        <inertial pos="0 0 0" mass="{truth.elbow_motor_mass!r}"
                  diaginertia="{im[1]!r} {im[1]!r} {im[1]!r}"/>
      </body>
      <body name="link3" pos="{a1!r} 0 0">
        <joint name="q3" type="hinge" {joints[1]}/>
        <inertial pos="{l2!r} 0 0" mass="{m2!r}" diaginertia="{i2!r} {i2!r} {i2!r}"/>
        <geom type="capsule" fromto="0 0 0 {a2!r} 0 0" size="{0.04 * a2!r}" {_VISUAL}/>
        <body name="payload" pos="{a2!r} 0 0">
          <inertial pos="0 0 0" mass="{payload!r}" diaginertia="0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    {actuators[0]}
    {actuators[1]}
  </actuator>
</mujoco>
"""


class MujocoPlant(SampledPlant):
    """The true arm simulated by MuJoCo from :func:`arm_mjcf`.

    Same interface and sensors as :class:`AnalyticPlant`; the voltage (saturated command plus
    disturbance, see :class:`SampledPlant`) is written to the dcmotor controls at every MuJoCo
    timestep of the sample.

    Parameters
    ----------
    params, uncertainty, dt, seed : as for :class:`AnalyticPlant`.
    timestep : float, MuJoCo's timestep (s); dt must be a whole number of them.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}

    Examples
    --------
    >>> from emran.robots import ArmParameters
    >>> plant = MujocoPlant(ArmParameters.ericc_like(), seed=0)
    >>> m = plant.reset([0.0, 0.0])
    >>> m = plant.step([1.0, 0.5])
    >>> m.qd.shape, plant.time
    ((2,), 0.01)
    """

    def __init__(
        self, params, uncertainty=None, dt=0.01, seed=None, timestep=0.001, integrator="RK4"
    ):
        super().__init__(params, uncertainty, dt, seed)
        if self.uncertainty.has_stribeck:
            raise ValueError("uncertainty: the MuJoCo twin has no Stribeck term (frictionloss is "
                             "Coulomb only); AnalyticPlant has it (PAPER-NOTES 28)")
        if params.rotor_coupling:
            raise ValueError(
                "params.rotor_coupling must be False for MujocoPlant: joint armature cannot "
                "express the rotor coupling k_r I_m in b12"
            )
        timestep = check_scalar(timestep, "timestep", positive=True)
        substeps = self.dt / timestep
        if abs(substeps - round(substeps)) > 1e-9 * substeps:
            raise ValueError(
                f"dt must be a whole number of timesteps, got dt={dt}, timestep={timestep}"
            )
        if integrator not in _INTEGRATORS:
            raise ValueError(f"integrator must be one of {_INTEGRATORS}, got {integrator!r}")
        self.substeps = round(substeps)
        self.mjcf = arm_mjcf(params, self.uncertainty, timestep, integrator, payload_on=False)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self._payload_body = self.model.body("payload").id
        truth = self.truth_params
        # the amplifier's gain, then the dcmotor's voltage scaling (module docs)
        self._voltage_scale = truth.amplifier_gain * np.sqrt(
            np.array(truth.torque_constants) / np.array(truth.back_emf_constants)
        )
        self._disturbed = self.uncertainty.has_disturbance

    def _set_state(self, q, qd):
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        self.data.qvel[:] = qd
        self._update_payload()
        if self.model.na:
            # quasi-static currents, as in AnalyticPlant: no start-up transient
            truth = self.truth_params
            kv = np.array(truth.gear_ratios) * np.array(truth.back_emf_constants)
            current = -kv * qd / np.array(truth.armature_resistances)
            self.data.act[:] = current * np.sqrt(
                np.array(truth.torque_constants) / np.array(truth.back_emf_constants)
            )
        mujoco.mj_forward(self.model, self.data)

    def _true_state(self):
        return self.data.qpos[:N_JOINTS], self.data.qvel[:N_JOINTS]

    def _update_payload(self):
        self.model.body_mass[self._payload_body] = (
            self.uncertainty.payload_mass if self.payload_on else 0.0
        )

    def _advance(self, applied):
        self._update_payload()
        if not self._disturbed:
            self.data.ctrl[:] = applied * self._voltage_scale
            mujoco.mj_step(self.model, self.data, nstep=self.substeps)
            return
        t0 = self.time
        h = self.dt / self.substeps
        for i in range(self.substeps):
            d = self.uncertainty.disturbance(t0 + i * h)
            self.data.ctrl[:] = (applied + d) * self._voltage_scale
            mujoco.mj_step(self.model, self.data)
