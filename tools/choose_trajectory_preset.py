"""The procedure that chose the numbers of ``EMRANConfig.trajectory()`` (PAPER-NOTES 32, 33)
and the forgetting the robot-data benchmark applies at a change the robot knows of.

Training streams only: the Pinocchio inverse-dynamics streams of ``emran.bench.robot_data``
with seed 1 (the Puma 560, the Panda, and the Puma 560 with its rated payload from the
middle on); the benchmark scores seed 0 and the SARCOS file, which this procedure never reads.
Each candidate is ``EMRANConfig.online()`` with a fixed EKF (R and q held), at the
benchmark's size, one net per joint, one pass in recorded order (test, then train) with the
benchmark's protocol; its score on a stream is the normalised test MSE on the stream's
held-out rows, and a stage keeps the candidate with the smallest mean over the three streams.

1. The filter (stop 29, after the diagnosis of PAPER-NOTES 32 on these streams): the joint
   output-weight filter or not, R in {0.01, 0.1, 1}, the growth thresholds of ``online()``.
2. The growth thresholds (stop 30, PAPER-NOTES 33): with stage 1's filter, E1 in
   {0.25, 0.5, 1} (relative to the noise level, E2 = 0.6 E1 as in ``online()``) and E3 in
   {0.2, 0.35, 0.5, 0.75} (relative to the inputs' spread).
3. Pruning (PAPER-NOTES 37): with stages 1 and 2, the pruning of (15) as
   ``online()`` has it (a unit low for 500 consecutive samples goes), with a window of 5000,
   or none. Along a trajectory a unit far from the current stretch contributes nothing there,
   so (15) counts it low while the trajectory is elsewhere.
4. The tail's degree (PAPER-NOTES 38): with stages 1 to 3, the tail's inputs chi (degree 1)
   or chi and its products chi_j chi_k (degree 2). A robot's inverse dynamics has such
   products (the Coriolis terms qd_j qd_k, the inertia's q_j qdd_k near a posture), and the
   batch quadratic ridge of the benchmark is far below its linear one.
5. The forgetting at a known change (PAPER-NOTES 33): with the preset, on the payload stream
   alone, :meth:`EMRAN.forget` of each net at the row where the payload is attached, with an
   amount in {1e-3, 1e-2, 0.1, 1}.

    PYTHONPATH=src python tools/choose_trajectory_preset.py
"""

import itertools

import numpy as np

from emran import EMRANConfig
from emran.bench import robot_data

SEED = 1
FILTERS = [dict(joint_output_weights=joint, measurement_noise0=r)
           for joint, r in itertools.product((False, True), (0.01, 0.1, 1.0))]
THRESHOLDS = [dict(error_threshold=e1, rms_threshold=0.6 * e1, distance_threshold=e3)
              for e1, e3 in itertools.product((0.25, 0.5, 1.0), (0.2, 0.35, 0.5, 0.75))]
PRUNING = [dict(pruning=True, prune_window=500), dict(pruning=True, prune_window=5000),
           dict(pruning=False)]
TAILS = [dict(tail_degree=1), dict(tail_degree=2)]
FORGETTING = (1e-3, 1e-2, 0.1, 1.0)


def streams():
    return [robot_data.pinocchio_stream("puma560", seed=SEED),
            robot_data.pinocchio_stream("panda", seed=SEED),
            robot_data.pinocchio_stream("puma560", payload_change=True, seed=SEED)]


def best(candidates, score, label):
    """The candidate of the smallest score (the first of equals), each printed."""
    scores = [score(c) for c in candidates]
    for candidate, value in zip(candidates, scores, strict=True):
        print(label, candidate, f"{value:.4f}")
    return candidates[int(np.argmin(scores))]


def main():
    data = streams()

    def mean_nmse(changes):
        config = EMRANConfig.online(adaptive=False, process_noise0=1e-14,
                                    max_neurons=robot_data.SIZE, **changes)
        return float(np.mean([robot_data.test_nmse(config, s, per_joint=True) for s in data]))

    chosen = best(FILTERS, mean_nmse, "filter")
    chosen = {**chosen, **best([{**chosen, **t} for t in THRESHOLDS], mean_nmse, "thresholds")}
    chosen = {**chosen, **best([{**chosen, **p} for p in PRUNING], mean_nmse, "pruning")}
    chosen = {**chosen, **best([{**chosen, **t} for t in TAILS], mean_nmse, "tail")}
    preset = EMRANConfig.online(adaptive=False, process_noise0=1e-14,
                                max_neurons=robot_data.SIZE, **chosen)
    payload = data[2]
    amount = best(FORGETTING, lambda a: robot_data.test_nmse(preset, payload, forget=a),
                  "forgetting")
    print("chosen:", chosen, "forgetting:", amount)


if __name__ == "__main__":
    main()
