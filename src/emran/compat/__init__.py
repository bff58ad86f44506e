"""Adapters that make :class:`~emran.network.EMRAN` a citizen of other ecosystems.

- :mod:`emran.compat.river`: ``EMRANRegressor``, a river regressor on dict features
  (extra ``emran[river]``).
- :mod:`emran.compat.sklearn`: ``EMRANRegressor``, a scikit-learn regressor on arrays
  (extra ``emran[sklearn]``).

This package imports neither river nor scikit-learn; each submodule imports only its own
library, so ``import emran.compat`` works without the extras.
"""

from emran.network import EMRANConfig

PRESETS = {"paper": EMRANConfig.paper, "online": EMRANConfig.online,
           "trajectory": EMRANConfig.trajectory, "mran": EMRANConfig.mran, "ran": EMRANConfig.ran}


def build_config(config=None, changes=None):
    """The :class:`~emran.network.EMRANConfig` an adapter's parameters describe.

    Parameters
    ----------
    config : None, {"paper", "online", "trajectory", "mran", "ran"} or EMRANConfig
        The base settings: None is ``"paper"``, a name picks the preset of that name.
    changes : dict, optional
        Field values that replace the base's (validated again by ``EMRANConfig``).

    Returns
    -------
    EMRANConfig

    Examples
    --------
    >>> from emran.compat import build_config
    >>> build_config("mran", {"max_neurons": 30}).max_neurons
    30
    >>> build_config("fast")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: config must be None, an EMRANConfig or one of ('paper', 'online', ...), got 'fast'
    >>> build_config(None, {"colour": 1})
    Traceback (most recent call last):
    ...
    ValueError: unknown EMRANConfig fields ['colour']
    """
    if isinstance(config, EMRANConfig):
        base = config
    elif config is None or (isinstance(config, str) and config in PRESETS):
        base = PRESETS[config or "paper"]()
    else:
        raise ValueError(
            f"config must be None, an EMRANConfig or one of {tuple(PRESETS)}, got {config!r}")
    changes = dict(changes or {})
    unknown = sorted(set(changes) - set(EMRANConfig.__dataclass_fields__))
    if unknown:
        raise ValueError(f"unknown EMRANConfig fields {unknown}")
    return base.replace(**changes) if changes else base
