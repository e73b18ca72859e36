"""fig4_band.png of a sweep shows what the sweep is about: up to 4 grid points as Fig. 4 columns; a larger grid on one
page (`plots.sweep_overview`): a panel per group of grid points sharing the other keys, a line per value of the
swept (last) key, and the final error norm against the swept key, every grid point drawn. The numbers handed to the
figure are checked against sweep.csv."""

from __future__ import annotations

import csv
import textwrap
from collections import defaultdict

import numpy as np
import pytest
from matplotlib.image import imread

from mjilc.analysis.criteria import final_norm
from mjilc.experiments import sweep_outputs
from mjilc.experiments.sweep import run_sweep
from mjilc.io import plots

SWEEP = textwrap.dedent("""\
    [experiment]
    name = "grid"
    iterations = 3
    [plant]
    kind = "analytic"
    [[approach]]
    name = "I"
    kind = "conventional"
    [sweep]
    seed_count = 2
    [sweep.grid]
    "noise.variance" = [0.0, 2.5e-5]
    "approach.gamma" = [0.25, 0.5, 0.75]
    """)


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """The sweep above (2 x 3 = 6 grid points, more than the 4 columns of Fig. 4), with the figure's inputs kept."""
    tmp = tmp_path_factory.mktemp("grid")
    (tmp / "grid.toml").write_text(SWEEP)
    calls = []
    real = plots.sweep_overview

    def spy(panels, finals, path, **kw):
        calls.append((panels, finals, kw))
        return real(panels, finals, path, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(plots, "sweep_overview", spy)
    try:
        summary = run_sweep(tmp / "grid.toml", tmp / "out", workers=1, progress=False)
    finally:
        mp.undo()
    assert summary["status"] == "completed" and len(calls) == 1
    return tmp / "out", calls[0]


def test_every_grid_point_is_drawn_grouped_by_the_other_keys(drawn):
    out, (panels, finals, kw) = drawn
    assert kw["key"] == "approach.gamma"
    assert list(panels) == ["noise.variance = 0 rad^2", "noise.variance = 2.5e-05 rad^2"]  # numbers in %g
    for lines in panels.values():
        assert list(lines) == ["0.25", "0.5", "0.75"]  # one line per value of the swept key: all 6 points drawn
    assert list(finals) == list(panels)
    # the curves are the seed means of sweep.csv, the finals their statistics of each seed's final_norm
    runs = defaultdict(list)
    with open(out / "sweep.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            runs[(float(row["noise.variance"]), float(row["approach.gamma"]), int(row["seed"]))].append(
                float(row["error_norm"]))
    for (label, lines), variance in zip(panels.items(), (0.0, 2.5e-5)):
        values, mean, low, high = finals[label]
        assert values == ["0.25", "0.5", "0.75"]
        for i, gamma in enumerate((0.25, 0.5, 0.75)):
            seeds = [runs[(variance, gamma, s)] for s in (0, 1)]
            np.testing.assert_array_equal(lines[values[i]], np.mean(seeds, axis=0))
            per_seed = [final_norm(c) for c in seeds]
            assert mean[i] == np.mean(per_seed)
            assert low[i] == np.percentile(per_seed, 5) and high[i] == np.percentile(per_seed, 95)
    image = imread(out / "fig4_band.png")
    assert image.shape[1] > image.shape[0] and image.std() > 0


def test_the_figure_is_the_same_from_the_csv_alone(drawn, tmp_path, monkeypatch):
    """Without the results in memory the figure is drawn from the sweep.csv just written: the same numbers."""
    out, (panels, finals, _) = drawn
    from mjilc.experiments.sweep import load_sweep

    plan = load_sweep(out.parent / "grid.toml")
    (tmp_path / "sweep.csv").write_bytes((out / "sweep.csv").read_bytes())
    results = sweep_outputs.read_sweep_csv(tmp_path, plan)
    assert all(r is not None for r in results) and len(results) == len(plan.tasks) == 12
    calls = []
    monkeypatch.setattr(plots, "sweep_overview", lambda p, f, path, **kw: calls.append((p, f)))
    sweep_outputs.write_sweep_figure(tmp_path, plan, sweep_outputs.grid_summaries(plan, results))
    ((p2, f2),) = calls
    assert list(p2) == list(panels)
    for label in panels:
        for value in panels[label]:
            np.testing.assert_array_equal(p2[label][value], panels[label][value])
        assert f2[label][0] == finals[label][0]
        for a, b in zip(f2[label][1:], finals[label][1:]):
            np.testing.assert_array_equal(a, b)


def test_a_small_grid_keeps_the_fig4_columns(monkeypatch, tmp_path):
    (tmp_path / "small.toml").write_text(SWEEP.replace('[0.25, 0.5, 0.75]', '[0.5]'))
    called = []
    monkeypatch.setattr(plots, "sweep_overview", lambda *a, **k: called.append("overview"))
    real = plots.fig4_band
    monkeypatch.setattr(plots, "fig4_band", lambda *a, **k: (called.append("fig4_band"), real(*a, **k))[1])
    assert run_sweep(tmp_path / "small.toml", tmp_path / "out", workers=1, progress=False)["status"] == "completed"
    assert called == ["fig4_band"]
