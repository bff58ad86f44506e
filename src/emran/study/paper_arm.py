"""The paper's definitions on a 2-link arm (``ericc_like``, ``siciliano``): what the run core,
the sweeps and the conditions study run such an arm with.

The arm's :class:`~emran.robots.ArmParameters` (the analytic plant, or its MuJoCo twin), its
:class:`~emran.robots.NominalModel`, the paper's three scenarios
(:func:`~emran.study.scenarios.paper_scenarios`) and sectors
(:func:`~emran.study.scenarios.sector_bounds`), the paper's test reference and the training
references of :func:`~emran.trajectory.training_references`, and the controllers of the
reproduction (:func:`paper_controller`) with the settings a sweep spec gives them. It answers
the same questions as the n-joint robots' :class:`~emran.study.robot_setup.RobotSetup`
(:mod:`emran.study.setups` chooses between them), so the run core asks a setup and never which
kind of robot it has.
"""

from __future__ import annotations

import copy

import numpy as np

from emran.robots import TWO_LINK_ARMS, NominalModel, load
from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT, PLANT_KINDS, run_closed_loop
from emran.study.names import PID_RETUNED, VARIANT_OF
from emran.study.scenarios import paper_scenarios, sector_bounds
from emran.study.settings import paper_settings
from emran.study.training import TRAINING_PAYLOADS, trained_estimator
from emran.trajectory import WORKSPACE, paper_reference, training_references

__all__ = ["PaperArmSetup", "paper_controller"]


class PaperArmSetup:
    """The paper's definitions on the 2-link arm ``name`` (a key of ``TWO_LINK_ARMS``)."""

    PLANTS = PLANT_KINDS
    """The plants a run may simulate: the analytic model or its MuJoCo twin."""
    DEFAULT_PLANT = "analytic"
    PER_JOINT_SURFACE = True
    """The law's surface is Table II's, joint by joint (the tuners' lambda_2, lambda_3, ...)."""
    FIXED_GAINS = ()
    """The controllers whose gains come from the setup, not from a spec: none here."""
    LIBRARIES = ()
    """The optional libraries its models need: none (the analytic model is numpy)."""

    def __init__(self, name: str):
        if name not in TWO_LINK_ARMS:
            raise ValueError(f"name: expected one of {sorted(TWO_LINK_ARMS)}, got {name!r}")
        self.robot = load(name)
        self.plant_params = TWO_LINK_ARMS[name]()
        """What the plants are built from (:func:`~emran.study.closed_loop.make_plant`)."""
        self.model = NominalModel(self.plant_params)
        self.scenarios = {scenario: sc.uncertainty
                          for scenario, sc in paper_scenarios(self.plant_params).items()}
        self.voltage_limit = np.full(self.robot.n_joints, float(self.plant_params.voltage_limit))
        """U_M per joint, in volts."""
        self.input_limit = self.voltage_limit / self.plant_params.amplifier_gain
        """The limit of the amplifier's command, per joint."""
        self.workspace = WORKSPACE
        self._sectors = {}

    @property
    def n_joints(self) -> int:
        return self.robot.n_joints

    def sector_for(self, uncertainty, dt=DT):
        """The sector of (32) for ``uncertainty`` at the sampling time ``dt`` (computed once
        per pair)."""
        key = (uncertainty, dt)
        if key not in self._sectors:
            self._sectors[key] = sector_bounds(self.model, uncertainty, dt)
        return self._sectors[key]

    def sector(self, scenario):
        """The sector the controllers designed for ``scenario`` use."""
        return self.sector_for(self.scenarios[scenario])

    def test_reference(self, duration, dt=DT):
        """The paper's test reference, ``duration`` s."""
        return paper_reference(dt, duration=duration)

    def training_reference(self, seed, duration, dt=DT):
        """One training reference of seed ``seed``."""
        return training_references(seed, n=1, dt=dt, duration=duration)[0]

    def online_network(self, seed, residual, runs, duration, plant):
        """The AEKF-EMRAN the reproduction trains online (:func:`~emran.study.training.
        train_online`): the NN-SMC drives the no-payload arm on ``plant`` along ``runs``
        training references of ``duration`` s with the protocol's payloads, in the sector of
        the heaviest; ``residual``: it learns what the time-delay estimate leaves. Returns the
        estimator (runs = 0: an empty one, a cold start)."""
        base = self.scenarios["no_payload"]
        # the sector of the heaviest training payload: with TRAINING_PAYLOADS = (0,) the
        # no-payload one, where the reproduction's PaperSetup.train drives the same runs in the
        # payload scenario's sector; the committed sweeps' networks were trained this way, so
        # the two stay apart until those sweeps run again
        bounds = self.sector_for(base.replace(payload_mass=max(TRAINING_PAYLOADS)))
        return trained_estimator(
            self.model, bounds, lambda controller, ref, payload: run_closed_loop(
                controller, plant, self.plant_params, base.replace(payload_mass=payload), seed,
                ref), seed, residual, runs, duration)

    def settings(self, name):
        """The settings (the schema of :mod:`emran.study.settings`) controller ``name`` runs
        with here: the paper's (Tables II and IV), none for a kind the paper has not (a sweep
        gives them)."""
        return paper_settings().get(registry.get(name).name, {})

    def spec_controller(self, kind, scenario, values, network=None, seed=0):
        """A fresh controller of registered ``kind`` designed for ``scenario``, with a sweep's
        ``values`` (:meth:`~emran.study.registry.ControllerKind.swept`) and a copy of
        ``network`` (the trained estimate of a kind with a network; ``seed`` unused)."""
        settings = kind.swept(self.settings(kind.name), values)
        return kind.build(self.model, self.sector(scenario), DT, settings,
                          copy.deepcopy(network))


def paper_controller(name: str, model, bounds, voltage_limit, estimator=None,
                     pid_scale: float | None = None):
    """A fresh controller ``name`` with the paper's settings (:func:`~emran.study.settings.
    paper_settings`), as ``reproduce`` and the benchmarks run it, built by its registered kind
    in sector ``bounds`` with input limit ``voltage_limit``: a kind with a network takes
    ``estimator``, the others none; a run variant (:data:`~emran.study.names.VARIANT_OF`) is
    its kind (``"PID (retuned)"``: Table IV's gains times ``pid_scale``).

    >>> from emran.study.setups import setup_for
    >>> arm = setup_for("ericc_like")
    >>> pid = paper_controller("PID (retuned)", arm.model, arm.sector("payload"),
    ...                        arm.voltage_limit, pid_scale=2.0)
    >>> pid.kp.tolist() == [100.0, 60.0]  # Table IV's Kp times 2
    True
    """
    kind = registry.get(VARIANT_OF.get(name, name))
    if (estimator is None) != (kind.network is None):
        raise ValueError(f"estimator: {name!r} needs " + ("none" if kind.network is None
                                                          else "one"))
    settings = paper_settings()[kind.name]
    if name == PID_RETUNED:
        if pid_scale is None:
            raise ValueError("pid_scale: required for 'PID (retuned)'")
        settings = ctl.scaled_gains(settings, {"scale": pid_scale})
    return kind.build(model, bounds, DT, settings, estimator, voltage_limit=voltage_limit)
