"""The exported C library, compiled once per module that asks for it (skipped without a C
compiler)."""

import pytest

from emran.export import binding, build


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    try:
        build.find_compiler()
    except RuntimeError as err:
        pytest.skip(str(err))
    return binding.CLibrary(build.compile_shared(tmp_path_factory.mktemp("clib")))
