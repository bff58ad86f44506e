"""Monte Carlo sweeps of the run core on Dask: ``emran sweep SPEC.toml --out DIR``.

- :mod:`~emran.sweep.spec`: the TOML spec (robots, controllers, scenarios, distributions of the
  uncertainty, draws), checked before anything runs, expanded into run specs;
- :mod:`~emran.sweep.engine`: the runs on an embedded ``LocalCluster`` or any Dask cluster;
- :mod:`~emran.sweep.store`: the resumable Parquet results, one file per finished chunk;
- :mod:`~emran.sweep.report`: the HTML report beside the data (``emran sweep-report DIR``).

Needs the ``sweep`` extra (dask[distributed], pyarrow, pandas).
"""

from emran.sweep.spec import SweepSpec, load_spec

__all__ = ["SweepSpec", "load_spec"]
