"""The fixed parts of the paper's runs on the ERICC-like arm: arm, nominal model, test
reference, the three scenarios and their sectors, and the controllers' settings;
``reproduce`` and the tuning share it."""

from __future__ import annotations

from emran.study import controllers as ctl
from emran.study import registry
from emran.study.closed_loop import DT, run_closed_loop
from emran.study.names import EKF_EMRAN_SMC
from emran.study.paper_arm import PaperArmSetup
from emran.study.scenarios import paper_scenarios
from emran.study.settings import network_config_of, paper_settings
from emran.study.training import TRAINING_PAYLOADS, new_estimator, train_online
from emran.trajectory import paper_reference, training_references

__all__ = ["PAPER_ARM", "PaperSetup"]

PAPER_ARM = "ericc_like"
"""The arm the paper's tables are reproduced on."""


class PaperSetup:
    """The paper's arm, reference, scenarios and sectors (``quick``: shorter training), and the
    controllers' ``settings`` ({name: settings}, :mod:`emran.study.settings`; default the
    paper's)."""

    def __init__(self, plant_kind: str, quick: bool, settings: dict | None = None):
        self.plant_kind = plant_kind
        arm = PaperArmSetup(PAPER_ARM)  # the paper's definitions on the ERICC-like arm
        self.params, self.model = arm.plant_params, arm.model
        self.reference = paper_reference(DT)
        self.scenarios = paper_scenarios(self.params)
        self.bounds = {name: arm.sector(name) for name in self.scenarios}
        self.n_training = 2 if quick else 4
        self.training_duration = 30.0 if quick else 60.0
        self.settings = paper_settings() if settings is None else settings

    def run(self, controller, scenario: str, seed: int, reference=None, payload=None):
        """One seeded run of ``controller`` in ``scenario`` (``payload`` kg replaces its
        payload) along ``reference`` (default the test reference)."""
        uncertainty = self.scenarios[scenario].uncertainty
        if payload is not None:
            uncertainty = uncertainty.replace(payload_mass=payload)
        return run_closed_loop(controller, self.plant_kind, self.params, uncertainty, seed,
                               self.reference if reference is None else reference)

    def train(self, adaptive: bool, seed: int, config=None, references=None,
              payloads=None, residual: bool = False):
        """Online training of a fresh network on the training references
        (:func:`~emran.study.training.train_online` in the sector of the payload scenario).

        ``config`` (default :func:`~emran.study.controllers.network_config`), the
        ``references`` (default ``training_references(seed, ...)``) and the payload protocol
        (default :data:`~emran.study.training.TRAINING_PAYLOADS`) can be replaced:
        :mod:`emran.experiments.tuning` chooses them on training references only. With
        ``residual`` the network learns what the time-delay estimate leaves (``TDE+NN-SMC``).
        Returns the network and its neuron counts.
        """
        estimator = new_estimator(adaptive, seed, config, residual)
        if references is None:
            references = training_references(seed, n=self.n_training, dt=DT,
                                             duration=self.training_duration)
        neurons = train_online(
            estimator, self.model, self.bounds["payload"],
            lambda controller, ref, payload: self.run(controller, "no_payload", seed, ref,
                                                      payload),
            references, TRAINING_PAYLOADS if payloads is None else payloads)
        return ctl.network_in(estimator), neurons

    def train_with(self, name: str, seed: int, settings: dict | None = None, references=None,
                   payloads=None, max_neurons: int | None = None):
        """Online training of a fresh network for controller ``name`` ("NN-SMC",
        "EKF-EMRAN SMC" or "TDE+NN-SMC") with its ``settings`` (default this setup's): the
        network learns within ``name``'s estimate (:func:`~emran.study.controllers.
        estimate_of`) under ``name``'s own surface (:func:`~emran.study.controllers.build`),
        in the sector of the payload scenario. ``references``, ``payloads`` and a cap on the
        neurons as for :meth:`train`. Returns the network and its neuron counts."""
        settings = self.settings[name] if settings is None else settings
        adaptive = name != EKF_EMRAN_SMC
        config = network_config_of(settings, adaptive)
        if max_neurons is not None:
            config = config.replace(max_neurons=max_neurons)
        # the network learns under the estimate it serves (with the time-delay prior, the
        # residual n - n(k-1), PAPER-NOTES 24)
        network = ctl.new_network(adaptive, seed, config)
        estimator = ctl.estimate_of(name, settings, network)
        if references is None:
            references = training_references(seed, n=self.n_training, dt=DT,
                                             duration=self.training_duration)

        def run(_table2_controller, ref, payload):
            controller = registry.get(name).build(self.model, self.bounds["payload"], DT,
                                                  settings, estimator)
            return self.run(controller, "no_payload", seed, ref, payload)

        neurons = train_online(estimator, self.model, self.bounds["payload"], run, references,
                               TRAINING_PAYLOADS if payloads is None else payloads)
        return network, neurons
