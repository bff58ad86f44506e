"""The fixed parts of the paper's runs on any n-joint Robot: nominal model, truth plant, test
reference, the three scenarios and their sectors, the controllers, the online training.

Built from the robot by rules stated once, here, before any result was seen:

- **nominal model** and **truth**: the robot's implementation
  (:mod:`emran.robots.implementation`: the analytic model and plant for a robot that has them,
  the 2-link arms; else :class:`~emran.robots.PinocchioModel` and :class:`~emran.robots.
  RobotPlant`, MuJoCo), the truth changed by each scenario's :class:`~emran.robots.Uncertainty`;
- **reference**: :func:`~emran.trajectory.joint_space_reference` (the paper's bounds, 35 deg/s and
  10 deg/s^2, inside the joint limits around home); training references are random moves in the
  same box (:func:`~emran.trajectory.training_references`);
- **scenarios** (:func:`robot_scenarios`): the base truth takes the sensors and the relative
  parameter errors of :meth:`Uncertainty.realistic` joint by joint, the published Coulomb
  friction where the robot has one (else 3 % of the holding torque at home), and for DC motors an
  armature time constant of 1 ms; ``payload`` adds the arm's rated payload at the flange
  (:data:`RATED_PAYLOADS`); ``disturbance`` adds two sines of 10 % and 5 % of each joint's input
  limit (0.1 and 0.5 Hz), as the paper's voltage disturbance;
- **sector**: :meth:`PinocchioModel.bounds` of each scenario over the reference box, with the
  speed and acceleration margins of :mod:`emran.study.scenarios`;
- **controllers** (:data:`CONTROLLERS`): the sliding mode law with Table II's alpha, Lambda = 0.92
  and Theta = 0.33 on every joint (Table II's mean), and estimators none (SMC), TDE, the AEKF-EMRAN
  of 3n inputs and n outputs trained online (NN-SMC) or cold, and TDE + EMRAN; the PID, computed
  torque and boundary-layer SMC get the same closed-loop acceleration gains per rad of error as
  Table IV's PID has on the ERICC arm (gain x g_min of Table II), divided by this arm's g_jj at
  home (:func:`acceleration_gains`); the boundary-layer SMC's K is the sector's uncertainty
  bound and its layer phi = K T (linear gain 1 / T inside the layer). The networks use
  :func:`~emran.study.controllers.network_config` (tuned on the 2-link arm; not retuned per arm)
  and serve the shipped NN-SMC's estimate (:func:`~emran.study.controllers.shipped_estimate`:
  its prior and its guard, PAPER-NOTES 24, 25), as on the 2-link arm; each learns under the
  estimate it serves.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from emran.network import EMRAN
from emran.robots import Uncertainty, load
from emran.robots.implementation import nominal_model, truth_plant
from emran.sim import simulate
from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT
from emran.study.controllers import network_config, shipped_estimate
from emran.study.names import (
    BOUNDARY_LAYER_SMC,
    COMPUTED_TORQUE,
    NN_SMC,
    NN_SMC_COLD,
    PID,
    SMC,
    TDE_NN_SMC,
    TDE_SMC,
    VARIANT_OF,
)
from emran.study.scenarios import ACCELERATION_MARGIN, SCENARIOS, SPEED_MARGIN
from emran.study.training import training_payloads
from emran.trajectory import (
    PAPER_MAX_ACCELERATION,
    PAPER_MAX_VELOCITY,
    joint_space_reference,
    reference_workspace,
    training_references,
)

__all__ = ["CONTROLLERS", "RATED_PAYLOADS", "SCENARIOS", "RobotSetup", "acceleration_gains",
           "payload_for", "robot_scenarios"]

CONTROLLERS = (NN_SMC, SMC, PID, TDE_SMC, TDE_NN_SMC, NN_SMC_COLD,
               COMPUTED_TORQUE, BOUNDARY_LAYER_SMC)

NETWORK_KEYS = {NN_SMC: "AEKF", TDE_NN_SMC: "TDE+AEKF"}
"""The key of each networked controller's trained network in :meth:`RobotSetup.controller`'s
``networks``."""

RATED_PAYLOADS = {"ericc_like": 2.0, "siciliano": 2.0, "puma560": 2.5, "panda": 3.0, "ur5": 5.0}
"""kg at the flange: the paper's 2 kg for the 2-link arms; the makers' rated payloads of the
Puma 560 (Unimation, 2.5 kg), Panda (Franka Emika, 3 kg) and UR5 (Universal Robots, 5 kg). Another
robot gets 10 % of its moving mass (:func:`payload_for`)."""

SMC_LAMBDA, SMC_ALPHA, SMC_THETA = 0.92, 0.95, 0.33
"""Table II's Lambda (0.92, 0.91) and alpha; Theta the mean of Table II's (0.1624, 0.5019)
(PAPER-NOTES 17)."""
PAPER_G_MIN = 10.3
"""Table II's g_min, (rad/s^2)/V: Table IV's gains times it are accelerations per rad of error."""
TABLE4 = {"kp": 40.0, "ki": 12.5, "kd": 1.4015}
"""The means of Table IV's gains over joints 2 and 3 (V/rad, V/(rad s), V s/rad)."""


