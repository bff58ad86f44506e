"""The paper's experiments on the simulated arm: scenarios, controllers, the runner and the report.

``emran reproduce`` is :func:`reproduce` followed by :func:`write_outputs`.
"""

from emran.experiments.report import terminal_table, write_outputs
from emran.experiments.runner import PAPER, reproduce

__all__ = ["PAPER", "reproduce", "terminal_table", "write_outputs"]
