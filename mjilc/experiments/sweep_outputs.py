"""Sweep outputs: sweep.csv, sweep_summary.csv (statistics over the seeds), fig4_band.png and the summary of
sweep.json, all from the gathered task results in task order (format: `mjilc.experiments.sweep`)."""

from __future__ import annotations

import math
import textwrap
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.criteria import FINAL_DEFINITION, final_norm, final_window
from ..io.outputs import write_csv
from ..io.schema import SCHEMA
from .runner import versions
from .sweep_plan import QUICK_RULE, SEED_RULE, SweepPlan, show_value


FIGURE_PANELS = 4  # fig4_band.png draws up to 4 grid points as Fig. 4 columns; more as `overview_figure`
OUTPUT_FILES = ("sweep.csv", "sweep_summary.csv", "fig4_band.png", "sweep.json")


# ------------------------------------------------------------------------------------------------ outputs

def _cell(value: Any) -> Any:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    return value


def _rows(plan: SweepPlan, results: Sequence[dict[str, Any] | None]) -> list[list[Any]]:
    rows = []
    for task, res in zip(plan.tasks, results):
        if res is None:
            continue
        cells = [_cell(v) for _, v in plan.points[task.grid_index].values]
        for name, norms in res["norms"].items():
            rows += [[task.grid_index, *cells, task.seed, name, k, v] for k, v in enumerate(norms)]
    return rows


def write_sweep_csv(folder: Path, plan: SweepPlan, results: Sequence[dict[str, Any] | None]) -> None:
    header = ["grid_index", *plan.keys, "seed", "approach", "iteration", "error_norm"]
    write_csv(folder / "sweep.csv", header, _rows(plan, results))


def seed_statistics(values: Sequence[float]) -> dict[str, float]:
    """n, mean, std (ddof = 1; NaN when n = 1), p5 and p95 (numpy.percentile, linear) of `values`."""
    a = np.asarray(values, dtype=float)
    return {"n": int(a.size), "mean": float(np.mean(a)),
            "std": float(np.std(a, ddof=1)) if a.size >= 2 else math.nan,
            "p5": float(np.percentile(a, 5)), "p95": float(np.percentile(a, 95))}


def grid_summaries(plan: SweepPlan, results: Sequence[dict[str, Any] | None]) -> dict[int, dict[str, list[dict]]]:
    """grid_index -> approach -> [statistics over the seeds at iteration k, for k = 0..]."""
    out: dict[int, dict[str, list[dict]]] = {}
    for point in plan.points:
        runs = [r for t, r in zip(plan.tasks, results) if t.grid_index == point.index and r is not None]
        per: dict[str, list[dict]] = {}
        for name in (runs[0]["norms"] if runs else {}):
            curves = [r["norms"][name] for r in runs]
            per[name] = [seed_statistics([c[k] for c in curves if len(c) > k]) for k in range(max(map(len, curves)))]
        out[point.index] = per
    return out


def final_statistics(plan: SweepPlan, results: Sequence[dict[str, Any] | None],
                     grid_index: int) -> dict[str, dict[str, Any]]:
    """approach -> statistics over the seeds of each seed's `final_norm` (the mean over its last min(10, K - 1)
    iterations, the one "final" of every command: `mjilc.analysis.criteria.FINAL_DEFINITION`) at one grid
    point, with "iterations": [first, last] of that window (of the longest run; a diverged seed, stopped early,
    averages its own last iterations)."""
    runs = [r for t, r in zip(plan.tasks, results) if t.grid_index == grid_index and r is not None]
    out: dict[str, dict[str, Any]] = {}
    for name in (runs[0]["norms"] if runs else {}):
        curves = [r["norms"][name] for r in runs]
        first, last = final_window(max(map(len, curves)))
        out[name] = {"iterations": [first, last], **seed_statistics([final_norm(c) for c in curves])}
    return out


def write_summary_csv(folder: Path, plan: SweepPlan, summaries: dict[int, dict[str, list[dict]]]) -> None:
    header = ["grid_index", *plan.keys, "approach", "iteration", "n", "mean", "std", "p5", "p95"]
    rows = []
    for point in plan.points:
        cells = [_cell(v) for _, v in point.values]
        for name, stats in summaries[point.index].items():
            rows += [[point.index, *cells, name, k, s["n"], s["mean"], s["std"], s["p5"], s["p95"]]
                     for k, s in enumerate(stats)]
    write_csv(folder / "sweep_summary.csv", header, rows)