def payload_for(robot, model):
    """The payload of the ``payload`` scenario (kg): :data:`RATED_PAYLOADS`, else 10 % of the
    moving mass."""
    if robot.name in RATED_PAYLOADS:
        return RATED_PAYLOADS[robot.name]
    return 0.1 * float(sum(model.model.inertias[j].mass for j in range(1, model.model.njoints)))


def robot_scenarios(robot, model):
    """The three scenarios' :class:`Uncertainty` (see the module docstring)."""
    n = robot.n_joints
    ref = Uncertainty.realistic()

    def tiled(values):
        return tuple(np.resize(np.asarray(values), n))

    act = robot.actuation
    coulomb = np.array(act.joint_coulomb_friction)
    if not coulomb.any():
        coulomb = 0.03 * np.abs(model.gravity(np.array(robot.home)))
    inductance = (1e-3 * np.array(act.armature_resistances) if robot.kind == "voltage"
                  else np.zeros(n))
    base = Uncertainty(
        n_joints=n, mass_error=tiled(ref.mass_error), inertia_error=tiled(ref.inertia_error),
        friction_error=tiled(ref.friction_error), coulomb_friction=tuple(coulomb),
        armature_inductance=tuple(inductance), position_noise=ref.position_noise[0],
        velocity_noise=ref.velocity_noise[0], position_resolution=ref.position_resolution[0],
        velocity_resolution=ref.velocity_resolution[0])
    limit = np.array(act.input_limit)
    joints = np.arange(n)
    disturbance = base.replace(
        disturbance_amplitude=np.stack((0.10 * limit, 0.05 * limit)),
        disturbance_frequency=(0.1, 0.5),
        disturbance_phase=np.stack((joints * math.pi / 3, np.where(joints % 2, 0.0,
                                                                   math.pi / 2))))
    return {"no_payload": base,
            "payload": base.replace(payload_mass=payload_for(robot, model)),
            "disturbance": disturbance}


def acceleration_gains(model, home):
    """Per-joint (kp, ki, kd) in command units: Table IV's mean gains times Table II's g_min,
    divided by this arm's g_jj(home), so that each joint sees the same acceleration per rad of
    error as the paper's PID gives the ERICC arm."""
    g_diag = np.diag(model.g(np.asarray(home, dtype=float)))
    return {name: value * PAPER_G_MIN / g_diag for name, value in TABLE4.items()}


