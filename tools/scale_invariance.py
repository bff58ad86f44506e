"""The figures of PAPER-NOTES 29: EMRANConfig.online() on the bench's problems with inputs and
targets times 1e-3, 1 and 1e3, alone and behind emran.Standardized (normalised test MSE,
neurons). Run: python tools/scale_invariance.py"""

import numpy as np

from emran import EMRAN, EMRANConfig, Standardized
from emran.bench.datasets import abalone, hermite_problem, system_identification_problem

FACTORS = (1e-3, 1.0, 1e3)


def normalised_mse(net, X, Y) -> float:
    return float(np.mean((net.predict_many(X) - Y) ** 2) / np.mean((Y - Y.mean(0)) ** 2))


def main() -> None:
    print("| problem | learner | " + " | ".join(f"x {c:g}" for c in FACTORS) + " |")
    print("|---|---|" + "---|" * len(FACTORS))
    for make in (hermite_problem, system_identification_problem, abalone):
        try:
            p = make()
        except FileNotFoundError as exc:  # the real Abalone table is not in the repository
            print(f"| Abalone | (not run: {exc.filename} not found; set EMRAN_ABALONE) | |")
            continue
        Y, Y_test = p.Y.reshape(len(p.Y), -1), p.Y_test.reshape(len(p.Y_test), -1)
        for label, wrap in (("online()", lambda net: net),
                            ("Standardized(online())", Standardized)):
            cells = []
            for c in FACTORS:
                net = wrap(EMRAN(p.X.shape[1], Y.shape[1], config=EMRANConfig.online(),
                                 seed=0))
                try:
                    net.learn_many(c * p.X, c * Y)
                    cells.append(f"{normalised_mse(net, c * p.X_test, c * Y_test):.3g} "
                                 f"({net.n_neurons} neurons)")
                except (ValueError, ArithmeticError) as exc:
                    cells.append(f"failed: {type(exc).__name__}")
            print(f"| {p.name} | {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
