"""Sweep files, planned: a sweep file (an experiment file plus ``[sweep]``, format in `mjilc.experiments.sweep`) read
and validated into a `SweepPlan`: its grid points (each a built Experiment) and its tasks (grid point, seed).
Nothing is simulated here."""

from __future__ import annotations

import copy
import difflib
import itertools
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..io.config import PAPER_APPROACHES, SCHEMA, approach_keys, build, check_value
from ..errors import ConfigError

QUICK_SEEDS = 2
QUICK_VALUES = 2
QUICK_ITERATIONS = 3
QUICK_RULE = (f"first {QUICK_SEEDS} seeds, first {QUICK_VALUES} values of every grid key, "
              f"iterations = min(experiment.iterations, {QUICK_ITERATIONS})")
SEED_RULE = ("task (grid point g, seed s) runs grid point g's experiment with experiment.seed = s: the noise of "
             "its trial k is numpy.random.default_rng((s, k)), the same at every grid point and for every approach")
SWEEP_KEYS = ("seeds", "seed_count", "grid")
# Bounds on a sweep's size, checked before any list of seeds, grid points or tasks is made (`sweep.seed_count =
# 1e9` made a list of 10^9 seeds and the kernel killed the process): every task is at least one trial, so at
# most `limits.MAX_TRIALS` = 10^6 tasks; every grid point is built and validated before the first task (~10-35
# ms each, measured), so at most 10^4 of them (minutes of checks).
MAX_TASKS = 10**6
MAX_GRID_POINTS = 10**4
_NOT_GRID = {"experiment.seed": "list the seeds in sweep.seeds or give sweep.seed_count instead",
             "outputs": "a sweep writes sweep.csv, sweep_summary.csv, fig4_band.png and sweep.json; remove it"}


class SweepError(RuntimeError):
    """A sweep task raised (not bad input: the input was validated). The message is one line naming the
    grid point and seed; the finished tasks are in sweep.csv and sweep.json says "failed"."""


@dataclass(frozen=True)
class GridPoint:
    """One grid point: `values` = ((dotted key, value as validated), ...) in grid-key order; `raw` the experiment
    file with those values applied (what the tasks build); `iterations` and `approaches` of its Experiment."""

    index: int
    values: tuple[tuple[str, Any], ...]
    raw: dict[str, Any]
    iterations: int
    approaches: tuple[str, ...]

    def describe(self, *, units: bool = False) -> str:
        """ "noise.variance = 2.5e-05" (with units: "... rad^2"); "the file as written" without a grid."""
        text = ", ".join(f"{k} = {show_value(v)}{_unit(k) if units else ''}" for k, v in self.values)
        return text or "the file as written"


