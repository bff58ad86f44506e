"""An exported controller folder (``emran export``) built as a shared library and set up by its
own ``emran_model_init``, for the tests that run the deployed C beside the Python."""

import ctypes as ct

from emran.export import binding, build


def attach(out, tmp_path, config):
    """``(lib, network, controller)`` of the folder ``out``: the library built with a wrapper
    exposing ``emran_model_init``, and the learner (None without one; ``config`` its
    EMRANConfig) and the controller that the header's init set up."""
    wrapper = tmp_path / "wrapper.c"
    wrapper.write_text('#include "emran_model.h"\n'
                       "int wrapped_init(emran_net *net, emran_smc *ctrl)\n"
                       "{ return emran_model_init(net, ctrl, 0); }\n")
    lib = binding.CLibrary(build.compile_shared(tmp_path / "so", [wrapper], [out]))
    net_s, ctrl_s = binding.Net(), binding.SMC()
    code = lib.lib.wrapped_init(ct.byref(net_s), ct.byref(ctrl_s))
    if code:
        raise AssertionError(f"emran_model_init: {lib.error(code)}")
    network = binding.CNetwork.attach(lib, net_s, config) if config is not None else None
    return lib, network, binding.CController.attach(lib, ctrl_s, network)
