"""The learner's numba kernels also run as plain Python (``NUMBA_DISABLE_JIT=1``, as
tools/mutate_kernels.py runs them): every kernel, the intrinsic view included, has a Python
form, and it computes what the compiled one does."""

import json
import os
import subprocess
import sys

import numpy as np

SCRIPT = """
import json, numpy as np
from emran.network import EMRAN, EMRANConfig
rng = np.random.default_rng(3)
X = rng.uniform(-1.0, 1.0, (120, 2))
Y = np.stack([np.sin(2 * X[:, 0]) + 0.5 * X[:, 1], np.cos(X[:, 1])], axis=1)
out = {}
for name, cfg in (("paper", EMRANConfig.paper()), ("online", EMRANConfig.online())):
    net = EMRAN(2, 2, cfg, seed=0)
    steps = [net.learn_one(x, y).prediction.tolist() for x, y in zip(X, Y)]
    out[name] = {"steps": steps, "neurons": net.n_neurons,
                 "after": net.predict_one(np.array([0.2, -0.3])).tolist()}
print(json.dumps(out))
"""


def _run(disable_jit):
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1" if disable_jit else "0"}
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


def test_the_kernels_as_python_learn_what_the_compiled_ones_learn():
    python, compiled = _run(True), _run(False)
    for name in ("paper", "online"):
        assert python[name]["neurons"] == compiled[name]["neurons"] > 0
        np.testing.assert_allclose(python[name]["steps"], compiled[name]["steps"],
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(python[name]["after"], compiled[name]["after"],
                                   rtol=1e-9, atol=1e-12)