def write_sweep_figure(folder: Path, plan: SweepPlan, summaries: dict[int, dict[str, list[dict]]],
                       results: Sequence[dict[str, Any] | None] | None = None) -> None:
    """fig4_band.png: Fig. 4 with the seeds' 5-95 % band, one column per grid point, for up to `FIGURE_PANELS`
    points; a larger grid with `results` is drawn as `overview_figure` (every grid point, what the sweep is
    about); without `results` they are read back from the sweep.csv just written (`read_sweep_csv`)."""
    from ..io import plots

    if len(plan.points) > FIGURE_PANELS and plan.keys:
        overview_figure(folder, plan, summaries, read_sweep_csv(folder, plan) if results is None else results)
        return
    panels = {}
    for point in plan.points[:FIGURE_PANELS]:
        panels[f"grid point {point.index}: {point.describe(units=True)}"] = {
            name: tuple(np.array([s[q] for s in stats]) for q in ("mean", "p5", "p95"))
            for name, stats in summaries[point.index].items()}
    shown = "" if len(plan.points) <= FIGURE_PANELS else f" (grid points 0-{FIGURE_PANELS - 1} of {len(plan.points)})"
    plots.fig4_band(panels, folder / "fig4_band.png", band_label="5-95 % over seeds",
                    title=f"{plan.name}: error norm, mean over {len(plan.seeds)} seeds{shown}")


def _short(value: Any) -> str:
    """A grid value for a figure: numbers in %g (1e+06, not 1000000.0), the rest as `show_value`."""
    if isinstance(value, float):
        return f"{value:g}"
    return show_value(value)


def _unit(key: str) -> str:
    """" N m" for a dotted key with a unit in the schema ("plant.drift.fc_end"), "" otherwise."""
    table, _, name = key.rpartition(".")
    unit = SCHEMA.get(table, {}).get(name)
    return f" {unit.unit}" if unit is not None and unit.unit else ""


