"""Figures as PNG files: the paper's Figs. 3-5, learned friction curves, the convergence criterion and LuGre
friction (breakaway and hysteresis).

The only module that imports matplotlib. It uses the object API (`Figure` + `FigureCanvasAgg`), so it never
touches pyplot's global state or the process-wide backend. Every file is written atomically: the PNG goes to
a temporary file in the target folder, which then replaces `path` (`os.replace`), so a failed call leaves
`path` as it was. Each function returns the written path.
"""

from __future__ import annotations

import os
import textwrap
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..errors import ConfigError, require
from .outputs import atomic_write
from .run_outputs import run_outputs

if TYPE_CHECKING:
    from ..learning.driver import LearningResult
    from ..control.reference import Reference

DPI = 120
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
_NORM_LABEL = r"$\|r - x_k\|_2$ [rad]"


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: str | os.PathLike) -> Path:
    """Write `fig` as PNG to a temporary file beside `path`, then move it into place (atomic)."""
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=DPI))
    return Path(path)


def _legend_outside(ax: Axes, **kwargs) -> None:
    """The legend right of the axes, outside the data (the constrained layout makes room for it)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize="small", **kwargs)


def narrow(values: np.ndarray) -> bool:
    """True when the positive finite `values` span less than a decade (max < 10 min): a linear axis shows them
    better than a log one (a log axis over 9-14 mm shows one unlabelled tick)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    return v.size == 0 or v.max() < 10 * v.min()