@dataclass(frozen=True)
class Task:
    """One (grid point, seed): small and picklable, built into an Experiment inside the worker (`run_task`)."""

    index: int
    grid_index: int
    seed_index: int
    seed: int
    raw: dict[str, Any]
    base: str | None


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: the grid points, the seeds and the tasks (grid point major, then seed index)."""

    path: Path
    name: str
    keys: tuple[str, ...]
    grid: dict[str, list[Any]]
    seeds: tuple[int, ...]
    points: tuple[GridPoint, ...]
    tasks: tuple[Task, ...]
    quick: bool
    base_config: dict[str, Any]


# --------------------------------------------------------------------------------------------- the sweep file

def show_value(value: Any) -> str:
    if value is None:
        return '"none"'
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def _unit(key: str) -> str:
    table, _, name = key.rpartition(".")
    unit = SCHEMA[table][name].unit
    return f" {unit}" if unit else ""


def _dotted_keys() -> list[str]:
    return [f"{table}.{key}" for table, keys in SCHEMA.items() for key in keys]


def _flatten(table: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """`"noise.variance" = [...]` and `noise.variance = [...]` (a nested table in TOML) name the same key."""
    out: list[tuple[str, Any]] = []
    for name, value in table.items():
        if isinstance(value, dict):
            out += _flatten(value, f"{prefix}{name}.")
        else:
            out.append((f"{prefix}{name}", value))
    return out


def _grid_key(key: str):
    where = f'sweep.grid."{key}"'
    table, _, name = key.rpartition(".")
    blocked = _NOT_GRID.get(key) or _NOT_GRID.get(table)
    if blocked:
        raise ConfigError(f"{where} cannot be a grid key: {blocked}")
    if table in SCHEMA and name in SCHEMA[table]:
        return SCHEMA[table][name]
    close = difflib.get_close_matches(key, _dotted_keys(), n=1, cutoff=0.6)
    hint = f"; did you mean \"{close[0]}\"?" if close else \
        '; use a dotted experiment key such as "noise.variance", "controller.kp" or "plant.fc" (README schema)'
    raise ConfigError(f"unknown sweep.grid key \"{key}\"{hint}")


def _grid(raw: Any) -> dict[str, tuple[list[Any], list[Any]]]:
    """Dotted key -> (values as written, values as validated)."""
    if not isinstance(raw, dict):
        raise ConfigError(f"sweep.grid must be a table ([sweep.grid]) of key = [values], got {show_value(raw)}")
    out: dict[str, tuple[list[Any], list[Any]]] = {}
    for key, values in _flatten(raw):
        spec = _grid_key(key)
        where = f'sweep.grid."{key}"'
        if not isinstance(values, list):
            raise ConfigError(f"{where} = {show_value(values)} must be a list of values, e.g. [{show_value(values)}]")
        if not values:
            raise ConfigError(f"{where} = [] is empty; list at least one value")
        checked = [check_value(where, spec, v) for v in values]
        for i, v in enumerate(checked):
            if v in checked[:i]:
                raise ConfigError(f"{where} lists {show_value(v)} twice; each grid value once")
        out[key] = (values, checked)
    return out


def _seeds(sweep: dict[str, Any], default: int) -> list[int]:
    if "seeds" in sweep and "seed_count" in sweep:
        raise ConfigError("sweep.seeds and sweep.seed_count are both given; keep one (seed_count = n means "
                          "seeds 0..n-1)")
    if "seed_count" in sweep:
        n = sweep["seed_count"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"sweep.seed_count = {show_value(n)} must be an integer >= 1 (seeds 0..seed_count-1)")
        if n > MAX_TASKS:
            raise ConfigError(f"sweep.seed_count = {n} is above the bound of {MAX_TASKS} tasks (each one at least a "
                              "trial); lower it")
        return list(range(n))
    if "seeds" in sweep:
        seeds = sweep["seeds"]
        if not isinstance(seeds, list) or not seeds:
            raise ConfigError(f"sweep.seeds = {show_value(seeds)} must be a non-empty list of integers >= 0, e.g. [0, 1, 2]")
        for s in seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ConfigError(f"sweep.seeds contains {show_value(s)}; every seed must be an integer >= 0")
        dup = sorted({s for s in seeds if seeds.count(s) > 1})
        if dup:
            raise ConfigError(f"sweep.seeds lists {dup[0]} {seeds.count(dup[0])} times; each seed once")
        return list(seeds)
    return [default]


def _uses(a: dict[str, Any], name: str) -> bool:
    kind = a.get("kind", SCHEMA["approach"]["kind"].default)
    basis = a.get("basis", SCHEMA["approach"]["basis"].default)
    try:
        return name in approach_keys(kind, basis) and name not in ("name", "kind")
    except KeyError:  # an unknown kind: build() reports it with the approach's path
        return True


def _apply(raw: dict[str, Any], key: str, value: Any) -> None:
    """Set dotted `key` to `value` in a raw experiment dict (validated afterwards by `build`)."""
    table, _, name = key.rpartition(".")
    if table == "approach":
        approaches = raw.get("approach", [dict(a) for a in PAPER_APPROACHES])
        if isinstance(approaches, list):
            # the key goes to the approaches that use it (README: sweeps); an error only if none does
            users = [isinstance(a, dict) and _uses(a, name) for a in approaches]
            if not any(users):
                kinds = sorted({str(a.get("kind", "conventional")) for a in approaches if isinstance(a, dict)})
                raise ConfigError(f'sweep.grid."{key}": no approach uses {name!r} (the approaches are of kind '
                                  f"{', '.join(kinds)}); grid a key they use")
            raw["approach"] = [{**a, name: value} if use else a for a, use in zip(approaches, users)]
        return
    node = raw
    for part in table.split("."):  # "plant.mujoco" is the table [plant.mujoco], nested in [plant]
        node = node.setdefault(part, {}) if isinstance(node, dict) else None
    if isinstance(node, dict):
        node[name] = value


def _with_iterations(raw: dict[str, Any], iterations: int) -> dict[str, Any]:
    raw = copy.deepcopy(raw)
    raw.setdefault("experiment", {})["iterations"] = iterations
    return raw


def read_sweep_file(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"sweep file {str(path)!r} cannot be read: {exc.strerror}; check the path") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path.name}: malformed TOML: {exc}") from None


def load_sweep(path: str | Path, *, quick: bool = False) -> SweepPlan:
    """Read and validate a sweep file (see the module docstring) into a `SweepPlan`; simulates nothing.

    Raises `ConfigError` (one line: key, value, fix) for any bad input, including a grid point whose
    Experiment does not build."""
    path = Path(path)
    raw = read_sweep_file(path)
    if "sweep" not in raw:
        raise ConfigError(f"{path.name} has no [sweep] table; add one with seeds = [...] or seed_count = n "
                          "(and optionally [sweep.grid])")
    sweep = raw.pop("sweep")
    if not isinstance(sweep, dict):
        raise ConfigError(f"sweep must be a table ([sweep]), got {show_value(sweep)}")
    for name in sweep:
        if name not in SWEEP_KEYS:
            close = difflib.get_close_matches(name, SWEEP_KEYS, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else f"; known keys: {', '.join(SWEEP_KEYS)}"
            raise ConfigError(f"unknown key sweep.{name}{hint}")
    base = path.resolve().parent
    exp = build(raw, base=base)  # the file without [sweep] must be a valid experiment by itself
    seeds = _seeds(sweep, exp.seed)
    grid = _grid(sweep.get("grid", {}))
    if quick:
        seeds = seeds[:QUICK_SEEDS]
        grid = {k: (w[:QUICK_VALUES], c[:QUICK_VALUES]) for k, (w, c) in grid.items()}
    n_points = 1
    for w, _ in grid.values():
        n_points *= len(w)
    sizes = " x ".join(f"{len(w)} ({k})" for k, (w, _) in grid.items())
    if n_points > MAX_GRID_POINTS:
        raise ConfigError(f"sweep.grid has {n_points} points ({sizes}), above the bound of {MAX_GRID_POINTS} "
                          "(each is checked before the first task); give fewer values")
    if n_points * len(seeds) > MAX_TASKS:
        raise ConfigError(f"this sweep has {n_points * len(seeds)} tasks ({n_points} grid points x {len(seeds)} "
                          f"seeds), above the bound of {MAX_TASKS} tasks; give fewer seeds or grid values")
    keys = tuple(grid)
    points = []
    combos = zip(itertools.product(*(w for w, _ in grid.values())), itertools.product(*(c for _, c in grid.values())))
    for g, (written, checked) in enumerate(combos):
        point_raw = copy.deepcopy(raw)
        for key, value in zip(keys, written):
            _apply(point_raw, key, value)
        values = tuple(zip(keys, checked))
        try:
            point = build(point_raw, base=base)
            if quick and point.iterations > QUICK_ITERATIONS:
                point_raw = _with_iterations(point_raw, QUICK_ITERATIONS)
                point = build(point_raw, base=base)
        except ConfigError as exc:
            desc = ", ".join(f"{k} = {show_value(v)}" for k, v in values)
            raise ConfigError(f"sweep.grid point {g} ({desc}): {exc}") from None
        points.append(GridPoint(g, values, point_raw, point.iterations, tuple(a.name for a in point.approaches)))
    tasks = tuple(Task(p.index * len(seeds) + j, p.index, j, s, p.raw, str(base))
                  for p in points for j, s in enumerate(seeds))
    return SweepPlan(path=path, name=exp.name, keys=keys, grid={k: c for k, (_, c) in grid.items()},
                     seeds=tuple(seeds), points=tuple(points), tasks=tasks, quick=quick, base_config=exp.config)


__all__ = ["GridPoint", "MAX_GRID_POINTS", "MAX_TASKS", "QUICK_ITERATIONS", "QUICK_RULE", "QUICK_SEEDS", "QUICK_VALUES", "SEED_RULE", "SWEEP_KEYS",
           "SweepError", "SweepPlan", "Task", "load_sweep", "read_sweep_file", "show_value"]
