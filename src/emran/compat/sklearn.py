"""EMRAN as a scikit-learn regressor: ``fit``, ``partial_fit``, ``predict`` on arrays."""

import dataclasses
import numbers

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from emran.compat import build_config
from emran.network import EMRAN, EMRANConfig

_CONFIG_FIELDS = tuple(f.name for f in dataclasses.fields(EMRANConfig))


class EMRANRegressor(RegressorMixin, BaseEstimator):
    """EMRAN regression with scikit-learn's estimator interface.

    :meth:`fit` builds a fresh :class:`~emran.network.EMRAN` and feeds it the rows of X in
    their order (``n_passes`` times); :meth:`partial_fit` continues the same online learner
    for one pass over new rows. The learner is sequential: the order of the training rows
    matters, as in any online method.

    Parameters
    ----------
    config : {"paper", "online", "trajectory", "mran", "ran"} or EMRANConfig, default="paper"
        Base settings: a preset of :class:`~emran.network.EMRANConfig`, or a config object.
    error_threshold, rms_threshold, distance_threshold, distance_max, distance_min, \
distance_decay, rms_window, prune_threshold, prune_window, overlap, p0, \
measurement_noise0, process_noise0, adaptive, measurement_noise_window, \
process_noise_window, winner_only, max_neurons, update_rule, learning_rate, pruning, \
measurement_noise_floor, process_noise_floor, width_floor, input_scale, noise_estimator, \
noise_forgetting, drift_gain, drift_smoothing, gate_probability, gate_patience, \
linear_tail, relative_thresholds, scale_window, joint_output_weights, \
process_noise_ratio, tail_per_output, tail_degree : optional
        The :class:`~emran.network.EMRANConfig` field of that name (symbol, equation and range
        are documented there). None, the default, keeps the base's value; to set a field
        to None where the base has a value (``distance_decay``, ``max_neurons``,
        ``input_scale``, ``gate_probability``, ``process_noise_ratio``), pass an
        ``EMRANConfig`` as ``config``.
    n_passes : int, default=1
        Passes of :meth:`fit` over the training rows, >= 1.
    seed : int, optional
        Passed to :class:`~emran.network.EMRAN` (bookkeeping; the learner makes no random
        choice, so fitting is deterministic).

    Attributes
    ----------
    network_ : EMRAN
        The fitted learner.
    n_features_in_ : int
        m, the number of input columns.
    n_outputs_ : int
        n, the number of targets.
    n_neurons_ : int
        L after the last :meth:`fit` or :meth:`partial_fit`.
    feature_names_in_ : ndarray of str
        Column names, when X had string column names.

    Examples
    --------
    >>> import numpy as np
    >>> from emran.compat.sklearn import EMRANRegressor
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-4, 4, size=(2000, 1))
    >>> y = 1.1 * (1 - X[:, 0] + 2 * X[:, 0] ** 2) * np.exp(-X[:, 0] ** 2 / 2)
    >>> model = EMRANRegressor(config="mran", seed=0).fit(X[:1500], y[:1500])
    >>> model.n_neurons_
    21
    >>> model.score(X[1500:], y[1500:]) > 0.999  # R^2 on the 500 held-out rows
    True
    >>> model.predict(X[:3]).shape
    (3,)
    >>> model.partial_fit(X[1500:], y[1500:]).n_neurons_ >= 1
    True
    """

    def __init__(self, config="paper", error_threshold=None, rms_threshold=None,
                 distance_threshold=None, distance_max=None, distance_min=None,
                 distance_decay=None, rms_window=None, prune_threshold=None, prune_window=None,
                 overlap=None, p0=None, measurement_noise0=None, process_noise0=None,
                 adaptive=None, measurement_noise_window=None, process_noise_window=None,
                 winner_only=None, max_neurons=None, update_rule=None, learning_rate=None,
                 pruning=None, measurement_noise_floor=None, process_noise_floor=None,
                 width_floor=None, input_scale=None, noise_estimator=None,
                 noise_forgetting=None, drift_gain=None, drift_smoothing=None,
                 gate_probability=None, gate_patience=None, linear_tail=None,
                 relative_thresholds=None, scale_window=None, joint_output_weights=None,
                 process_noise_ratio=None, tail_per_output=None, tail_degree=None, n_passes=1,
                 seed=None):
        self.config = config
        self.error_threshold = error_threshold
        self.rms_threshold = rms_threshold
        self.distance_threshold = distance_threshold
        self.distance_max = distance_max
        self.distance_min = distance_min
        self.distance_decay = distance_decay
        self.rms_window = rms_window
        self.prune_threshold = prune_threshold
        self.prune_window = prune_window
        self.overlap = overlap
        self.p0 = p0
        self.measurement_noise0 = measurement_noise0
        self.process_noise0 = process_noise0
        self.adaptive = adaptive
        self.measurement_noise_window = measurement_noise_window
        self.process_noise_window = process_noise_window
        self.winner_only = winner_only
        self.max_neurons = max_neurons
        self.update_rule = update_rule
        self.learning_rate = learning_rate
        self.pruning = pruning
        self.measurement_noise_floor = measurement_noise_floor
        self.process_noise_floor = process_noise_floor
        self.width_floor = width_floor
        self.input_scale = input_scale
        self.noise_estimator = noise_estimator
        self.noise_forgetting = noise_forgetting
        self.drift_gain = drift_gain
        self.drift_smoothing = drift_smoothing
        self.gate_probability = gate_probability
        self.gate_patience = gate_patience
        self.linear_tail = linear_tail
        self.relative_thresholds = relative_thresholds
        self.scale_window = scale_window
        self.joint_output_weights = joint_output_weights
        self.process_noise_ratio = process_noise_ratio
        self.tail_per_output = tail_per_output
        self.tail_degree = tail_degree
        self.n_passes = n_passes
        self.seed = seed

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def _config(self):
        """The EMRANConfig the parameters describe (ValueError naming a bad field)."""
        changes = {name: getattr(self, name) for name in _CONFIG_FIELDS
                   if getattr(self, name) is not None}
        return build_config(self.config, changes)

    def _validate(self, X, y, reset):
        X, y = validate_data(self, X, y, reset=reset, multi_output=True, y_numeric=True,
                             dtype=np.float64)
        return X, y.reshape(y.shape[0], -1).astype(np.float64, copy=False)

    def fit(self, X, y):
        """Learn a fresh network from X (N, m) and y (N,) or (N, n), rows in order.

        Returns
        -------
        self
        """
        if (isinstance(self.n_passes, bool) or not isinstance(self.n_passes, numbers.Integral)
                or self.n_passes < 1):
            raise ValueError(f"n_passes must be an integer >= 1, got {self.n_passes!r}")
        return self._fit_new(X, y, int(self.n_passes))

    def partial_fit(self, X, y):
        """Continue learning with one pass over X (N, m) and y; fits a new network if unfitted.

        The network keeps the settings it was created with: parameters changed by
        ``set_params`` take effect at the next :meth:`fit`.

        Returns
        -------
        self
        """
        if not hasattr(self, "network_"):
            return self._fit_new(X, y, 1)
        X, Y = self._validate(X, y, reset=False)
        if Y.shape[1] != self.n_outputs_:
            raise ValueError(f"y must have {self.n_outputs_} output(s) as in the first fit, "
                             f"got {Y.shape[1]}")
        self.network_.partial_fit(X, Y)
        self.n_neurons_ = self.network_.n_neurons
        return self

    def _fit_new(self, X, y, n_passes):
        config = self._config()
        X, Y = self._validate(X, y, reset=True)
        network = EMRAN(X.shape[1], Y.shape[1], config, self.seed)
        for _ in range(n_passes):
            network.partial_fit(X, Y)
        self.network_, self.n_outputs_ = network, Y.shape[1]
        self.n_neurons_ = network.n_neurons
        return self

    def predict(self, X):
        """Predictions for X (N, m): shape (N,) for one output, (N, n) otherwise."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        Y = self.network_.predict(X)
        return Y[:, 0] if self.n_outputs_ == 1 else Y