def _note(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def fig3(reference: Reference, path: str | os.PathLike) -> Path:
    """The reference (paper Fig. 3): position r [rad] (top) and velocity r' [rad/s] (bottom) against t [s]."""
    fig = _figure(7.0, 5.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(reference.t, reference.r, color="C0", label="r")
    bottom.plot(reference.t, reference.velocity, color="C1", label="r'")
    top.set(ylabel="position r [rad]", title=f"Reference ({reference.name}, T = {reference.T:g} s, N = {reference.N})")
    bottom.set(ylabel="velocity r' [rad/s]", xlabel="time t [s]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    return _save(fig, path)


def _norm_panel(ax: Axes, norms: Mapping[str, np.ndarray], first: int, last: int | None) -> bool:
    """Plot iterations first..last (inclusive; None = all) of every curve; False if none has any there."""
    drawn = False
    for i, (name, values) in enumerate(norms.items()):
        k = np.arange(values.size)
        keep = (k >= first) & (k <= (values.size if last is None else last))
        if keep.any():
            ax.plot(k[keep], values[keep], marker=MARKERS[i % len(MARKERS)], markersize=4, color=f"C{i % 10}",
                    label=name)
            drawn = True
    return drawn


def fig4(norms: Mapping[str, np.ndarray], path: str | os.PathLike, *, title: str | None = None) -> Path:
    """Error norm ||r - x_k||_2 [rad] against iteration k (paper Fig. 4), one line per approach.

    Top: iterations 0-10; bottom: iteration 5 to the end (a note instead when no run reaches k = 5).
    """
    require(len(norms) > 0, "fig4 needs at least one error-norm curve, got an empty mapping")
    curves = {}
    for name, values in norms.items():
        a = np.asarray(values, dtype=float)
        require(a.ndim == 1 and a.size >= 1, f"error norms of {name!r} must be a non-empty 1-D array, got shape {a.shape}")
        curves[str(name)] = a
    fig = _figure(7.5, 6.5)
    top, bottom = fig.subplots(2, 1)
    _norm_panel(top, curves, 0, 10)
    top.set_title(title or "Error norm per iteration")
    longest = max(a.size for a in curves.values())
    if not _norm_panel(bottom, curves, 5, None):
        _note(bottom, f"no iteration k >= 5 (the runs have k = 0..{longest - 1})")
        bottom.set(xticks=[], yticks=[])
    bottom.set_title("from iteration 5 on")
    for ax in (top, bottom):
        ax.set(xlabel="iteration k", ylabel=_NORM_LABEL)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
    if top.lines:
        _legend_outside(top)
    return _save(fig, path)


def _result(results: Mapping[str, LearningResult], name: str) -> LearningResult:
    if name not in results:
        raise ConfigError(f"fig5: approach {name!r} is not among the results {sorted(results)}; pass approaches=")
    res = results[name]
    require(res.iterations_done > 0, f"fig5: approach {name!r} has no iterations")
    return res


def _error_panel(ax: Axes, res: LearningResult, k: int, color: str) -> None:
    done = min(k, res.iterations_done - 1)
    ep = res.episodes[done]
    ax.plot(ep.t, ep.e, color=color, linewidth=0.8, label=f"e_{done}")
    note = "" if done == k else f" (last available; {k} requested)"
    ax.set_title(f"{res.approach.name}, iteration {done}{note}", fontsize="medium")
    ax.set(xlabel="time t [s]", ylabel="error e = r - y [rad]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")


def fig5(results: Mapping[str, LearningResult], path: str | os.PathLike, *,
         approaches: Sequence[str] | None = None, iterations: tuple[int, int] = (0, 5)) -> Path:
    """Error e_k(t) = r - y_k [rad] (paper Fig. 5): top iteration iterations[0] of approaches[0]; below,
    iteration iterations[1] of each approach, side by side (default: the first and the last of `results`; the
    runner passes the paper's pair I, III-1 by their roles). All panels share one y-axis scale. A run with
    fewer iterations shows its last one, and the panel title says so."""
    if approaches is None:
        names = list(results)
        approaches = (names[0], names[-1]) if len(names) > 1 else tuple(names)
    require(len(approaches) >= 1, "fig5 needs at least one approach name")
    require(len(iterations) == 2 and all(isinstance(k, (int, np.integer)) and k >= 0 for k in iterations),
            f"fig5 iterations must be two integers >= 0, got {iterations!r}")
    chosen = [_result(results, name) for name in approaches]
    n = len(chosen)
    fig = _figure(max(7.5, 4.0 * n), 6.5)
    grid = fig.add_gridspec(2, n)
    top = fig.add_subplot(grid[0, :])
    _error_panel(top, chosen[0], int(iterations[0]), "C0")
    for j, res in enumerate(chosen):
        ax = fig.add_subplot(grid[1, j], sharex=top, sharey=top)
        _error_panel(ax, res, int(iterations[1]), f"C{(j + 1) % 10}")
    fig.suptitle("Error including measurement noise")
    return _save(fig, path)


def _friction_panel(ax: Axes, curves: Mapping[str, Callable[[np.ndarray], np.ndarray]],
                    true_friction: Callable[[np.ndarray], np.ndarray] | None, v_max: float) -> None:
    require(np.isfinite(v_max) and v_max > 0, f"v_max must be finite and > 0, got {v_max!r} rad/s")
    v = np.linspace(-v_max, v_max, 801)  # odd: v = 0 is a sample, so a Coulomb step is drawn at 0
    for i, (name, curve) in enumerate(curves.items()):
        ax.plot(v, np.asarray(curve(v), dtype=float), color=f"C{i % 10}", linewidth=1.6, label=str(name))
    if true_friction is not None:
        ax.plot(v, np.asarray(true_friction(v), dtype=float), "k--", linewidth=1.2, label="true", zorder=5)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.axvline(0.0, color="0.6", linewidth=0.6)
    ax.set(xlabel="velocity v [rad/s]", ylabel=r"friction torque $\tau_F$ [N m]", title="Friction models")
    ax.grid(True, alpha=0.3)


def friction_curves(curves: Mapping[str, Callable[[np.ndarray], np.ndarray]],
                    true_friction: Callable[[np.ndarray], np.ndarray], path: str | os.PathLike, *,
                    v_max: float = 2.0) -> Path:
    """Learned friction torque curves [N m] against velocity [rad/s] on [-v_max, v_max], with the true
    curve dashed black. Each callable maps a velocity array [rad/s] to torques [N m] of the same shape."""
    fig = _figure(8.5, 4.5)
    ax = fig.subplots()
    _friction_panel(ax, curves, true_friction, v_max)
    _legend_outside(ax)
    return _save(fig, path)


def drift_friction(learned: Mapping[str, Callable[[np.ndarray], np.ndarray]],
                   records: Mapping[str, Sequence[Mapping[str, float]]],
                   friction_at: Callable[[float, float], Callable[[np.ndarray], np.ndarray]],
                   path: str | os.PathLike, *, v_max: float = 2.0, title: str | None = None) -> Path:
    """Learned friction against the plant's of a drifting run: top, each approach's learned curve (solid) beside
    its plant's friction in the last trial (dashed, the curve the learner tracks) and the cold plant of trial 0
    (dotted grey); below, each approach's plant f_c [N m] and temperature [deg C] per trial.

    records: approach -> the drifting plant's per-trial records (dicts with "trial", "fc", "fv",
    "temperature_start"); friction_at(fc, fv): the plant's friction law at those levels, v [rad/s] -> [N m]."""
    require(len(records) > 0, "drift_friction needs the records of at least one approach")
    fig = _figure(8.5, 7.0)
    grid = fig.add_gridspec(2, 2, height_ratios=[3, 2])
    top = fig.add_subplot(grid[0, :])
    fc_ax, temp_ax = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    v = np.linspace(-v_max, v_max, 801)
    names = list(records)
    first = records[names[0]][0]
    top.plot(v, friction_at(first["fc"], first["fv"])(v), ":", color="0.5", linewidth=1.2,
             label=f"plant, trial 0 (cold, {first['temperature_start']:.1f} °C)")
    for i, name in enumerate(names):
        color = f"C{i % 10}"
        last = records[name][-1]
        top.plot(v, friction_at(last["fc"], last["fv"])(v), "--", color=color, linewidth=1.2,
                 label=f"{name}: plant, trial {last['trial']} ({last['temperature_start']:.1f} °C)")
        if name in learned:
            top.plot(v, np.asarray(learned[name](v), dtype=float), color=color, linewidth=1.6, label=f"{name}: learned")
        k = [r["trial"] for r in records[name]]
        fc_ax.plot(k, [r["fc"] for r in records[name]], color=color, label=name)
        temp_ax.plot(k, [r["temperature_start"] for r in records[name]], color=color, label=name)
    top.axhline(0.0, color="0.6", linewidth=0.6)
    top.axvline(0.0, color="0.6", linewidth=0.6)
    top.set(xlabel="velocity v [rad/s]", ylabel=r"friction torque $\tau_F$ [N m]",
            title=title or "Learned friction and the drifting plant's")
    fc_ax.set(xlabel="trial k", ylabel="plant $f_c$ [N m]", title="plant Coulomb level per trial")
    temp_ax.set(xlabel="trial k", ylabel="temperature [°C]", title="joint temperature at the trial's start")
    for ax in (top, fc_ax, temp_ax):
        ax.grid(True, alpha=0.3)
    for ax in (fc_ax, temp_ax):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    _legend_outside(top)
    return _save(fig, path)


def convergence_plot(w: np.ndarray, one_minus_LTu: np.ndarray, inv_Q: np.ndarray, path: str | os.PathLike, *,
                     nyquist: float) -> Path:
    """|1 - L T_u| and 1/|Q| against w [rad/s] (log-log), with the band where |1 - L T_u| < 1/|Q| (the
    frequency criterion |Q||1 - L T_u| < 1 holds) shaded and the Nyquist frequency pi/T marked.

    Complex inputs are taken by magnitude; w <= 0 and non-finite 1/|Q| (where Q = 0) are left out of the
    curves, and a non-finite 1/|Q| counts as "holds"."""
    w = np.asarray(w, dtype=float)
    a = np.abs(np.asarray(one_minus_LTu))
    b = np.abs(np.asarray(inv_Q))
    require(w.ndim == 1 and a.shape == w.shape and b.shape == w.shape,
            f"w, one_minus_LTu and inv_Q must be 1-D of one shape, got {w.shape}, {a.shape}, {b.shape}")
    require(np.isfinite(nyquist) and nyquist > 0, f"nyquist must be finite and > 0, got {nyquist!r} rad/s")
    keep = w > 0
    require(keep.sum() >= 2, "convergence_plot needs at least two frequencies w > 0 [rad/s]")
    w, a, b = w[keep], a[keep], b[keep]
    holds = a < b
    fig = _figure(7.5, 4.5)
    ax = fig.subplots()
    ax.fill_between(w, 0, 1, where=holds, transform=ax.get_xaxis_transform(), color="C2", alpha=0.15,
                    step="mid", label="criterion holds: |1 - L T_u| < 1/|Q|")
    ax.loglog(w, np.where(a > 0, a, np.nan), color="C0", label="|1 - L T_u|")
    finite_b = np.isfinite(b) & (b > 0)
    ax.loglog(w[finite_b], b[finite_b], color="C3", label="1/|Q|")
    ax.axvline(nyquist, color="k", linestyle=":", linewidth=1.2, label=f"Nyquist pi/T = {nyquist:.4g} rad/s")
    # 1/|Q| grows without bound towards Nyquist (Q -> 0); keep the axis on the interesting decades.
    low = min(a[a > 0].min(initial=np.inf), b[finite_b].min(initial=np.inf))
    if np.isfinite(low):
        ax.set_ylim(0.5 * low, 100.0 * max(a.max(), b[finite_b].min(initial=1.0), 1.0))
    ax.set(xlabel="angular frequency w [rad/s]", ylabel="magnitude [-]", title="Frequency-domain convergence criterion")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", fontsize="small")
    return _save(fig, path)


def _band_panel(ax: Axes, curves: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
                styles: Mapping[str, int], first: int, last: int | None) -> bool:
    """Mean line and low-high band of iterations first..last (inclusive; None = all); False if nothing drawn."""
    drawn = False
    for name, (mean, low, high) in curves.items():
        k = np.arange(mean.size)
        keep = (k >= first) & (k <= (mean.size if last is None else last)) & np.isfinite(mean)
        if not keep.any():
            continue
        i = styles[name]
        ax.fill_between(k[keep], low[keep], high[keep], color=f"C{i % 10}", alpha=0.2, linewidth=0)
        ax.plot(k[keep], mean[keep], marker=MARKERS[i % len(MARKERS)], markersize=3.5, color=f"C{i % 10}", label=name)
        drawn = True
    return drawn


def fig4_band(panels: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]],
              path: str | os.PathLike, *, title: str | None = None, band_label: str = "5-95 % band") -> Path:
    """Paper Fig. 4 over many noise realisations: the mean error norm ||r - x_k||_2 [rad] of every approach
    against iteration k, with a shaded band from `low` to `high` (e.g. the 5th and 95th percentiles over seeds).

    `panels` maps a panel title (e.g. one grid point of a sweep) to approach name -> (mean, low, high), three
    1-D arrays of one length K over iterations k = 0..K-1 (NaN entries are left out). One column per panel,
    as in `fig4`: top iterations 0-10, bottom iteration 5 to the end (a note when no curve reaches k = 5).
    An approach has the same colour in every panel.
    """
    require(len(panels) > 0, "fig4_band needs at least one panel, got an empty mapping")
    checked: dict[str, dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    styles: dict[str, int] = {}  # approach -> colour and marker index, the same in every panel
    for panel, curves in panels.items():
        require(len(curves) > 0, f"fig4_band panel {panel!r} has no curves")
        checked[str(panel)] = {}
        for name, triple in curves.items():
            require(len(triple) == 3,
                    f"fig4_band: {panel!r}/{name!r} must be (mean, low, high), got {len(triple)} arrays")
            mean, low, high = (np.asarray(a, dtype=float) for a in triple)
            require(mean.ndim == 1 and mean.size >= 1 and low.shape == mean.shape and high.shape == mean.shape,
                    f"fig4_band: {panel!r}/{name!r} mean, low, high must be non-empty 1-D arrays of one shape, "
                    f"got {mean.shape}, {low.shape}, {high.shape}")
            checked[str(panel)][str(name)] = (mean, low, high)
            styles.setdefault(str(name), len(styles))
    n = len(checked)
    fig = _figure(max(7.5, 4.2 * n), 6.5)
    axes = fig.subplots(2, n, squeeze=False)
    for j, (panel, curves) in enumerate(checked.items()):
        top, bottom = axes[0, j], axes[1, j]
        _band_panel(top, curves, styles, 0, 10)
        top.set_title(textwrap.fill(panel, 38), fontsize="small")  # long grid-point names wrap, never overlap
        if not _band_panel(bottom, curves, styles, 5, None):
            longest = max(c[0].size for c in curves.values())
            _note(bottom, f"no iteration k >= 5 (k = 0..{longest - 1})")
            bottom.set(xticks=[], yticks=[])
        bottom.set_title("from iteration 5 on", fontsize="medium")
        for ax in (top, bottom):
            ax.set(xlabel="iteration k", ylabel=_NORM_LABEL)
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax.grid(True, alpha=0.3)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    # One legend for the figure: an approach has one colour everywhere.
    handles = [Line2D([], [], color=f"C{i % 10}", marker=MARKERS[i % len(MARKERS)], markersize=4,
                      label=f"{name} (mean)") for name, i in styles.items()]
    handles.append(Patch(facecolor="0.5", alpha=0.3, label=band_label))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 6), fontsize="small")
    fig.suptitle(title or f"Mean error norm per iteration, {band_label}")
    return _save(fig, path)