class RobotSetup:
    """The fixed parts of one reproduction on ``robot``: model, reference, scenarios, sectors.

    Parameters
    ----------
    robot : Robot or str (a built-in name)
    quick : bool, a 20 s reference and one short training reference instead of 60 s and four.
    """

    PLANTS = ("mujoco",)
    """The plants a run may simulate: the robot's MuJoCo truth (or its analytic twin, for a
    robot that has one, chosen by :mod:`emran.robots.implementation`)."""
    DEFAULT_PLANT = "mujoco"
    PER_JOINT_SURFACE = False
    """The law's surface is one lambda and theta on every joint (:data:`SMC_LAMBDA`, ...)."""
    FIXED_GAINS = (PID, BOUNDARY_LAYER_SMC)
    """The controllers whose gains come from the robot (:meth:`settings`), not from a spec."""
    LIBRARIES = ("pinocchio",)
    """The optional libraries its models need (the ``robots`` extra)."""

    def __init__(self, robot, quick=False):
        self.robot = load(robot) if isinstance(robot, str) else robot
        self.quick = quick
        self.model = nominal_model(self.robot)
        self.n = self.robot.n_joints
        duration = 20.0 if quick else 60.0
        self.reference = self.test_reference(duration)
        self.workspace = reference_workspace(self.robot.home, self.robot.q_limits)
        self.scenarios = robot_scenarios(self.robot, self.model)
        self.bounds = {name: self.bounds_for(unc) for name, unc in self.scenarios.items()}
        self.limit = np.array(self.robot.actuation.input_limit)
        self.gains = acceleration_gains(self.model, self.robot.home)
        self.n_training = 1 if quick else 4
        self.training_duration = 20.0 if quick else 60.0

    @property
    def plant_params(self):
        """What the plants are built from: the robot."""
        return self.robot

    @property
    def n_joints(self) -> int:
        return self.n

    @property
    def voltage_limit(self):
        """The input limit per joint, in command units."""
        return np.array(self.limit, dtype=float)

    @property
    def input_limit(self):
        return self.voltage_limit

    def sector(self, scenario):
        """The sector the controllers designed for ``scenario`` use."""
        return self.bounds[scenario]

    def sector_for(self, uncertainty, dt=DT):
        """:meth:`bounds_for` (the name the run core asks every setup by)."""
        return self.bounds_for(uncertainty, dt)

    def test_reference(self, duration, dt=DT):
        """The test reference of the module docstring, ``duration`` s."""
        return joint_space_reference(self.robot.home, self.robot.q_limits, dt, duration)

    def training_reference(self, seed, duration, dt=DT):
        """One training reference of seed ``seed`` in the reference box."""
        return training_references(seed, n=1, dt=dt, duration=duration,
                                   workspace=self.workspace)[0]

    def online_network(self, seed, residual, runs, duration, plant):
        """:meth:`train` (``plant``, always the MuJoCo truth here, unread)."""
        return self.train(seed, residual, runs=runs, duration=duration)

    def spec_controller(self, kind, scenario, values, network=None, seed=0):
        """:meth:`controller` for a spec: registered ``kind`` with a sweep's ``values``
        (:meth:`~emran.study.registry.ControllerKind.swept`; none for the kinds whose gains
        are the robot's) and a copy of ``network``."""
        settings = kind.swept(self.settings(kind.name), values)
        return self._build(kind, scenario, settings,
                           None if network is None else copy.deepcopy(network))

    def bounds_for(self, uncertainty, dt=DT):
        """The sector bounds of ``uncertainty`` over the reference box at the sampling time
        ``dt``, with the speed and acceleration margins of :mod:`emran.study.scenarios`."""
        qd_max = np.full(self.n, SPEED_MARGIN * PAPER_MAX_VELOCITY)
        qdd_max = np.full(self.n, ACCELERATION_MARGIN * PAPER_MAX_ACCELERATION)
        return self.model.bounds(self.workspace[:, 0], self.workspace[:, 1], qd_max,
                                 uncertainty, dt=dt, qdd_max=qdd_max)

    def run(self, controller, scenario, seed, reference=None, payload=None):
        """One closed-loop run on the truth of ``scenario``; a SimulationResult."""
        uncertainty = self.scenarios[scenario]
        if payload is not None:
            uncertainty = uncertainty.replace(payload_mass=payload)
        plant = truth_plant(self.robot, uncertainty, dt=DT, seed=seed)
        return simulate(plant, controller, self.reference if reference is None else reference)

    def settings(self, name):
        """The settings (the schema of :mod:`emran.study.settings`) controller ``name`` runs
        with on this robot, by the rules of the module docstring."""
        kind = registry.get(name).name
        kp, ki, kd = self.gains["kp"], self.gains["ki"], self.gains["kd"]
        if kind == PID:
            return {"kp": kp, "ki": ki, "kd": kd}
        # the computed torque and the boundary layer: Kp / Kd of the same gains per rad
        g_home = np.diag(self.model.g(np.array(self.robot.home)))
        if kind == COMPUTED_TORQUE:
            return {"kp": kp * g_home, "kd": kd * g_home}
        if kind == BOUNDARY_LAYER_SMC:
            # K / phi = 1 / T, the largest linear gain inside the layer that a loop sampled
            # every T keeps stable (a larger one chatters or diverges)
            return {"lambda_c": kp / kd, "layer_gain": 1.0 / DT}
        return {"sliding": {"lambda_": [SMC_LAMBDA] * self.n, "alpha": SMC_ALPHA,
                            "theta": [SMC_THETA] * self.n}}

    def sliding_mode(self, scenario, estimator=None):
        """The sliding mode law of this robot's settings with ``estimator``."""
        return ctl.sliding_mode_of(self.model, self.bounds[scenario], DT, self.settings(SMC),
                                   estimator, voltage_limit=self.limit)

    def new_network(self, seed):
        return EMRAN(3 * self.n, self.n, config=network_config(True), seed=seed)

    def controller(self, name, scenario, networks=None, seed=0):
        """A fresh controller ``name`` of :data:`CONTROLLERS`, built by its registered kind
        (:mod:`emran.study.registry`) with this robot's settings; ``networks`` maps "AEKF" and
        "TDE+AEKF" to trained networks (copied, so every run starts from the same state)."""
        if name not in CONTROLLERS:
            raise ValueError(f"name must be one of {CONTROLLERS}, got {name!r}")
        kind = registry.get(VARIANT_OF.get(name, name))
        network = None
        if kind.network is not None:
            network = (self.new_network(seed) if name == NN_SMC_COLD
                       else copy.deepcopy((networks or {})[NETWORK_KEYS[kind.name]]))
        return self._build(kind, scenario, self.settings(kind.name), network)

    def _build(self, kind, scenario, settings, network):
        """``kind`` for ``scenario`` with ``settings``; ``network`` served as the shipped
        estimate (its prior and guard; under the time-delay prior for the TDE+NN-SMC)."""
        estimator = None if network is None else shipped_estimate(
            network, residual=ctl.learns_residual(kind.name))
        return kind.build(self.model, self.bounds[scenario], DT, settings, estimator,
                          voltage_limit=self.limit)

    def train(self, seed, residual=False, runs=None, duration=None):
        """A fresh AEKF-EMRAN learning online under the NN-SMC (payload scenario's sector) along
        ``runs`` training references of ``duration`` s (default this setup's), with payloads of
        half, all and none of the rated payload (the last without, as the test starts);
        the network learns within the estimate it serves (:func:`~emran.study.controllers.
        shipped_estimate`, ``residual`` for the TDE+NN-SMC's). Returns the network (runs = 0:
        the empty network, a cold start)."""
        net = self.new_network(seed)
        estimator = shipped_estimate(net, residual=residual)
        payload = self.scenarios["payload"].payload_mass
        protocol = (0.5 * payload, payload, 0.0)
        runs = self.n_training if runs is None else runs
        if runs == 0:
            return net
        references = training_references(
            seed, n=runs, dt=DT, duration=self.training_duration if duration is None
            else duration, workspace=self.workspace)
        for ref, load_kg in zip(references, training_payloads(len(references), protocol),
                                strict=True):
            self.run(self.sliding_mode("payload", estimator), "no_payload", seed, ref, load_kg)
        return net
