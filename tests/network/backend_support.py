"""The network tests' helper: which backends implement a config."""

import pytest

from emran.network.backends import c_supports


def implemented(backend, config):
    """Skip a test case that runs ``config`` on the C backend when the C library does not
    implement it (the fields formats 3-5 added; ``emran.network.backends.c_supports``)."""
    if backend == "c" and not c_supports(config):
        pytest.skip("the C library implements the format-2 configs only")
