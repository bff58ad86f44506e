"""Instrumented soak: what the NN-SMC's network does sample by sample (PAPER-NOTES 21).

    PYTHONPATH=src python tools/soak_probe.py --samples 280000 [--settings FILE]
        [--set KEY=JSON ...] [--out F.npz]

Runs :func:`emran.bench.soak.soak` (coarse sector) with the experiments' network (or the NN-SMC's
of a settings file of ``emran tune``, e.g. an earlier shipped one from git), changed by each
``--set`` (an :class:`~emran.network.EMRANConfig` field and a JSON value, e.g.
``--set noise_estimator='"vb"'``), under the settings' prior mean of the estimate (PAPER-NOTES
24, and its bound, 25; ``--prior`` replaces the prior), wrapped so that every ``learn_one``
is recorded: the measured
n(k-1), the estimate of it before learning, the growth, pruning and gate events, the
filter's q and largest R, the bias and the largest |weight|. Prints the soak's tenths and the
window around the largest estimate error (where an excursion starts); ``--out`` keeps the log.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from emran.bench.soak import soak
from emran.study.controllers import PRIORS, estimate_of, new_network
from emran.study.settings import load, network_config_of, shipped

COLUMNS = ("n2", "n3", "n_hat2", "n_hat3", "grew", "pruned", "gated", "neurons", "q", "r_max",
           "bias_max", "weight_max")


class RecordingNetwork:
    """An EMRAN's ``estimate`` (the network itself, or wrapped by
    :func:`~emran.study.controllers.with_prior`) that records each learning step
    (:data:`COLUMNS`) and otherwise behaves as it."""

    def __init__(self, net, estimate):
        self.net = net
        self.estimate = estimate
        self.rows: list[tuple] = []

    @property
    def n_neurons(self) -> int:
        return self.net.n_neurons

    def predict_one(self, x):
        return self.estimate.predict_one(x)

    def learn_one(self, x, y):
        before = self.estimate.predict_one(x)  # n_hat of the pair, whatever the prior
        step = self.estimate.learn_one(x, y)
        weights = self.net.weights
        self.rows.append((*y, *before, step.grew, step.pruned, step.gated,
                          step.n_neurons, self.net.process_noise,
                          float(np.max(self.net.measurement_noise)),
                          float(np.max(np.abs(self.net.bias))),
                          float(np.max(np.abs(weights))) if weights.size else 0.0))
        return step


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=280_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--settings", default=None, help="a settings file (default: shipped)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=JSON")
    parser.add_argument("--prior", choices=PRIORS, default=None,
                        help="the estimate's prior mean (default: the settings')")
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    changes = {key: json.loads(value) for key, value in (s.split("=", 1) for s in args.set)}
    document = shipped() if args.settings is None else load(args.settings)
    settings = document["controllers"]["NN-SMC"]["settings"]
    if args.prior is not None:
        settings = {**settings, "prior": args.prior}
    network = new_network(seed=args.seed, config=network_config_of(
        settings, adaptive=True).replace(**changes))
    net = RecordingNetwork(network, estimate_of("NN-SMC", settings, network))
    out = soak(args.samples, seed=args.seed, coarse_bounds=True, network=net)
    log = np.array(net.rows)
    print("max |e| per tenth [deg]:", np.round(out["max_error_deg"], 2).tolist())
    print("max neurons per tenth:", out["max_neurons"], "checks:",
          {k: out[k] for k in ("error_bounded", "neurons_bounded")})
    print(f"grown {int(log[:, 4].sum())}, pruned {int(log[:, 5].sum())}, "
          f"gated {int(log[:, 6].sum())}; median q {np.median(log[:, 8]):.3g}, median max R "
          f"{np.median(log[:, 9]):.3g}; largest |bias| {log[:, 10].max():.3g}, "
          f"largest |weight| {log[:, 11].max():.3g}")
    error = np.abs(log[:, 0:2] - log[:, 2:4]).max(axis=1)
    k = int(np.argmax(error))
    print(f"largest |n - n_hat| at learning step {k}; the steps before and after:")
    print("step " + " ".join(f"{c:>9s}" for c in COLUMNS))
    for i in range(max(0, k - 10), min(len(log), k + 5)):
        print(f"{i:>7d} " + " ".join(f"{v:9.3g}" for v in log[i]))
    if args.out:
        np.savez(args.out, log=log, columns=np.array(COLUMNS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
