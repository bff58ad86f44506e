"""setuptools reads the project from pyproject.toml; this file adds the one C extension,
``emran._clib``: the C library that ``emran export`` ships (``emran/export/c``), built at
install, whose learner step and sliding mode law the Python API runs (``emran.clib``)."""

import numpy
from setuptools import Extension, setup

C_DIR = "src/emran/export/c"

setup(ext_modules=[Extension(
    "emran._clib",
    sources=["src/emran/_clib.c", f"{C_DIR}/emran_net.c", f"{C_DIR}/emran_smc.c"],
    include_dirs=[C_DIR, numpy.get_include()],
    # -ffp-contract=off: no fused multiply-add, emran.h's rule (the same rounding as the tests')
    extra_compile_args=["-O2", "-ffp-contract=off"],
    # a machine without a C compiler still installs: the learner and the law then run on their
    # numpy references and the sweeps' loop in simulate() (emran.clib)
    optional=True)])
