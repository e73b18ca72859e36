"""Figures that have something to show: none over iterations for one trial, linear axes over narrow ranges."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from mjilc import plots, reference

from support import paper_friction, short_results


def test_one_trial_has_no_figure_over_iterations():
    assert plots.figure_names(1, True, 1) == ["fig3.png", "fig5.png", "friction.png"]
    assert plots.figure_names(6, True, 1) == ["joint_errors.png", "tool_path.png", "friction_joints.png"]
    assert plots.figure_names(1, True, 2) == plots.figure_names(1, True)  # two trials: every figure
    assert plots.figure_names(6, False, 50) == plots.figure_names(6, False)


def test_a_one_iteration_run_writes_exactly_the_figures_it_names(tmp_path):
    results = short_results(1)
    written = []
    plots.experiment_figures({"mujoco": results}, ("mujoco",), tmp_path, written.append, name="t",
                             reference=reference.paper(), true_friction=paper_friction, fig5_pair=("I", "III-1"))
    assert plots.iterations_of(results) == 1
    assert written == plots.figure_names(1, True, 1)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(written)


def test_narrow_ranges_get_a_linear_axis(tmp_path, monkeypatch):
    assert plots.narrow(np.array([9.0, 14.0]))  # the arm's tool path error, 9-14 mm: linear
    assert not plots.narrow(np.array([0.5, 14.0]))  # more than a decade: log
    assert plots.narrow(np.array([np.nan, 0.0, 3.0]))  # zeros and NaN ignored
    scales = []
    original = Figure.savefig

    def record_scales(fig, *args, **kwargs):
        scales.extend(ax.get_yscale() for ax in fig.axes)
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record_scales)
    k = np.arange(5)
    plots.tool_path_norms_figure({"I": {"max_position": 0.009 + 0.005 * k / 4, "rms_position": 1e-4 * 10.0 ** -k}},
                              tmp_path / "tp.png")
    assert scales == ["linear", "log"]  # max: 9-14 mm; rms: 0.1 mm down to 1e-5 mm


def test_legends_sit_outside_the_axes(tmp_path, monkeypatch):
    boxes = []
    original = Figure.savefig

    def check(fig, *args, **kwargs):
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is not None:
                boxes.append((legend.get_window_extent(renderer), ax.get_window_extent(renderer)))
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", check)
    plots.fig4({"I": np.linspace(1, 0.1, 20), "II": np.linspace(1, 0.2, 20)}, tmp_path / "f4.png")
    plots.friction_curves({"II": paper_friction}, paper_friction, tmp_path / "fr.png")
    assert len(boxes) == 2
    for legend, ax in boxes:  # the legend starts right of the axes' frame: it covers no data
        assert legend.x0 >= ax.x1


def test_the_drift_figure_draws_the_plants_friction_of_the_last_trial_not_the_cold_one(tmp_path, monkeypatch):
    drawn = {}
    original = Figure.savefig

    def grab(fig, *args, **kwargs):
        top = fig.axes[0]
        drawn.update({line.get_label(): line.get_ydata() for line in top.lines})
        drawn["fc"] = [line.get_ydata() for line in fig.axes[1].lines]
        drawn["temperature"] = [line.get_ydata() for line in fig.axes[2].lines]
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", grab)
    records = {"II": [{"trial": k, "fc": 0.2 - 0.01 * k, "fv": 0.01, "temperature_start": 20.0 + 5 * k}
                      for k in range(4)]}

    def friction_at(fc, fv):
        return lambda v: fc * np.sign(v) + fv * np.asarray(v)

    plots.drift_friction({"II": friction_at(0.17, 0.01)}, records, friction_at, tmp_path / "d.png", v_max=2.0)
    assert (tmp_path / "d.png").is_file()
    v = np.linspace(-2, 2, 801)
    np.testing.assert_allclose(drawn["II: plant, trial 3 (35.0 °C)"], 0.17 * np.sign(v) + 0.01 * v, rtol=0, atol=1e-15)
    np.testing.assert_allclose(drawn["plant, trial 0 (cold, 20.0 °C)"], 0.2 * np.sign(v) + 0.01 * v, rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(drawn["fc"][0], [0.2, 0.19, 0.18, 0.17], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(drawn["temperature"][0], [20.0, 25.0, 30.0, 35.0])
