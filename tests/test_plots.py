"""PNG figures: valid, non-blank files of a sensible size; edge cases (few iterations); atomic writes."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread

from mjilc import plots, reference
from mjilc.errors import ConfigError

from support import paper_friction, short_results

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"




@pytest.fixture(scope="module")
def results():
    return short_results(6)


def assert_png(path) -> None:
    with open(path, "rb") as fh:
        assert fh.read(8) == PNG_MAGIC
    image = imread(path)
    height, width = image.shape[:2]
    # the figures are 7-7.5 x 4.5-6.5 in at 120 dpi: 840-900 x 540-780 px
    assert 600 <= width <= 3000 and 400 <= height <= 3000, (width, height)
    assert float(np.std(image[..., :3])) > 0.01  # not blank
    assert not list(path.parent.glob(f".{path.name}.*")), "temporary file left behind"


@pytest.fixture
def captured(monkeypatch):
    """The Figure each plot function saves (the file is still written)."""
    figures: list[Figure] = []
    save = plots._save

    def spy(fig, path):
        figures.append(fig)
        return save(fig, path)

    monkeypatch.setattr(plots, "_save", spy)
    return figures


def test_fig3(tmp_path):
    path = plots.fig3(reference.paper(), tmp_path / "fig3.png")
    assert path == tmp_path / "fig3.png"
    assert_png(path)


@pytest.mark.parametrize("iterations", [1, 3, 6, 50])
def test_fig4_any_number_of_iterations(tmp_path, iterations):
    k = np.arange(iterations)
    norms = {"I": 0.3 * 0.8**k, "III-1": 0.3 * 0.5**k + 0.05, "my run": np.full(iterations, 0.2)}
    assert_png(plots.fig4(norms, tmp_path / "fig4.png", title=f"{iterations} iterations"))


def test_fig4_real_results_and_uneven_lengths(tmp_path, results):
    norms = {name: res.error_norms for name, res in results.items()}
    norms["short"] = norms["I"][:2]
    assert_png(plots.fig4(norms, tmp_path / "fig4.png"))


def test_fig4_rejects_empty_and_bad_shapes(tmp_path):
    with pytest.raises(ConfigError, match="at least one"):
        plots.fig4({}, tmp_path / "x.png")
    with pytest.raises(ConfigError, match="'I'.*1-D"):
        plots.fig4({"I": np.zeros((2, 2))}, tmp_path / "x.png")
    assert not list(tmp_path.iterdir())


def test_fig5_shares_the_y_axis(tmp_path, results, captured):
    assert_png(plots.fig5(results, tmp_path / "fig5.png"))
    axes = captured[0].axes
    assert len(axes) == 3
    assert len({ax.get_ylim() for ax in axes}) == 1
    assert [ax.get_title() for ax in axes] == ["I, iteration 0", "I, iteration 5", "III-1, iteration 5"]


def test_fig5_with_fewer_iterations_says_which(tmp_path, captured):
    assert_png(plots.fig5(short_results(3), tmp_path / "fig5.png", approaches=("I", "II-1", "III-1")))
    titles = [ax.get_title() for ax in captured[0].axes]
    assert titles[0] == "I, iteration 0"
    assert titles[1:] == [f"{n}, iteration 2 (last available; 5 requested)" for n in ("I", "II-1", "III-1")]


def test_fig5_unknown_approach(tmp_path, results):
    with pytest.raises(ConfigError, match=r"'III-2' is not among the results \['I', 'II-1', 'III-1'\]"):
        plots.fig5(results, tmp_path / "fig5.png", approaches=("I", "III-2"))


def test_friction_curves(tmp_path, results):
    curves = {name: res.friction_model.torque for name, res in results.items() if res.friction_model}
    assert set(curves) == {"II-1", "III-1"}
    assert_png(plots.friction_curves(curves, paper_friction, tmp_path / "friction.png"))
    assert_png(plots.friction_curves({}, paper_friction, tmp_path / "true_only.png", v_max=1.0))


def test_convergence_plot(tmp_path, captured):
    T = 0.01
    w = np.linspace(0.0, np.pi / T, 400)  # includes w = 0 (dropped on log axes)
    one_minus = 0.5 + 0.8 * (w / w[-1]) ** 2  # exceeds 1/|Q| in a band
    with np.errstate(divide="ignore"):
        inv_q = 1.0 / np.maximum(1.0 - w / w[-1], 0.0)  # Q = 0 at Nyquist -> inf
    assert_png(plots.convergence_plot(w, one_minus + 0j, inv_q, tmp_path / "conv.png", nyquist=np.pi / T))
    ax = captured[0].axes[0]
    assert ax.get_xscale() == ax.get_yscale() == "log"
    labels = ax.get_legend_handles_labels()[1]
    assert any(label.startswith("criterion holds") for label in labels)
    assert any(label.startswith("Nyquist") for label in labels)


def test_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "fig3.png"
    path.write_bytes(b"old figure")

    def fail(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(Figure, "savefig", fail)
    with pytest.raises(RuntimeError, match="disk full"):
        plots.fig3(reference.paper(), path)
    assert path.read_bytes() == b"old figure"
    assert [p.name for p in tmp_path.iterdir()] == ["fig3.png"]


def test_unwritable_folder(tmp_path):
    # a missing folder (chmod does not stop root, so no permission test)
    with pytest.raises(FileNotFoundError):
        plots.fig3(reference.paper(), tmp_path / "missing" / "fig3.png")
    assert not list(tmp_path.iterdir())
