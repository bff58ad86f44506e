"""The C library of ``emran/export/c`` (the one ``emran export`` ships to a robot) as the
Python API runs it: the extension ``emran._clib``, compiled at install by ``setup.py``.

It holds the two computations written once for every caller: the learner's step
(``emran_net.c``, stepped by :mod:`emran.network.backends` and :mod:`emran.network.kernels`)
and the sliding mode law (``emran_smc.c``, called by :mod:`emran.control.law`). An install
that could not build it (no C compiler: the build is optional) runs the numpy references.
"""

__all__ = ["extension"]


def extension():
    """The compiled extension, or None when this emran was installed without it (no C
    compiler) or runs from a source tree that was never built."""
    try:
        from emran import _clib
    except ImportError:
        return None
    return _clib