def read_sweep_csv(folder: Path, plan: SweepPlan) -> list[dict[str, Any] | None]:
    """The task results of `plan` as sweep.csv in `folder` holds them, in task order: {"norms": approach ->
    [||r - x_k||_2 for k = 0..]} per finished task, None for a task without rows (the numbers round-trip: the
    CSV holds each float's repr)."""
    import csv

    by_task: dict[tuple[int, int], dict[str, list[float]]] = {}
    with open(folder / "sweep.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            norms = by_task.setdefault((int(row["grid_index"]), int(row["seed"])), {})
            norms.setdefault(row["approach"], []).append(float(row["error_norm"]))
    return [{"norms": by_task[(t.grid_index, t.seed)]} if (t.grid_index, t.seed) in by_task else None
            for t in plan.tasks]


def overview_figure(folder: Path, plan: SweepPlan, summaries: dict[int, dict[str, list[dict]]],
                    results: Sequence[dict[str, Any] | None]) -> None:
    """fig4_band.png of a grid of more than `FIGURE_PANELS` points (`mjilc.io.plots.sweep_overview`): the swept
    key is the grid's last; the grid points that share the other keys' values form a group, one panel of mean
    error norms per group and approach (a line per value of the swept key), and one series of the final error
    norm (`final_statistics`) against the swept key per group and approach."""
    from ..io import plots

    key = plan.keys[-1]
    groups: dict[tuple, list] = {}
    for point in plan.points:
        others = tuple((k, v) for k, v in point.values if k != key)
        groups.setdefault(others, []).append(point)
    approaches = list(dict.fromkeys(name for p in plan.points for name in summaries[p.index]))
    panels: dict[str, dict[str, np.ndarray]] = {}
    finals: dict[str, tuple[list[str], np.ndarray, np.ndarray, np.ndarray]] = {}
    for others, points in groups.items():
        where = ", ".join(f"{k} = {_short(v)}{_unit(k)}" for k, v in others) or "every grid point"
        for name in approaches:
            label = where if len(approaches) == 1 else f"{name}: {where}"
            panels[label] = {_short(dict(p.values)[key]): np.array([s["mean"] for s in summaries[p.index][name]])
                             for p in points if name in summaries[p.index]}
            stats = [final_statistics(plan, results, p.index).get(name) for p in points]
            kept = [(p, st) for p, st in zip(points, stats) if st is not None]
            finals[label] = ([_short(dict(p.values)[key]) for p, _ in kept],
                             *(np.array([st[q] for _, st in kept]) for q in ("mean", "p5", "p95")))
    who = approaches[0] if len(approaches) == 1 else ", ".join(approaches)
    title = (f"{plan.name}: {who}, {len(plan.points)} grid points x {len(plan.seeds)} seeds; swept {key}"
             f"{_unit(key)}, mean error norm over the seeds")
    plots.sweep_overview(panels, finals, folder / "fig4_band.png", key=f"{key}{_unit(key)}", title=textwrap.fill(title, 110))


def sweep_summary(plan: SweepPlan, results: Sequence[dict[str, Any] | None], execution: dict[str, Any], status: str,
             message: str, failure: dict[str, Any] | None, start: float,
             summaries: dict[int, dict[str, list[dict]]] | None = None) -> dict[str, Any]:
    finished = [(t, r) for t, r in zip(plan.tasks, results) if r is not None]
    diverged = [{"task": t.index, "grid_index": t.grid_index, "seed": t.seed, "message": r["message"]}
                for t, r in finished if r["status"] == "diverged"]
    worker_versions = []
    for _, r in finished:
        if r["versions"] not in worker_versions:
            worker_versions.append(r["versions"])
    points = []
    for p in plan.points:
        entry: dict[str, Any] = {"grid_index": p.index, "values": dict(p.values), "iterations": p.iterations,
                                 "approaches": list(p.approaches),
                                 "tasks_finished": sum(t.grid_index == p.index for t, _ in finished)}
        if summaries is not None:
            entry["final"] = final_statistics(plan, results, p.index)
        points.append(entry)
    summary: dict[str, Any] = {
        "status": status, "message": message, "file": str(plan.path), "name": plan.name,
        "quick": plan.quick, **({"quick_rule": QUICK_RULE} if plan.quick else {}),
        "grid": plan.grid, "seeds": list(plan.seeds), "seed_rule": SEED_RULE,
        "points": points, "execution": execution,
        "counts": {"grid_points": len(plan.points), "seeds": len(plan.seeds), "tasks": len(plan.tasks),
                   "finished": len(finished), "diverged": len(diverged), "failed": 0 if failure is None else 1,
                   "unfinished": len(plan.tasks) - len(finished) - (0 if failure is None else 1)},
        "diverged": diverged, "failure": failure,
        "statistics": "per grid point, approach and iteration over the seeds: mean, std (ddof = 1), "
                      "p5 and p95 (numpy.percentile, linear)",
        "final_definition": f"per seed: {FINAL_DEFINITION}; then its statistics over the seeds",
        "base_config": plan.base_config, "versions": versions(), "worker_versions": worker_versions,
        "wall_time_s": time.perf_counter() - start,
    }
    if len(worker_versions) > 1:
        summary["warning"] = "tasks ran with different package versions; results may not be byte-identical"
    return summary


def format_summary(summary: dict[str, Any]) -> str:
    """The table the CLI prints: per grid point, the final error norm (`final_statistics`) over the seeds."""
    ex, c = summary["execution"], summary["counts"]
    how = {"serial": "serial", "processes": f"{ex['workers']} processes", "dask": f"dask at {ex['scheduler']}"}
    head = (f"sweep {summary['name']}: {c['grid_points']} grid points x {c['seeds']} seeds = {c['tasks']} tasks "
            f"({how[ex['mode']]}), {summary['wall_time_s']:.1f} s")
    lines = [head]
    if c["diverged"]:
        lines.append(f"{c['diverged']} tasks diverged (stopped early); see sweep.json")
    lines.append("final ||r - x_k||_2 [rad] (per seed the mean over its last min(10, K - 1) iterations k), over the "
                 "seeds: mean (std) [p5, p95]")
    for p in summary["points"]:
        desc = ", ".join(f"{k} = {show_value(v)}" for k, v in p["values"].items()) or "the file as written"
        lines.append(f"grid point {p['grid_index']}: {desc}")
        for name, s in p.get("final", {}).items():
            std = f"{s['std']:.4f}" if s["std"] is not None and math.isfinite(s["std"]) else "-"
            first, last = s["iterations"]
            ks = f"{first}-{last}" if last > first else f"{last}"
            lines.append(f"  {name:<12} k={ks:<5} {s['mean']:.4f} ({std}) [{s['p5']:.4f}, {s['p95']:.4f}]")
    return "\n".join(lines)


__all__ = ["FIGURE_PANELS", "OUTPUT_FILES", "final_statistics", "format_summary", "overview_figure", "read_sweep_csv", "grid_summaries", "seed_statistics", "sweep_summary",
           "write_summary_csv", "write_sweep_csv", "write_sweep_figure"]
