"""The controller where it runs: the C library (``emran/export/c``), its builds and bindings,
and the ``emran export`` writer of a C header with a trained learner and the controller's
settings."""