def sweep_overview(panels: Mapping[str, Mapping[str, np.ndarray]],
                   finals: Mapping[str, tuple[Sequence[str], np.ndarray, np.ndarray, np.ndarray]],
                   path: str | os.PathLike, *, key: str, title: str, first: int = 1) -> Path:
    """A sweep of many grid points on one page: what it is about, readable.

    Top, one panel per group of grid points (`panels`: title -> line label -> the mean ||r - x_k||_2 [rad] over
    the seeds for k = 0..K-1, drawn from iteration `first` on, where the curves part), each line a value of the
    swept `key` in a sequential colour map (light to dark along the values). Bottom, across the page, the final
    error norm against `key` (`finals`: series label -> (the values of `key` as tick labels, mean, p5, p95 over
    the seeds), the key's values placed evenly, so 0 and 1e6 both show), one series per group; the error bars
    are the 5-95 % band. Legends sit outside the axes.
    """
    require(len(panels) > 0 and len(finals) > 0, "sweep_overview needs at least one panel and one final series")
    from matplotlib import colormaps

    n = len(panels)
    fig = _figure(max(9.0, 4.6 * n), 8.0)
    grid = fig.add_gridspec(2, n, height_ratios=[1.1, 1.0])
    for j, (panel, curves) in enumerate(panels.items()):
        ax = fig.add_subplot(grid[0, j])
        require(len(curves) > 0, f"sweep_overview panel {panel!r} has no curves")
        cmap = colormaps["viridis"]
        for i, (label, mean) in enumerate(curves.items()):
            mean = np.asarray(mean, dtype=float)
            require(mean.ndim == 1, f"sweep_overview {panel!r}/{label!r}: a 1-D curve, got shape {mean.shape}")
            k = np.arange(mean.size)
            keep = (k >= first) & np.isfinite(mean)
            shade = 0.9 * (1 - i / max(1, len(curves) - 1))  # first value light (0.9), last dark (0)
            ax.plot(k[keep], mean[keep], color=cmap(shade), linewidth=1.4, label=label)
        ax.set(xlabel="iteration k", ylabel=_NORM_LABEL)
        ax.set_title(textwrap.fill(panel, 44), fontsize="small")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
        if j == n - 1:
            _legend_outside(ax, title=key)
    ax = fig.add_subplot(grid[1, :])
    ticks: Sequence[str] = ()
    for i, (label, (values, mean, low, high)) in enumerate(finals.items()):
        mean, low, high = (np.asarray(a, dtype=float) for a in (mean, low, high))
        require(mean.shape == low.shape == high.shape == (len(values),),
                f"sweep_overview final {label!r}: mean, p5, p95 need one entry per value of {key}")
        x = np.arange(len(values)) + 0.06 * (i - (len(finals) - 1) / 2)  # series side by side, never hidden
        ax.errorbar(x, mean, yerr=[mean - low, high - mean], color=f"C{i % 10}", marker=MARKERS[i % len(MARKERS)],
                    markersize=5, capsize=3, linewidth=1.4, label=label)
        if len(values) > len(ticks):
            ticks = values
    ax.set_xticks(range(len(ticks)), list(ticks))
    ax.set(xlabel=key, ylabel="final " + _NORM_LABEL,
           title="final error norm over the seeds: mean and 5-95 % (per seed: mean of its last min(10, K - 1) "
                 "iterations)")
    ax.title.set_fontsize("medium")
    ax.grid(True, alpha=0.3)
    _legend_outside(ax)
    fig.suptitle(title)
    return _save(fig, path)


