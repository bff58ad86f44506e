"""EMRANConfig: every setting of the learner, named for what it does."""

import dataclasses
import json
from dataclasses import dataclass

from emran.network import parts as pt
from emran.network.parts import DEFAULT_CAPACITY

__all__ = ["DEFAULT_CAPACITY", "EMRANConfig"]

# the defaults of the settings are the paper's parts' (Table I); each is declared once there
_NET, _WIN, _VB = pt.Network, pt.WindowedNoise, pt.VariationalNoise
_ABS, _REL = pt.AbsoluteThresholds, pt.RelativeThresholds
_PRUNE, _GATE = pt.Pruning, pt.InnovationGate


@dataclass(frozen=True)
class EMRANConfig:
    """Settings of an :class:`~emran.network.EMRAN` learner (paper section II, Table I).

    The defaults are the paper's Table I (:meth:`paper`).

    Parameters
    ----------
    error_threshold : float
        E1 of (4), >= 0: grow only if ||e(k)|| > E1.
    rms_threshold : float
        E2 of (5), >= 0: grow only if the sliding rms error exceeds E2.
    distance_threshold : float
        E3 of (6), > 0, used when ``distance_decay`` is None: grow only if the nearest centre is
        farther than E3 (in the scaled input units, see ``input_scale``).
    distance_max, distance_min : float
        MRAN's decaying E3(k) = max(distance_max * distance_decay^k, distance_min),
        0 < distance_min <= distance_max; used only when ``distance_decay`` is set.
    distance_decay : float or None
        Decay factor in (0, 1] of MRAN's E3 schedule; None keeps E3 constant (the paper).
    rms_window : int
        M of (5), >= 1: number of past errors in the rms window (PAPER-NOTES 7 start-up).
    prune_threshold : float
        delta of (15), in [0, 1]: a neuron is "low" when all its normalised outputs are < delta.
    prune_window : int
        xi, >= 1: a neuron low for xi consecutive observations is removed (PAPER-NOTES 3).
    overlap : float
        gamma of (9), > 0: width of a new neuron = gamma * distance to the nearest centre;
        the first neuron gets gamma * E3 (PAPER-NOTES 7).
    p0 : float
        p0 of (14), > 0: prior variance of a new neuron's parameters and of lambda_0.
    measurement_noise0 : float
        sigma_v^2(0), > 0: initial (or, without ``adaptive``, constant) diagonal of R.
    process_noise0 : float
        sigma_eta^2(0), >= 0: initial (or constant) process noise q of (13), (19).
    adaptive : bool
        Estimate R and q online with the AEKF (20)-(21) (PAPER-NOTES 4, 5); False is the EKF.
    measurement_noise_window : int
        l_v of (21), >= 1: number of one-stage estimates averaged into R. The paper gives no
        value; 50 trades reactivity against statistical significance as the paper describes.
    process_noise_window : int
        l_eta of (20), >= 1: number of one-stage estimates averaged into q (default 50, as l_v).
    winner_only : bool
        EMRAN (16)-(19): update only lambda_0 and the neuron nearest the input, with a
        block-diagonal P (PAPER-NOTES 13). False is MRAN's update of the full w of (10).
    max_neurons : int or None
        Capacity, the cap on the number of neurons (>= 1), :data:`DEFAULT_CAPACITY` = 200 by
        default (PAPER-NOTES 27): at the cap a novel sample is used for an update, so the
        learner keeps adapting the neurons it has. None is no cap but memory: the buffers then
        grow up to the most neurons whose state fits in ``emran.network.emran.MAX_STATE_BYTES``
        (2 GiB), which is the capacity. Either way the state buffers start at 16 neurons (or the
        cap, if lower) and double as the network grows, so a large cap costs nothing unused.
    update_rule : {"ekf", "lms"}
        Parameter update of a non-novel sample: the (A)EKF, or Platt's LMS step (RAN).
    learning_rate : float
        LMS step size, > 0 (only with ``update_rule="lms"``).
    pruning : bool
        Apply the pruning strategy of (15).
    measurement_noise_floor : float
        > 0, lower bound of each one-stage r_hat_i: keeps S = R + H^T P H positive definite.
    process_noise_floor : float
        >= 0, lower bound of each one-stage q_hat_i (the paper uses 0).
    width_floor : float
        > 0, lower bound of every width beta_z, applied at allocation and after each update.
    input_scale : tuple of float or None
        Per-input positive divisors applied to chi before anything else (PAPER-NOTES 14: the
        input pattern (33) mixes units); None uses raw units. Centres and widths live in the
        scaled space.
    noise_estimator : {"windowed", "vb"}
        With ``adaptive``: "windowed" is the paper's AEKF (20)-(21); "vb" estimates R by the
        variational-Bayes adaptive filter (Sarkka and Nummenmaa 2009) and the process noise q
        from a whiteness test on the innovations (docs/adaptive-filter.md, PAPER-NOTES 16).
    noise_forgetting : float
        rho in (0, 1] of the "vb" estimator: the inverse-gamma statistics of R decay by rho per
        step, an effective window of about 1 / (1 - rho) samples.
    drift_gain : float
        eta >= 0 of the "vb" estimator: log q moves by eta times the innovations' lag-one
        correlation each step (0 keeps q at ``process_noise0``).
    drift_smoothing : float
        lambda in (0, 1]: smoothing factor of the running innovation moments of the test.
    gate_probability : float or None
        Innovation gate: a sample whose normalised innovation e^T S^-1 e exceeds the chi-square
        quantile of this probability (n degrees of freedom) is neither learned nor used to grow
        (it is counted in ``LearnStep.gated``); None (the paper) gates nothing.
    gate_patience : int
        >= 1: after this many consecutive gated samples the next one is learned anyway, so a
        genuine jump in the target is followed instead of being rejected for ever.
    linear_tail : bool
        y = lambda_0 + A chi + sum of units, A (n, m) on the scaled inputs learned by the
        same filter with lambda_0 (one covariance block for both in winner mode); a departure
        from (1), off in the paper (PAPER-NOTES 19).
    relative_thresholds : bool
        Read E1 and E2 as multiples of sigma = sqrt(sum_i r_i), the noise level the filter
        holds (so ||e|| > E1 sigma is an error the noise does not explain), and E3 (constant
        or scheduled) as a multiple of the inputs' running spread s = sqrt(sum_j var_j); no
        neuron grows before s > 0 (PAPER-NOTES 20). False is the paper's absolute numbers.
    joint_output_weights : bool
        Winner mode only: one covariance block over the output weights of every neuron and
        the linear part ([lambda_0, A, lambda_1, ..., lambda_L]), updated jointly each step,
        while the winner's centre and width keep their own block; a departure from (16)-(19)
        and PAPER-NOTES 13, off in the paper (PAPER-NOTES 22).
    tail_per_output : bool
        Winner mode with the linear tail only: the linear part's covariance is one block per
        output, over [lambda_0i, A_i] (n blocks of m + 1), instead of one block over the
        whole [lambda_0, A]; 6-7 outputs then cost about 3x one output, not 15-23x. Exact
        while no unit is updated (output i's linear part enters y_i alone and R is
        diagonal, so the filter keeps P block-diagonal); a step on a unit drops the cross
        terms between outputs that the winner's shared centre and width bring, as
        PAPER-NOTES 13 drops those between units. A departure, off in every preset
        (PAPER-NOTES 31).
    tail_degree : int
        1 or 2, with the linear tail: the degree of the tail's inputs f(chi). 1 is chi (A of
        shape (n, m)); 2 adds the products chi_j chi_k, j <= k (A of shape (n, m + m (m + 1)
        / 2)), a quadratic map learned by the same filter, still linear in A: the
        Coriolis products of the joint velocities, the inertia's products of positions and
        accelerations are such terms of a robot's inverse dynamics. A departure
        (PAPER-NOTES 38).
    process_noise_ratio : float or None
        kappa^2 > 0 of the "vb" estimator: q is kept <= kappa^2 times the mean of the R it
        holds (and <= p0), so the filter's steady gain on a random walk, about
        sqrt(q / r), stays below kappa; None (the default) keeps p0 alone as the ceiling
        (PAPER-NOTES 23).
    scale_window : int
        >= 2, samples of the running input statistics of ``relative_thresholds``: their plain
        mean and variance up to this many samples, then exponentially weighted with weight
        1 / ``scale_window``.

    Examples
    --------
    >>> cfg = EMRANConfig.paper()
    >>> cfg.distance_threshold, cfg.rms_window, cfg.winner_only
    (0.3, 48, True)
    >>> cfg.replace(max_neurons=20).max_neurons
    20
    >>> EMRANConfig(overlap=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: overlap must be > 0, got -1.0
    """

    error_threshold: float = _ABS.error
    rms_threshold: float = _ABS.rms
    distance_threshold: float = _ABS.distance
    distance_max: float = _ABS.distance
    distance_min: float = _ABS.distance
    distance_decay: float | None = None
    rms_window: int = _ABS.rms_window
    prune_threshold: float = _PRUNE.threshold
    prune_window: int = _PRUNE.window
    overlap: float = _NET.overlap
    p0: float = _NET.p0
    measurement_noise0: float = _WIN.measurement_noise0
    process_noise0: float = _WIN.process_noise0
    adaptive: bool = True
    measurement_noise_window: int = _WIN.measurement_window
    process_noise_window: int = _WIN.process_window
    winner_only: bool = True
    max_neurons: int | None = _NET.max_neurons
    update_rule: str = "ekf"
    learning_rate: float = pt.LMSUpdate.learning_rate
    pruning: bool = True
    measurement_noise_floor: float = _WIN.measurement_floor
    process_noise_floor: float = _WIN.process_floor
    width_floor: float = _NET.width_floor
    input_scale: tuple[float, ...] | None = None
    noise_estimator: str = "windowed"
    noise_forgetting: float = _VB.forgetting
    drift_gain: float = _VB.drift_gain
    drift_smoothing: float = _VB.drift_smoothing
    gate_probability: float | None = None
    gate_patience: int = _GATE.patience
    linear_tail: bool = False
    relative_thresholds: bool = False
    scale_window: int = _REL.scale_window
    joint_output_weights: bool = False
    process_noise_ratio: float | None = _VB.ratio
    tail_per_output: bool = False
    tail_degree: int = 1

    def __post_init__(self):
        # each setting against its one declared constraint (parts.SETTINGS), then the rules
        # that join settings of different parts
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, pt.check(f.name, getattr(self, f.name)))
        if self.distance_decay is not None and self.distance_min > self.distance_max:
            raise ValueError(
                f"distance_min must be <= distance_max, got {self.distance_min!r} > "
                f"{self.distance_max!r}")
        if self.adaptive and self.update_rule != "ekf":
            raise ValueError("adaptive must be False when update_rule is 'lms' (no filter)")
        if self.joint_output_weights and not (self.winner_only and self.update_rule == "ekf"):
            raise ValueError("joint_output_weights needs winner_only=True and update_rule='ekf' "
                             "(it is a covariance block of the winner strategy's filter)")
        if self.tail_per_output and not (self.linear_tail and self.winner_only
                                         and self.update_rule == "ekf"
                                         and not self.joint_output_weights):
            raise ValueError("tail_per_output needs linear_tail=True, winner_only=True, "
                             "update_rule='ekf' and joint_output_weights=False (it splits the "
                             "winner strategy's covariance block of the linear tail)")
        if self.tail_degree != 1 and not self.linear_tail:
            raise ValueError(f"tail_degree={self.tail_degree!r} needs linear_tail=True (it is "
                             "the degree of the tail's inputs)")

    @classmethod
    def compose(cls, **parts):
        """The configuration of a learner made of ``parts`` (:mod:`emran.network.parts`), by
        slot: ``network``, ``noise``, ``update``, ``thresholds``, ``prune``, ``gate``,
        ``tail``. A slot left out holds the paper's part (no gate and no tail); None switches
        an optional part (``prune``, ``gate``, ``tail``) off.

        >>> from emran.network.parts import FixedNoise, FullUpdate, DistanceSchedule
        >>> from emran.network.parts import AbsoluteThresholds
        >>> EMRANConfig.compose() == EMRANConfig.paper()
        True
        >>> mran = EMRANConfig.compose(noise=FixedNoise(), update=FullUpdate(),
        ...     thresholds=AbsoluteThresholds(distance=DistanceSchedule(1.0, 0.1, 0.999)))
        >>> mran == EMRANConfig.mran()
        True
        """
        return cls(**pt.settings_of(parts))

    @property
    def parts(self) -> dict:
        """The parts this configuration is composed of, by slot (None for an optional part
        that is off); ``EMRANConfig.compose(**cfg.parts)`` gives every setting a part uses
        back."""
        return pt.parts_of(self)

    @property
    def network(self) -> pt.Network:
        """The network's own settings (:class:`~emran.network.parts.Network`)."""
        return self.parts["network"]

    @property
    def noise(self):
        """The noise model: FixedNoise, WindowedNoise or VariationalNoise."""
        return self.parts["noise"]

    @property
    def update(self):
        """The parameter update: WinnerUpdate, JointOutputUpdate, FullUpdate or LMSUpdate."""
        return self.parts["update"]

    @property
    def thresholds(self):
        """The growth criteria: AbsoluteThresholds or RelativeThresholds."""
        return self.parts["thresholds"]

    @property
    def prune(self):
        """The pruning rule of (15), or None."""
        return self.parts["prune"]

    @property
    def gate(self):
        """The innovation gate, or None."""
        return self.parts["gate"]

    @property
    def tail(self):
        """The linear tail, or None."""
        return self.parts["tail"]

    @classmethod
    def paper(cls, **changes):
        """Table I of the paper: AEKF-EMRAN, winner strategy, constant E3 = 0.3, and a capacity
        of :data:`DEFAULT_CAPACITY` = 200 neurons, which the paper does not set (PAPER-NOTES 27:
        ten times what the reproduction's network holds, so Table I's runs never reach it).

        >>> EMRANConfig.paper().max_neurons
        200
        """
        return cls(**changes)

    @classmethod
    def online(cls, **changes):
        """The recommended preset for regression streams: winner EMRAN with the "vb" noise
        estimator (docs/adaptive-filter.md), the linear tail and thresholds relative to the
        data (docs/online-preset.md, PAPER-NOTES 19, 20), at most 25 neurons (its capacity,
        issue 9's size target; PAPER-NOTES 27).

        The rule, for data of any scale: a sample grows a neuron when its error exceeds the
        noise level the filter holds, ||e|| > 1.0 sigma with sigma = sqrt(sum_i r_i) (E1), the
        sliding rms of (5) exceeds 0.6 sigma (E2), and the nearest centre is farther than
        0.35 s (E3), s the inputs' running spread (rms distance to their running mean over
        ``scale_window`` = 1000 samples); the new width is 0.5 times that distance. A neuron
        is pruned after 500 consecutive low observations (xi; the paper's 100 prunes and regrows
        units of 25 that tile a stationary input space: a unit hit by 1/25 of the samples
        misses 100 in a row often, 500 almost never). R starts at 1e-2 and q at 1e-4 and both
        adapt; p0 = 0.02 is the prior variance of new parameters, and q stays below p0 and
        below 1e-3 times the R held (``process_noise_ratio``: a gain of at most about 0.03 on
        a drift, PAPER-NOTES 23; the value chosen by ``tools/choose_online_preset.py``). The
        gate and the joint output-weight filter stay off. p0 and the starting R are the only
        absolute numbers left: they assume targets of roughly unit scale (as after a min-max
        or standard scaling), which is where the first samples' gain comes from.

        >>> cfg = EMRANConfig.online()
        >>> cfg.noise_estimator, cfg.max_neurons, cfg.linear_tail, cfg.relative_thresholds
        ('vb', 25, True, True)
        >>> cfg.process_noise_ratio, cfg.joint_output_weights
        (0.001, False)

        Inputs in [-0.1, 0.1]: E3 follows their spread, where an absolute E3 = 0.4 (the
        earlier preset's) sees every sample as near the first neuron and grows no other:

        >>> import numpy as np
        >>> from emran import EMRAN
        >>> rng = np.random.default_rng(0)
        >>> X = rng.uniform(-0.1, 0.1, (1000, 2))
        >>> Y = np.sin(20 * X[:, :1]) + 5 * X[:, 1:]
        >>> absolute = EMRANConfig.online(relative_thresholds=False, error_threshold=0.02,
        ...                               rms_threshold=0.012, distance_threshold=0.4)
        >>> tuple(EMRAN(2, 1, c).partial_fit(X, Y).n_neurons > 5 for c in (cfg, absolute))
        (True, False)
        """
        base = cls.compose(
            network=pt.Network(overlap=0.5, p0=0.02, max_neurons=25),
            noise=pt.VariationalNoise(measurement_noise0=1e-2, process_noise0=1e-4,
                                      ratio=1e-3),
            thresholds=pt.RelativeThresholds(error=1.0, rms=0.6, distance=0.35),
            prune=pt.Pruning(window=500), tail=pt.LinearTail())
        return base.replace(**changes)

    @classmethod
    def trajectory(cls, **changes):
        """The preset for streams whose inputs follow a trajectory, such as a robot's joint
        states -> torques: a global map learned in one pass, whatever order the regions come
        in (PAPER-NOTES 32). :meth:`online` with a fixed EKF (R = 0.1 and q = 1e-14 held: no
        noise estimator, no drift model), the output weights and the tail in one block
        (``joint_output_weights``, PAPER-NOTES 22), at most 50 neurons, growth at half the
        error (E1 = 0.5 sigma, E2 = 0.3 sigma) and a wider distance (E3 = 0.5 s): a
        trajectory stays long where the fit is good enough for ``online()``'s E1 and leaves
        40 % of the units ungrown (PAPER-NOTES 33); and a quadratic tail (``tail_degree=2``,
        PAPER-NOTES 38): a robot's torques hold products of its joint states (the Coriolis
        terms, the inertia near a posture), which a few local units in 18-21 inputs cannot
        cover. Its price is the tail's block: m + m (m + 1) / 2 inputs (252 for 21), whose
        covariance each step updates whole, some 1-2 ms a sample for seven joints.

        Why: along a trajectory consecutive innovations are correlated because the inputs
        move slowly, not because the function drifts. The "vb" drift model reads that as
        drift and its q makes the filter follow the current stretch; and even with q held,
        an R estimated online follows the local misfit, so that a one-pass fit weights each
        stretch by the R of its time: on a nonlinear target that is a different, worse fit
        than the uniform one. With R and q held, the linear part alone is recursive least
        squares, the batch ridge solution in any order. The price: nothing is forgotten, so
        a real change of the function is followed as a least-squares fit follows it, as the
        new data's share grows. The settings were chosen by
        ``tools/choose_trajectory_preset.py`` on training streams only (Pinocchio streams of
        the Puma 560 and the Panda, seed 1; the benchmark uses seed 0 and the SARCOS file).

        >>> cfg = EMRANConfig.trajectory()
        >>> cfg.adaptive, cfg.joint_output_weights, cfg.measurement_noise0, cfg.max_neurons
        (False, True, 0.1, 50)
        >>> cfg.error_threshold, cfg.rms_threshold, cfg.distance_threshold, cfg.tail_degree
        (0.5, 0.3, 0.5, 2)
        """
        base = dict(adaptive=False, process_noise0=1e-14, measurement_noise0=0.1,
                    joint_output_weights=True, max_neurons=50, error_threshold=0.5,
                    rms_threshold=0.3, distance_threshold=0.5, tail_degree=2)
        # composed from its parts, so that the settings no part reads (the "vb" estimator's,
        # with the noise held) hold their defaults, as a learner file read back has them
        return cls.compose(**cls.online(**{**base, **changes}).parts)

    @classmethod
    def mran(cls, **changes):
        """MRAN: full EKF update of every parameter, decaying E3 from 1.0 to 0.1 (decay 0.999).

        The thresholds other than E3 are Table I's, and so is the capacity,
        :data:`DEFAULT_CAPACITY` = 200 neurons (PAPER-NOTES 27; above MRAN's 87.6 on Abalone in
        the GAP-RBF paper). The full covariance makes it costly: with m inputs and n outputs the
        state at the cap is about 16 (200 (m + n + 1))^2 bytes (52 MB for m = 6, n = 2), and a
        learner whose cap does not fit in 2 GiB is refused at construction (lower
        ``max_neurons``).

        >>> EMRANConfig.mran().max_neurons
        200
        """
        base = cls.compose(noise=pt.FixedNoise(), update=pt.FullUpdate(),
                           thresholds=pt.AbsoluteThresholds(
                               distance=pt.DistanceSchedule(start=1.0, end=0.1, decay=0.999)))
        return base.replace(**changes)

    @classmethod
    def ran(cls, **changes):
        """Platt's RAN (1991): novelty by error (4) and distance (6) only, LMS, no pruning.

        E2 = 0 disables the rms criterion; E1 = 0.02, E3 decays from 0.7 to 0.07
        (decay 0.999), overlap kappa = 0.87 and the LMS step alpha = 0.02 follow Platt's
        choices. LMS adapts weights and centres, never widths. Platt's RAN has no cap; this one
        holds at most :data:`DEFAULT_CAPACITY` = 200 neurons (PAPER-NOTES 27): on pure noise
        E3's decay lets it grow without end, a neuron every few samples.

        >>> EMRANConfig.ran().max_neurons
        200
        """
        base = cls.compose(
            network=pt.Network(overlap=0.87), noise=pt.FixedNoise(),
            update=pt.LMSUpdate(learning_rate=0.02), prune=None,
            thresholds=pt.AbsoluteThresholds(
                error=0.02, rms=0.0,
                distance=pt.DistanceSchedule(start=0.7, end=0.07, decay=0.999)))
        return base.replace(**changes)

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_json(self):
        """The configuration as a JSON string (used by ``EMRAN.save``)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text):
        """Inverse of :meth:`to_json`; unknown or invalid fields raise ValueError."""
        data = json.loads(text)
        if not isinstance(data, dict):
            raise ValueError("config JSON must be an object")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"config JSON has unknown fields {sorted(unknown)}")
        if data.get("input_scale") is not None:
            data["input_scale"] = tuple(data["input_scale"])
        return cls(**data)
