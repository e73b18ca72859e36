""""final" means one thing everywhere: `mjilc.analysis.criteria.final_norm`, the mean of ||r - x_k||_2 over the last
min(10, K - 1) iterations (iteration 0 only when K = 1), checked against its closed form and used by the sweep's
summary, whose numbers are recomputed here from its own sweep.csv."""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from mjilc.analysis.criteria import FINAL_DEFINITION, final_norm, final_window
from mjilc.experiments.sweep import QUICK_ITERATIONS, run_sweep
from mjilc.experiments.sweep_outputs import format_summary

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sweep.toml"


def test_the_window_closed_form():
    assert final_window(1) == (0, 0)
    assert final_window(2) == (1, 1)  # iteration 0 is the loop without learning: never averaged with others
    assert final_window(3) == (1, 2)
    assert final_window(11) == (1, 10)
    assert final_window(12) == (2, 11)
    assert final_window(50) == (40, 49)
    for K in range(2, 120):
        first, last = final_window(K)
        assert last == K - 1 and last - first + 1 == min(10, K - 1) and first >= 1
    for bad in (0, -1, 2.0, True, None):
        with pytest.raises(ValueError, match="iterations must be an integer >= 1"):
            final_window(bad)


def test_final_norm_is_the_mean_of_its_window():
    rng = np.random.default_rng(0)
    for K in (1, 2, 3, 9, 10, 11, 12, 50):
        n = rng.uniform(0.05, 0.4, K)
        first, last = final_window(K)
        assert final_norm(n) == float(np.mean(n[first:last + 1]))  # the same arithmetic: bit for bit
        assert final_norm(list(n)) == final_norm(n)
    # the two former definitions differ: the last iteration alone, and a mean with iteration 0 in it
    n = np.array([0.32, 0.18, 0.12, 0.10])
    assert final_norm(n) == pytest.approx((0.18 + 0.12 + 0.10) / 3, rel=1e-15)
    assert final_norm(n) != n[-10:].mean() and final_norm(n) != n[-1]
    for bad in ([], [[0.1, 0.2]], np.zeros((2, 2))):
        with pytest.raises(ValueError, match="non-empty 1-D"):
            final_norm(bad)
    assert np.isinf(final_norm([0.3, np.inf]))  # a non-finite norm is reported, not hidden
    assert "min(10, K - 1)" in FINAL_DEFINITION and "iteration 0" in FINAL_DEFINITION


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("final") / "sweep"
    summary = run_sweep(EXAMPLE, out, workers=1, quick=True, progress=False)
    assert summary["status"] == "completed"
    return out


def test_the_sweeps_final_is_final_norm_per_seed_over_its_csv(sweep):
    per_run = defaultdict(list)  # (grid point, approach, seed) -> the error norms in iteration order
    with open(sweep / "sweep.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            per_run[(int(row["grid_index"]), row["approach"], int(row["seed"]))].append(float(row["error_norm"]))
    s = json.loads((sweep / "sweep.json").read_text())
    assert FINAL_DEFINITION in s["final_definition"]
    first, last = final_window(QUICK_ITERATIONS)
    checked = 0
    for point in s["points"]:
        for name, stats in point["final"].items():
            finals = [final_norm(n) for (g, a, _), n in sorted(per_run.items()) if g == point["grid_index"] and a == name]
            assert stats["iterations"] == [first, last] == [1, QUICK_ITERATIONS - 1]
            assert stats["n"] == len(finals) == 2
            assert stats["mean"] == float(np.mean(finals)) and stats["std"] == float(np.std(finals, ddof=1))
            assert stats["p5"] == float(np.percentile(finals, 5)) and stats["p95"] == float(np.percentile(finals, 95))
            checked += 1
    assert checked == 2 * 5  # 2 grid points x the paper's 5 approaches
    text = format_summary(s)
    assert f"k={first}-{last}" in text and "last min(10, K - 1) iterations" in text
