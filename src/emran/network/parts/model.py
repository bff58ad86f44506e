"""The model's own settings (the ``network`` slot), the linear tail (``tail``) and the
innovation gate (``gate``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from emran.network.parts.settings import DEFAULT_CAPACITY, Part


@dataclass(frozen=True)
class InnovationGate(Part):
    """Neither learn from nor grow on a sample whose e^T S^-1 e exceeds the chi-square
    quantile of ``probability``; after ``patience`` consecutive gated samples the next one
    is learned anyway."""

    probability: float = 0.999
    patience: int = 5
    slot: ClassVar[str] = "gate"
    kind: ClassVar[str] = "innovation"
    SETTING: ClassVar[dict[str, str]] = {"probability": "gate_probability",
                                         "patience": "gate_patience"}

    def __post_init__(self):
        super().__post_init__()
        if self.probability is None:
            raise ValueError("InnovationGate: probability must be a number in (0, 1), got None")

    def bound(self, n_outputs):
        """The bound on e^T S^-1 e: the chi-square quantile of ``probability`` with n degrees
        of freedom."""
        from scipy.stats import chi2  # a second of import, for the gated learners alone

        return float(chi2.ppf(self.probability, n_outputs))

    def rejects(self, statistic, bound, run):
        """Whether the reference step gates a sample of normalised innovation ``statistic``
        after ``run`` consecutive gated ones (``bound`` is :meth:`bound`)."""
        return statistic > bound and run < self.patience


@dataclass(frozen=True)
class LinearTail(Part):
    """y = lambda_0 + A f(chi) + the units, A learned with lambda_0 (PAPER-NOTES 19): linear in
    its parameters, on the tail's inputs f(chi) = chi (``degree`` 1), or chi and the products
    chi_j chi_k, j <= k (``degree`` 2, PAPER-NOTES 38); with ``per_output`` its covariance is
    one block per output (PAPER-NOTES 31)."""

    per_output: bool = False
    degree: int = 1
    slot: ClassVar[str] = "tail"
    kind: ClassVar[str] = "linear"
    SETTING: ClassVar[dict[str, str]] = {"per_output": "tail_per_output",
                                         "degree": "tail_degree"}
    MODE: ClassVar[dict[str, object]] = {"linear_tail": True}
    STATE: ClassVar[tuple[str, ...]] = ("tail",)


@dataclass(frozen=True)
class Network(Part):
    """What is not a part's: gamma of (9) (``overlap``), p0 of (14), the capacity, the width
    floor and the input scales (PAPER-NOTES 14, 27)."""

    overlap: float = 0.4
    p0: float = 0.2
    max_neurons: int | None = DEFAULT_CAPACITY
    width_floor: float = 1e-6
    input_scale: tuple[float, ...] | None = None
    slot: ClassVar[str] = "network"
    kind: ClassVar[str] = "rbf"
    SETTING: ClassVar[dict[str, str]] = {name: name for name in (
        "overlap", "p0", "max_neurons", "width_floor", "input_scale")}
    STATE: ClassVar[tuple[str, ...]] = ("counters", "bias", "weights", "centers", "widths")
