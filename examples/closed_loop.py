"""The paper's controller on the simulated ERICC-like arm, beside the time-delay baseline.

    python examples/closed_loop.py [--payload KG] [--plot FILE]

Builds the arm, its nominal model and a realistic truth (sensor noise and quantisation, parameter
errors, friction, armature inductance), sizes the sector of (32) from them, and follows the
paper-like 60 s reference with the standard DT-SMC, the TDE-SMC and the NN-SMC (an EMRAN learning
n(k) online from an empty network). Prints IAE (40) per joint and the final neuron count.
"""

import argparse

from emran.control import SlidingModeController, TimeDelayEstimator
from emran.metrics import iae
from emran.robots import AnalyticPlant, ArmParameters, NominalModel, Uncertainty
from emran.sim import simulate
from emran.study.controllers import new_network
from emran.study.scenarios import sector_bounds
from emran.trajectory import paper_reference

DT = 0.01


def main(payload=0.0, plot=None, seed=0):
    params = ArmParameters.ericc_like()
    model = NominalModel(params)
    truth = Uncertainty.realistic(params).replace(payload_mass=payload)
    bounds = sector_bounds(model, truth, DT)
    reference = paper_reference(DT)
    estimators = {"SMC": None, "TDE-SMC": TimeDelayEstimator(2), "NN-SMC": new_network(seed=seed)}
    results = {}
    for name, estimator in estimators.items():
        controller = SlidingModeController.from_bounds(model, bounds, DT, estimator=estimator)
        results[name] = simulate(AnalyticPlant(params, truth, dt=DT, seed=seed), controller,
                                 reference)
        q2, q3 = iae(results[name].tracking_error, DT)
        print(f"{name:8s} IAE q2 {q2:7.3f}  q3 {q3:7.3f} deg*s")
    print(f"rho_s = {bounds.rho_s:.3f} V; NN-SMC ends with "
          f"{results['NN-SMC'].n_neurons[-1]} neurons")
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        results["NN-SMC"].plot().savefig(plot, dpi=90)
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--payload", type=float, default=0.0, help="kg at the tip")
    parser.add_argument("--plot", default=None, help="save the NN-SMC run's figure here")
    args = parser.parse_args()
    main(args.payload, args.plot)