def transfer_figure(rows: Sequence[Sequence], curves: Mapping[str, Callable[[np.ndarray], np.ndarray]],
                    true_friction: Callable[[np.ndarray], np.ndarray] | None, path: str | os.PathLike, *,
                    v_max: float = 2.0) -> Path:
    """Transfer to unseen motions: grouped bars of ||r - x||_2 [rad] per reference (rows of
    (name, pd_only, ilc_signal, friction_model), the training reference first), beside the learned friction
    curves over the true one."""
    require(len(rows) > 0, "transfer_figure needs at least one row")
    fig = _figure(12.0, 4.8)
    ax, axf = fig.subplots(1, 2, width_ratios=(1.6, 1.0))
    labels = ("PD + FF only", "ILC signal replayed", "friction model at r'")
    x = np.arange(len(rows))
    width = 0.26
    for j, label in enumerate(labels):
        ax.bar(x + (j - 1) * width, [float(r[j + 1]) for r in rows], width, label=label, color=f"C{j}")
    ax.set_xticks(x, [str(r[0]).replace(", ", "\n").replace(" with", "\nwith") for r in rows], fontsize="small")
    ax.set(ylabel=_NORM_LABEL, title="Learned on the first motion, replayed on the others")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small")
    _friction_panel(axf, curves, true_friction, v_max)
    return _save(fig, path)


