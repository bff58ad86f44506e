"""Whether two builds of the compiled learner step give the same bits (PAPER-NOTES 35).

A change of a sum's order in ``export/c/emran_net.c`` moves the committed results, so a change
meant to be a speed-up alone is checked here first: both extensions are loaded into one
process, each configuration learns the same stream of 3000 samples on each, and the states
after it are compared array by array, exactly. Exit status 1 when a configuration differs.

    python setup.py build_ext --inplace          # the new build, into src/emran
    cp src/emran/_clib*.so /tmp/new.so
    git stash && python setup.py build_ext --inplace && cp src/emran/_clib*.so /tmp/old.so
    git stash pop && python setup.py build_ext --inplace
    PYTHONPATH=src python tools/same_bits.py /tmp/old.so /tmp/new.so
"""

import argparse
import importlib.machinery
import importlib.util
import sys

import numpy as np

import emran
from emran import EMRAN, EMRANConfig, clib

SAMPLES = 3000
CASES = {  # name: (config, inputs, outputs), every branch of the step between them
    "paper 6x2": (EMRANConfig.paper(), 6, 2),
    "paper, gated 6x2": (EMRANConfig.paper(gate_probability=0.99), 6, 2),
    "online 6x2": (EMRANConfig.online(), 6, 2),
    "online 21x7": (EMRANConfig.online(), 21, 7),
    "online, gated 6x3": (EMRANConfig.online(gate_probability=0.99), 6, 3),
    "online, tail per output 21x7": (EMRANConfig.online(tail_per_output=True), 21, 7),
    "online, tail per output, gated 21x7": (
        EMRANConfig.online(tail_per_output=True, gate_probability=0.99), 21, 7),
    "online, tail per output 6x1": (EMRANConfig.online(tail_per_output=True), 6, 1),
    "online, full P 4x3": (EMRANConfig.online(winner_only=False, linear_tail=False), 4, 3),
    "trajectory 6x2": (EMRANConfig.trajectory(), 6, 2),
    "trajectory, windowed 6x3": (EMRANConfig.trajectory(noise_estimator="windowed"), 6, 3),
}


def load(path):
    """The extension at ``path`` as a module of its own (another file, another copy)."""
    loader = importlib.machinery.ExtensionFileLoader("emran._clib", path)
    module = importlib.util.module_from_spec(
        importlib.util.spec_from_file_location("emran._clib", path, loader=loader))
    loader.exec_module(module)
    return module


def final_state(extension, config, m, n, X, Y):
    """The state arrays after ``learn_many(X, Y)`` of a learner stepped by ``extension``."""
    emran._clib = sys.modules["emran._clib"] = extension
    if clib.extension() is not extension:  # the one a new learner's C kernel binds
        raise RuntimeError("emran.clib.extension() is not the build asked for")
    net = EMRAN(m, n, config, seed=1, backend="c")
    net.learn_many(X, Y)
    return net.n_neurons, net.state_arrays()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", help="one build of emran._clib (a .so file)")
    parser.add_argument("new", help="another")
    args = parser.parse_args(argv)
    builds = [load(args.old), load(args.new)]
    rng = np.random.default_rng(0)
    differ = 0
    for name, (config, m, n) in CASES.items():
        X = rng.uniform(-1.0, 1.0, (SAMPLES, m))
        Y = np.sin(2.0 * X[:, :n]) + 0.1 * X[:, ::-1][:, :n] ** 2
        (size, a), (_, b) = (final_state(e, config, m, n, X, Y) for e in builds)
        changed = [k for k in a if not np.array_equal(a[k], b[k])]
        differ += bool(changed)
        print(f"{name:38s} {size:4d} neurons  "
              + ("identical" if not changed else "DIFFER: " + ", ".join(changed)))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
