"""The procedure that chose the numbers of ``EMRANConfig.trajectory()`` (PAPER-NOTES 32).

Training streams only: the Pinocchio inverse-dynamics streams of ``emran.bench.robot_data``
with seed 1 (the Puma 560, the Panda, and the Puma 560 with its rated payload from the
middle on); the benchmark scores seed 0 and the SARCOS file, which this procedure never reads.
Each candidate is ``EMRANConfig.online()`` with a fixed EKF (R and q held), at the
benchmark's size, one net per joint, one pass in recorded order (test, then train) with the
benchmark's protocol; its score on a stream is the normalised test MSE on the stream's
held-out rows, and the preset is the candidate with the smallest mean over the three
streams. The grid (the joint output-weight filter or not, R in {0.01, 0.1, 1}) was fixed
after the diagnosis of PAPER-NOTES 32 on these same seed-1 streams.

    PYTHONPATH=src python tools/choose_trajectory_preset.py
"""

import itertools

import numpy as np

from emran import EMRANConfig
from emran.bench import robot_data

SEED = 1
CANDIDATES = [dict(joint_output_weights=joint, measurement_noise0=r)
              for joint, r in itertools.product((False, True), (0.01, 0.1, 1.0))]


def streams():
    return [robot_data.pinocchio_stream("puma560", seed=SEED),
            robot_data.pinocchio_stream("panda", seed=SEED),
            robot_data.pinocchio_stream("puma560", payload_change=True, seed=SEED)]


def main():
    data = streams()
    table = []
    for changes in CANDIDATES:
        config = EMRANConfig.online(adaptive=False, process_noise0=1e-14,
                                    max_neurons=robot_data.SIZE, **changes)
        table.append([robot_data.test_nmse(config, stream, per_joint=True) for stream in data])
    table = np.array(table)
    for changes, row in zip(CANDIDATES, table, strict=True):
        print(changes, " ".join(f"{v:.4f}" for v in row), f"mean {row.mean():.4f}")
    best = CANDIDATES[int(np.argmin(table.mean(axis=1)))]
    print("chosen:", best, "on", [s.name for s in data])


if __name__ == "__main__":
    main()