def joint_errors_figure(results: Mapping[str, LearningResult], path: str | os.PathLike, *,
                     title: str | None = None) -> Path:
    """Per-joint errors of an arm: r_j - x_j [rad] against t [s] in the last trial of each approach (one panel
    per joint), and ||r_j - x_j||_2 per iteration (bottom, one line per joint and approach)."""
    require(len(results) >= 1, "joint_errors_figure needs at least one result")
    first = next(iter(results.values()))
    n = first.episodes[-1].n_joints
    fig = _figure(8.0, 1.4 * n + 2.4)
    axes = fig.subplots(n + 1, 1, sharex=False, gridspec_kw={"height_ratios": [1] * n + [1.6]})
    for c, (name, res) in enumerate(results.items()):
        ep = res.episodes[-1]
        err = ep.as_2d("r") - ep.as_2d("x")
        for j in range(n):
            axes[j].plot(ep.t, 1e3 * err[:, j], color=f"C{c}", lw=0.9, label=f"{name}, k = {res.iterations_done - 1}")
        norms = res.error_norms_per_joint
        for j in range(n):
            axes[n].plot(np.arange(norms.shape[0]), norms[:, j], marker=MARKERS[j % len(MARKERS)], ms=3,
                         color=f"C{j}", ls="-" if c == 0 else "--", label=f"joint {j + 1}" if c == 0 else None)
    for j in range(n):
        axes[j].set(ylabel=f"e{j + 1} [mrad]")
        axes[j].grid(True, alpha=0.3)
        if j < n - 1:
            axes[j].tick_params(labelbottom=False)
    axes[n - 1].set(xlabel="time t [s]")
    axes[0].legend(loc="upper right", fontsize="small")
    axes[0].set_title(title or "Per-joint tracking error r - x (last trial)")
    axes[n].set(xlabel="iteration k", ylabel=r"$\|r_j - x_j\|_2$ [rad]")
    axes[n].xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[n].grid(True, alpha=0.3)
    axes[n].legend(loc="upper right", fontsize="small", ncol=min(n, 6))
    return _save(fig, path)


