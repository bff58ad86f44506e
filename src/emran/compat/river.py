"""EMRAN as a river regressor: ``learn_one``/``predict_one`` on dicts of features."""

import numpy as np
from river import base

from emran.compat import build_config
from emran.network import EMRAN


class EMRANRegressor(base.Regressor):
    """Online EMRAN regression of one target on dict features (river's interface).

    The network of :class:`~emran.network.EMRAN` has a fixed number of inputs m, so the
    feature set is fixed by the first :meth:`learn_one`: its keys, sorted by ``str`` (the
    order of a dict's keys then has no effect). Afterwards a missing feature counts as 0.0,
    river's convention for sparse dicts, and a feature never seen in that first sample is
    ignored. The network's inputs are used as they come: put a scaler in front
    (``preprocessing.StandardScaler() | EMRANRegressor()``), since the distance threshold E3
    and the widths live in input units (PAPER-NOTES 14).

    Parameters
    ----------
    config : None, {"paper", "online", "trajectory", "mran", "ran"} or EMRANConfig
        Base settings; None is ``EMRANConfig.paper()`` (Table I).
    seed : int, optional
        Passed to :class:`~emran.network.EMRAN` (bookkeeping; the learner makes no random
        choice).
    **config_changes
        :class:`~emran.network.EMRANConfig` fields that replace the base's, e.g.
        ``max_neurons=20``. Invalid values raise ``ValueError`` here.

    Attributes
    ----------
    network : EMRAN or None
        The learner, created by the first :meth:`learn_one`.
    features : tuple or None
        The feature names, in the order of the network's inputs.

    Examples
    --------
    One pass over a stream of Platt's Hermite function (the RAN/MRAN benchmark), scored
    progressively (each prediction made before the sample is learned):

    >>> import numpy as np
    >>> from river import evaluate, metrics, stream
    >>> from emran.compat.river import EMRANRegressor
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-4, 4, size=(2000, 1))
    >>> y = 1.1 * (1 - X[:, 0] + 2 * X[:, 0] ** 2) * np.exp(-X[:, 0] ** 2 / 2)
    >>> model = EMRANRegressor(max_neurons=20, seed=0)
    >>> evaluate.progressive_val_score(stream.iter_array(X, y, feature_names=["u"]), model,
    ...                                metrics.MAE())
    MAE: 0.025
    >>> model.n_neurons, model.features
    (20, ('u',))
    >>> round(model.predict_one({"u": 0.5}), 2)  # f(0.5) = 1.1 exp(-1/8) = 0.97
    0.97
    """

    def __init__(self, config=None, seed=None, **config_changes):
        self.config = config
        self.seed = seed
        self.config_changes = config_changes
        self._config = build_config(config, config_changes)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise ValueError(f"seed must be None or an integer, got {seed!r}")
        self.network = None
        self.features = None

    @property
    def n_neurons(self):
        """L, the number of hidden neurons (0 before the first :meth:`learn_one`)."""
        return 0 if self.network is None else self.network.n_neurons

    def _vector(self, x):
        # a list, not a float array: EMRAN's own check then names x for a non-numeric value
        return [x.get(name, 0.0) for name in self.features]

    def learn_one(self, x, y):
        """Learn one observation: ``x`` a dict of real numbers, ``y`` a real number.

        A bad ``x`` or ``y`` (NaN, inf, non-numeric, an empty first ``x``) raises
        ``ValueError`` and leaves the model unchanged.
        """
        if self.network is not None:
            self.network.learn_one(self._vector(x), [y])
            return
        if not x:
            raise ValueError("x must have at least one feature on the first learn_one")
        features = tuple(sorted(x, key=str))
        network = EMRAN(len(features), 1, self._config, self.seed)
        network.learn_one([x[name] for name in features], [y])
        self.network, self.features = network, features

    def predict_one(self, x):
        """The prediction for ``x``; 0.0 (an empty network's output) before any learning."""
        if self.network is None:
            return 0.0
        return float(self.network.predict_one(self._vector(x))[0])
