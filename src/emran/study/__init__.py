"""The run core: what every client that runs the arm shares (``reproduce``, the tuning,
``bench`` and ``sweep``).

- :mod:`~emran.study.closed_loop`: the sampling time, the plant, one seeded run;
- :mod:`~emran.study.scenarios`: the paper's scenarios and the sector of each;
- :mod:`~emran.study.controllers`: the controllers compared, built the same way everywhere;
- :mod:`~emran.study.training`: the online training protocol of the network;
- :mod:`~emran.study.paper_setup`: the paper's arm, reference, scenarios and sectors together.
"""
