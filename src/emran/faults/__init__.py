"""Faults and bad data: every controller through sensor, actuator, load and learner faults.

``emran faults [--robot NAME] [--quick] --out DIR`` runs :func:`run_faults` and writes
``faults.json`` and ``faults.html`` (:func:`write_faults`); :mod:`emran.faults.injection` holds
the faults themselves.
"""

from emran.faults.injection import KINDS, Fault, FaultyPlant, LearnerReset
from emran.faults.report import findings, markdown_tables, write_faults
from emran.faults.run import fault_windows, recovery_time, run_faults

__all__ = ["KINDS", "Fault", "FaultyPlant", "LearnerReset", "fault_windows",
           "findings", "markdown_tables", "recovery_time", "run_faults", "write_faults"]
