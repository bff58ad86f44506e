"""The learner benchmarks run in quick mode and produce sane sections (nothing about time)."""

import math
import re

import numpy as np
import pytest

from emran.bench import accuracy, datasets, learner_speed, memory, run_benchmarks


def test_quick_learner_cases_produce_sections(monkeypatch, tmp_path):
    monkeypatch.setenv("EMRAN_ABALONE", str(tmp_path / "missing.csv"))
    text = run_benchmarks(quick=True, peers=False, cases=("learner_speed", "accuracy"))
    assert "## Learner speed" in text and "## Accuracy, size and speed" in text
    assert "| c, winner, AEKF |" in text and "| numba, winner" not in text
    for m, n in learner_speed.OUTPUT_SHAPES:  # the many-output table and a verdict per shape
        assert f"| {m} | {n} | per output |" in text
        assert f"- {m} inputs, {n} outputs, per-output tail blocks:" in text
    assert "Skipped: no data file" in text  # Abalone skips cleanly without its file
    assert not re.search(r"\bnan\b", text.split("## Raw figures")[0].lower())  # a figure


def test_side_by_side_timing_goes_round_the_functions_in_turn():
    from emran.bench._timing import measure_together

    calls = []
    timings = measure_together({"a": lambda: calls.append("a"), "b": lambda: calls.append("b")},
                               repeats=3, warmup=2)
    # each cold once, then the warm-up and the timed repeats one call of each in turn
    assert calls == ["a", "b"] + ["a", "b"] * 2 + ["a", "b"] * 3
    assert set(timings) == {"a", "b"}
    for t in timings.values():
        assert t.repeats == 3 and 0.0 <= t.min <= t.median <= t.max and t.cold >= 0.0


def test_learner_speed_sizes_are_held_fixed():
    for winner in (True, False):
        net = learner_speed.fixed_size_network(5, winner_only=winner, backend="numpy")
        X, Y = learner_speed.smooth_stream(50, seed=3)
        for x, y in zip(X, Y, strict=True):
            net.predict_one(x)
            step = net.learn_one(x, y)
            assert not step.grew and step.pruned == 0 and step.n_neurons == 5


def test_memory_learner_run_is_measured():
    section = memory.run(quick=True, peers=False, reproduce=False)
    learner = section.data["learner"]
    assert learner["returncode"] == 0 and learner["peak_kib"] > 0
    marks = learner["checkpoints"]
    assert [m["step"] for m in marks][-1] == 10**5
    assert all(m["rss_kib"] <= m["peak_kib"] for m in marks)
    assert "skipped" in section.text


def _fake_abalone(path, n_rows, seed=0):
    rng = np.random.default_rng(seed)
    lines = ["Sex,Length,Diameter,Height,Whole_weight,Shucked_weight,Viscera_weight,"
             "Shell_weight,Class"]
    for _ in range(n_rows):
        v = rng.uniform(0.05, 0.8, 7)
        lines.append(",".join([rng.choice(["M", "F", "I"]), *(f"{x:.4f}" for x in v),
                               str(int(rng.integers(1, 30)))]))
    path.write_text("\n".join(lines) + "\n")


def test_abalone_loader_scales_with_the_table_or_the_training_set(tmp_path, monkeypatch):
    csv = tmp_path / "abalone.csv"
    _fake_abalone(csv, 60)
    monkeypatch.setenv("EMRAN_ABALONE", str(csv))
    p = datasets.abalone(n_train=40, n_test=20, seed=1)
    assert p.X.shape == (40, 10) and p.X_test.shape == (20, 10) and p.Y.shape == (40, 1)
    assert np.all(p.X[:, :3].sum(axis=1) == 1.0)  # sex one-hot
    # the table's range: min 0 and max 1 over training and test rows together
    X, Y = np.r_[p.X, p.X_test], np.r_[p.Y, p.Y_test]
    assert np.allclose(X.min(axis=0), 0.0) and np.allclose(X.max(axis=0), 1.0)
    assert Y.min() == 0.0 and Y.max() == 1.0
    t = datasets.abalone(n_train=40, n_test=20, seed=1, scale="train")
    assert np.allclose(t.X.min(axis=0), 0.0) and np.allclose(t.X.max(axis=0), 1.0)
    assert t.Y.min() == 0.0 and t.Y.max() == 1.0
    # the same rows, only the affine map differs: the orders of the targets agree
    assert np.array_equal(np.argsort(t.Y[:, 0], kind="stable"),
                          np.argsort(p.Y[:, 0], kind="stable"))
    again = datasets.abalone(csv, n_train=40, n_test=20, seed=1)
    assert np.array_equal(again.X, p.X)
    with pytest.raises(ValueError, match="n_train"):
        datasets.abalone(csv, n_train=50, n_test=20)
    with pytest.raises(ValueError, match="scale"):
        datasets.abalone(csv, scale="test")


def test_system_identification_follows_its_equation():
    X, Y = datasets.system_identification(200, seed=4)
    u, y1 = X[:, 0], X[:, 1]
    expected = (29 / 40) * np.sin((16 * u + 8 * y1) / (3 + 4 * u**2 + 4 * y1**2)) + 0.2 * (u + y1)
    assert np.allclose(Y[:, 0], expected, rtol=0, atol=1e-15)
    assert np.all(np.abs(u) <= 1.0) and X[0, 1] == 0.0


def test_mackey_glass_problem_inputs_are_delays():
    p = datasets.mackey_glass_problem(100, 20)
    # x(t-6) of sample t+6 is x(t) of sample t; the target of sample t is x(t) of sample t+6
    assert np.array_equal(p.X[6:, 1], p.X[:-6, 0])
    assert np.array_equal(p.Y[:-6, 0], p.X[6:, 0])
    assert np.array_equal(p.X_test[0, 1], p.X[-6, 0])


def test_one_pass_on_a_tiny_problem_is_prequential():
    problem = datasets.hermite_problem(300, 100, seed=5)
    learner = accuracy.learners(peers=False)[0]
    preq, blocks, test = accuracy.one_pass(learner.make(learner.grid[0], problem), problem)
    assert math.isfinite(preq) and math.isfinite(test) and test < preq  # learnt something
    assert len(blocks) == 2 and all(b > 0 for b in blocks)


def test_emran_bench_cases_runs_only_the_sections_named_in_their_order(tmp_path, monkeypatch):
    """--cases reaches run_benchmarks as given, and the file written is what it returns."""
    import emran.bench
    from emran.cli import main

    seen = {}

    def fake(**kw):
        seen.update(kw)
        return "# only these\n"

    monkeypatch.setattr(emran.bench, "run_benchmarks", fake)
    out = tmp_path / "B.md"
    assert main(["bench", "--cases", "robot_data", "accuracy", "--out", str(out)]) == 0
    assert seen["cases"] == ("robot_data", "accuracy")
    assert out.read_text() == "# only these\n"
    seen.clear()
    assert main(["bench", "--out", str(out)]) == 0
    assert "cases" not in seen  # every case, run_benchmarks' default