def tool_path(reference_path: np.ndarray, paths: Mapping[str, np.ndarray], path: str | os.PathLike, *,
              errors: Mapping[str, np.ndarray] | None = None, t: np.ndarray | None = None,
              title: str | None = None) -> Path:
    """The tool path against the reference: x-y, x-z and y-z projections [m] of the reference tool positions
    (N, 3) and of each run's (N, 3), and (with `errors`, each (N,) [m] against `t` [s]) ||p_ref - p|| [mm]."""
    reference_path = np.asarray(reference_path, dtype=float)
    require(reference_path.ndim == 2 and reference_path.shape[1] == 3,
            f"reference_path must have shape (N, 3), got {reference_path.shape}")
    fig = _figure(11.0, 7.0 if errors else 4.0)
    grid = fig.subplots(2 if errors else 1, 3, squeeze=False)
    for ax, (a, b) in zip(grid[0], ((0, 1), (0, 2), (1, 2))):
        ax.plot(reference_path[:, a], reference_path[:, b], color="k", lw=2.0, alpha=0.5, label="reference")
        for c, (name, p) in enumerate(paths.items()):
            p = np.asarray(p, dtype=float)
            ax.plot(p[:, a], p[:, b], color=f"C{c}", lw=0.9, label=name)
        ax.set(xlabel=f"{'xyz'[a]} [m]", ylabel=f"{'xyz'[b]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    grid[0][0].legend(loc="best", fontsize="small")
    grid[0][1].set_title(title or "Tool path: reference and actual")
    if errors:
        gs = grid[1][0].get_gridspec()
        for ax in grid[1]:
            ax.remove()
        ax = fig.add_subplot(gs[1, :])
        for c, (name, e) in enumerate(errors.items()):
            x = t if t is not None else np.arange(len(e))
            ax.plot(x, 1e3 * np.asarray(e), color=f"C{c}", lw=0.9, label=name)
        ax.set(xlabel="time t [s]" if t is not None else "sample", ylabel=r"$\|p_{ref} - p\|$ [mm]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    return _save(fig, path)


def lugre_figure(breakaway: Mapping[str, object], hysteresis: Mapping[str, object], friction,
                 path: str | os.PathLike) -> Path:
    """LuGre friction on each plant (docs/lugre.md): left, the breakaway under a torque ramp (applied torque
    u [N m] against the displacement x [mrad], with f_c and f_s marked); right, the pre-sliding hysteresis
    loop (friction torque tau_F [N m] against x [mrad]) under a small sinusoid. Each mapping is plant name ->
    a trace with arrays `u`, `x`, `v` and `friction` (`mjilc.experiments.crosscheck.Trace`); `friction` is
    the `LuGre` model (its fc and fs are drawn)."""
    require(len(breakaway) > 0 and len(hysteresis) > 0, "lugre_figure needs at least one trace per panel")
    fig = _figure(11.0, 4.4)
    axb, axh = fig.subplots(1, 2)
    styles = ("-", "--", ":", "-.")
    for i, (name, tr) in enumerate(breakaway.items()):
        x = np.asarray(tr.x) * 1e3
        moving = np.flatnonzero(np.abs(np.asarray(tr.v)) > 1e-3)
        stop = x.size  # show the pre-sliding and the start of sliding, up to 2.5 x the breakaway displacement
        if moving.size and x[int(moving[0])] > 0:
            beyond = np.flatnonzero(x > 2.5 * x[int(moving[0])])
            stop = int(beyond[0]) if beyond.size else x.size
        axb.plot(x[:stop], np.asarray(tr.u)[:stop], styles[i % 4], color=f"C{i % 10}", label=str(name))
        if moving.size:
            n = int(moving[0])
            axb.plot(x[n], np.asarray(tr.u)[n], MARKERS[i % len(MARKERS)], color=f"C{i % 10}", markersize=5,
                     fillstyle="none", label=f"{name}: |v| > 1e-3 rad/s")
    for level, label in ((friction.fs, "$f_s$"), (friction.fc, "$f_c$")):
        axb.axhline(level, color="0.5", linewidth=0.8, linestyle=":")
        axb.annotate(label, (0.02, level), xycoords=("axes fraction", "data"), ha="left", va="bottom")
    axb.set(xlabel="displacement x [mrad]", ylabel="applied torque u [N m]",
            title="Breakaway under a torque ramp (pre-sliding, then sliding)")
    for i, (name, tr) in enumerate(hysteresis.items()):
        axh.plot(np.asarray(tr.x) * 1e3, np.asarray(tr.friction), styles[i % 4], color=f"C{i % 10}",
                 label=str(name))
    axh.set(xlabel="displacement x [mrad]", ylabel=r"friction torque $\tau_F$ [N m]",
            title="Pre-sliding hysteresis under a small sinusoid")
    for ax in (axb, axh):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="lower right")
    return _save(fig, path)


def _joint_grid(n: int, panel_width: float, panel_height: float):
    """A figure of one panel per joint, 3 columns at most, and its axes flattened (the spare ones included)."""
    cols = min(3, n)
    rows = -(-n // cols)
    fig = _figure(panel_width * cols, panel_height * rows + 0.4)
    return fig, np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()


def _save_joint_grid(fig, axes, n: int, title: str | None, path: str | os.PathLike) -> Path:
    """A per-joint grid finished: the spare panels hidden, the first panel's legend outside the data, the title."""
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.legend(handles=axes[0].get_legend_handles_labels()[0], loc="outside right upper", fontsize="small")
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def fig4_joints(per_joint: Mapping[str, np.ndarray], path: str | os.PathLike, *, title: str | None = None) -> Path:
    """Fig. 4 per joint of an arm: ||r_j - x_j||_2 [rad] against iteration k, one panel per joint (a grid of
    3 columns), one line per approach; `per_joint[name]` has shape (iterations, n)."""
    require(len(per_joint) > 0, "fig4_joints needs at least one approach")
    arrays = {str(k): np.asarray(v, dtype=float) for k, v in per_joint.items()}
    n = next(iter(arrays.values())).shape[1]
    fig, axes = _joint_grid(n, 4.0, 3.0)
    for j in range(n):
        _norm_panel(axes[j], {name: a[:, j] for name, a in arrays.items()}, 0, None)
        axes[j].set(title=f"joint {j + 1}", xlabel="iteration k", ylabel=r"$\|r_j - x_j\|_2$ [rad]")
        axes[j].xaxis.set_major_locator(MaxNLocator(integer=True))
        axes[j].grid(True, alpha=0.3)
    return _save_joint_grid(fig, axes, n, title, path)


def tool_path_norms_figure(norms: Mapping[str, Mapping[str, np.ndarray]], path: str | os.PathLike, *,
                        title: str | None = None) -> Path:
    """The tool path error over iterations: for each approach, `norms[name]` = {"max_position": (K,) [m],
    "rms_position": (K,) [m]} per iteration k; two panels (max, rms)."""
    require(len(norms) > 0, "tool_path_norms_figure needs at least one approach")
    fig = _figure(8.5, 6.0)
    top, bottom = fig.subplots(2, 1)
    panels = ((top, "max_position", "max ||p_ref - p|| [mm]"), (bottom, "rms_position", "rms ||p_ref - p|| [mm]"))
    for ax, key, label in panels:
        mm = {name: 1e3 * np.asarray(v[key], dtype=float) for name, v in norms.items()}
        _norm_panel(ax, mm, 0, None)
        ax.set(xlabel="iteration k", ylabel=label)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
        if not narrow(np.concatenate([a.ravel() for a in mm.values()])):
            ax.set_yscale("log")  # more than a decade: log; within one, linear (`narrow`)
    _legend_outside(top)
    top.set_title(title or "Tool path error per iteration")
    return _save(fig, path)


def friction_joints(curves: Sequence[Mapping[str, Callable[[np.ndarray], np.ndarray]]],
                      true_friction: Sequence[Callable[[np.ndarray], np.ndarray]], v_max: Sequence[float],
                      path: str | os.PathLike, *, title: str | None = None) -> Path:
    """Learned against true friction torque per joint [N m] over velocity [rad/s]: one panel per joint j with
    `curves[j]` (approach -> callable) and `true_friction[j]` dashed, on [-v_max[j], v_max[j]]."""
    n = len(true_friction)
    require(n >= 1 and len(curves) == n and len(v_max) == n, "friction_joints needs one entry per joint")
    fig, axes = _joint_grid(n, 4.2, 3.2)
    for j in range(n):
        _friction_panel(axes[j], curves[j], true_friction[j], float(v_max[j]))
        axes[j].set_title(f"joint {j + 1}")
    return _save_joint_grid(fig, axes, n, title, path)


# --- the figures of a run, as the one choice of its outputs names them (mjilc.io.run_outputs) ------------

ARM_FIGURES = run_outputs(2).figures[:3]  # former name: the first three figures of a robot of several joints


PER_ITERATION = ("fig4.png", "fig4_joints.png", "tool_path_norms.png")  # a curve over k: nothing to show for k = 0 alone


def figure_names(n_joints: int, learns_friction: bool, iterations: int | None = None) -> list[str]:
    """The figures `experiment_figures` writes, in order, as the one choice of a run's outputs names them
    (`mjilc.io.run_outputs.run_outputs`): for one joint the paper's Fig. 3, 4 and 5 (and friction.png when an
    approach learns friction); for n joints Fig. 4, the per-joint errors, the tool path, Fig. 4 per joint and
    the tool path error per iteration (and friction_joints.png). With `iterations` = 1 (every approach ran one
    trial) the figures over iterations (`PER_ITERATION`) are left out: they would be single dots."""
    chosen = run_outputs(n_joints)
    names = [*chosen.figures, *([chosen.friction_figure] if learns_friction else [])]
    return [n for n in names if n not in PER_ITERATION] if iterations == 1 else names


def iterations_of(results: Mapping[str, "LearningResult"]) -> int:
    """The most iterations any approach of `results` completed (what `figure_names` takes as `iterations`)."""
    return max(r.iterations_done for r in results.values())


def experiment_figures(results: Mapping[str, Mapping[str, "LearningResult"]], plants: Sequence[str], folder: Path,
                       done: Callable[[str], None], *, name: str, reference: "Reference", robot=None,
                       true_friction: Callable | None = None, fig5_pair: tuple[str, str] | None = None,
                       drift: tuple[Mapping[str, Sequence[Mapping[str, float]]], Callable] | None = None) -> None:
    """The figures of `figure_names(n, ...)` into `folder`, calling `done(file name)` after each. results: plant ->
    approach -> LearningResult (the first plant's are drawn, every plant's last tool path); robot: the plant's
    `Robot` of several joints (its tool path), None for the single joint; true_friction: the single joint's
    tau_F(v) [N m]; fig5_pair: the two approaches Fig. 5 compares; drift: (the drifting plant's per-trial records
    of each approach, friction_at(fc, fv)) of a run with [plant.drift], whose friction.png is `drift_friction`."""
    from .outputs import output_path

    if "fig3.png" not in figure_names(reference.n_joints, False):  # the figure choice's: an arm's figures
        _joint_figures(results, plants, folder, done, name=name, reference=reference, robot=robot)
        return
    primary = results[plants[0]]
    fig3(reference, output_path(folder, "fig3.png"))
    done("fig3.png")
    if iterations_of(primary) > 1:
        fig4({k: r.error_norms for k, r in primary.items()}, output_path(folder, "fig4.png"),
             title=f"{name}: {plants[0]} plant")
        done("fig4.png")
    fig5(primary, output_path(folder, "fig5.png"), approaches=fig5_pair)
    done("fig5.png")
    learned = {k: r.friction_model.torque for k, r in primary.items() if r.friction_model is not None}
    if learned:
        if drift is not None and drift[0]:
            drift_friction(learned, drift[0], drift[1], output_path(folder, "friction.png"), title=f"{name}: friction")
        else:
            friction_curves(learned, true_friction, output_path(folder, "friction.png"))
        done("friction.png")


def _joint_figures(results, plants, folder: Path, done, *, name: str, reference: "Reference", robot) -> None:
    """fig4.png, joint_errors.png, tool_path.png (the last trial's tool path of every approach on every plant against the
    reference's), fig4_joints.png, tool_path_norms.png and, when an approach learns friction, friction_joints.png."""
    from ..control.design import tool_path as tool_path_of, tool_path_error
    from .outputs import output_path

    primary = results[plants[0]]
    several = iterations_of(primary) > 1  # else no figure over iterations (`figure_names`)
    if several:
        fig4({k: r.error_norms for k, r in primary.items()}, output_path(folder, "fig4.png"),
             title=f"{name}: {plants[0]} plant")
        done("fig4.png")
    joint_errors_figure(primary, output_path(folder, "joint_errors.png"), title=f"{name}: per-joint error, {plants[0]} plant")
    done("joint_errors.png")
    p_ref = tool_path_of(robot, reference.r)[0]
    paths, errors = {}, {}
    for plant, res in results.items():
        for k, r in res.items():
            ep = r.episodes[-1]
            label = f"{plant} {k} k = {r.iterations_done - 1}"
            paths[label] = tool_path_of(robot, ep.x)[0]
            errors[label] = tool_path_error(robot, ep.r, ep.x).position
    tool_path(p_ref, paths, output_path(folder, "tool_path.png"), errors=errors, t=reference.t, title=f"{name}: tool path")
    done("tool_path.png")
    if several:
        fig4_joints({k: r.error_norms_per_joint for k, r in primary.items()}, output_path(folder, "fig4_joints.png"),
                      title=f"{name}: per-joint error norm, {plants[0]} plant")
        done("fig4_joints.png")
        tp = {}
        for k, r in primary.items():
            s = [tool_path_error(robot, ep.r, ep.x) for ep in r.episodes]
            tp[k] = {"max_position": np.array([e.max_position for e in s]),
                     "rms_position": np.array([e.rms_position for e in s])}
        tool_path_norms_figure(tp, output_path(folder, "tool_path_norms.png"),
                            title=f"{name}: tool path error, {plants[0]} plant")
        done("tool_path_norms.png")
    learned = {k: r.friction_model for k, r in primary.items() if r.friction_model is not None}
    if learned:
        curves = [{k: m[j].torque for k, m in learned.items()} for j in range(robot.n_joints)]
        true = [law.torque for law in robot.friction]
        vmax = 1.1 * np.abs(reference.velocity).max(axis=0)
        friction_joints(curves, true, vmax, output_path(folder, "friction_joints.png"),
                          title=f"{name}: learned (solid) and true (dashed) friction per joint")
        done("friction_joints.png")


__all__ = ["ARM_FIGURES", "DPI", "MARKERS", "PER_ITERATION", "iterations_of", "narrow", "fig4_joints", "friction_joints", "joint_errors_figure", "tool_path_norms_figure",
           "convergence_plot", "drift_friction", "experiment_figures", "fig3", "fig4", "fig4_band", "fig5", "figure_names", "friction_curves", "lugre_figure", "tool_path",
           "sweep_overview", "transfer_figure"]
