"""The scale case of ``emran bench`` (issue 25 part 2)."""

import math

import numpy as np

from emran.bench import scale


def test_spread_is_zero_for_equal_scores_and_inf_for_a_failure():
    assert scale.spread([0.2, 0.2, 0.2]) == 0.0
    assert math.isclose(scale.spread([0.1, 0.11, 0.105]), 0.1)
    assert scale.spread([0.1, math.inf, 0.1]) == math.inf
    assert scale.spread([0.0, 0.1, 0.1]) == math.inf  # a zero cannot be compared by ratio


def test_the_standardised_rows_are_scale_free_and_the_verdict_counts_them():
    """The quick run: every Standardized row within the tolerance at x1e-3, x1 and x1e3 (the
    claim of BENCHMARKS.md "Scale"), online() alone not, and the verdict says which."""
    section = scale.run(quick=True)
    rows = [(label, v) for by in section.data.values() for label, v in by.items()]
    wrapped = [v for label, v in rows if label.startswith("Standardized")]
    assert wrapped and all(v["spread"] <= scale.TOLERANCE for v in wrapped)
    alone = [v for label, v in rows if label == "online()"]
    assert max(v["spread"] for v in alone) > 1.0
    assert f"**{len(wrapped)} of {len(wrapped)}** rows" in section.text
    for v in wrapped:
        assert np.isfinite(list(v["nmse"].values())).all()
