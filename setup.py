"""setuptools reads the project from pyproject.toml; this file adds the one C extension,
``emran.network._core``: the C library that ``emran export`` ships (``emran/export/c``), built
at install, which the learner's Python API steps (``emran.network.backends``)."""

import numpy
from setuptools import Extension, setup

C_DIR = "src/emran/export/c"

setup(ext_modules=[Extension(
    "emran.network._core",
    sources=["src/emran/network/_core.c", f"{C_DIR}/emran_net.c"],
    include_dirs=[C_DIR, numpy.get_include()],
    # -ffp-contract=off: no fused multiply-add, emran.h's rule (the same rounding as the tests')
    extra_compile_args=["-O2", "-ffp-contract=off"],
    # a machine without a C compiler still installs: the learner then runs on numba and the
    # sweeps' loop in simulate() (emran.network.backends, emran.network.kernels)
    optional=True)])
