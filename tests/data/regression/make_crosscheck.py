#!/usr/bin/env python3
"""Record the rows of `mjilc crosscheck`, `mjilc crosscheck --robot puma560` and `--robot two_link` as JSON.

    python tests/data/regression/make_crosscheck.py            # (re)write crosscheck_{joint,puma560,two_link}.json
    python tests/data/regression/make_crosscheck.py --compare  # compare a fresh run with the files; list what moved

The files in this folder were written from main at 31069ec, before the one-robot refactor changed anything: they are
the reference that tests/test_crosscheck_regression.py holds the crosscheck to. Each row keeps its name, gap,
tolerance, pass/fail and detail text; gaps and tolerances are written by `json` as the shortest repr, so they
read back bit for bit. The detail text carries wall times (e.g. "episode 220 ms") and is not compared.

"As before" (`compare`): the same rows in the same order, the same pass/fail, and every gap and tolerance
within `bound(row)` of the recorded one: |new - old| <= 1e-12 |old| + floor. The refactor lets the one-at-a-time
path move by rounding, <= 1e-12 relative of the trajectories (docs/architecture.md); the floor turns that into the row's own unit
(the derivations are beside `bound`).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RUNS = {"joint": None, "puma560": "puma560", "two_link": "two_link"}  # file suffix -> --robot
REL = 1e-12  # the allowed move of a result by rounding (docs/architecture.md)


def run(robot: str | None) -> list[dict]:
    """The rows exactly as `mjilc crosscheck [--robot robot]` computes them (default timestep, no figure)."""
    from mjilc.plants.mujoco import DEFAULT_TIMESTEP

    if robot is None:
        from mjilc.experiments.crosscheck import run_crosscheck
        from mjilc.model.joint import JointParams

        cases = run_crosscheck(JointParams(), DEFAULT_TIMESTEP)
    else:
        from mjilc.experiments.crosscheck import run_crosscheck_robot

        cases = run_crosscheck_robot(robot, DEFAULT_TIMESTEP)
    return [{"name": c.name, "gap": float(c.gap), "tolerance": float(c.tolerance), "passed": bool(c.passed),
             "detail": c.detail} for c in cases]


def versions() -> dict:
    import mujoco
    import numpy
    import scipy

    out = {"mujoco": mujoco.__version__, "numpy": numpy.__version__, "scipy": scipy.__version__}
    try:
        import pinocchio

        out["pinocchio"] = pinocchio.__version__
    except ImportError:
        pass
    return out


def _gaps_in(detail: str) -> list[float]:
    """The gaps a detail text quotes: "dt/2 gap 6.60e-06 rad" or "gaps as dt halves: 7.93e-05, 3.97e-05"."""
    m = re.search(r"gaps? (?:as dt halves: )?((?:[-+0-9.]+e[-+]\d+(?:, )?)+)", detail)
    return [float(x) for x in m.group(1).split(", ")] if m else []


def bound(rows: list[dict], i: int) -> float:
    """The allowed |new - old| of row i's gap.

    Default floor 1e-11: a gap is max |a - b| (or a norm ratio of order 1) over signals of at most ~4 rad / 1.2 m
    / 1 (relative); each side moving by <= 1e-12 of itself moves the gap by <= 2 x 4 x 1e-12 <= 1e-11.
    "observed order" rows: p = log2(g_k / g_k+1) moves by <= (1/ln 2) sum_k dg_k / g_k, each dg_k <= 1e-11 and
    each g_k in up to two ratios, over the gaps of the preceding row (its gap and the ones its detail quotes).
    "/ span" rows: the 1e-11 floor divided by the span [rad] the detail quotes ("span 0.360 mrad").
    The holding torque in half-units of six quoted digits: |g_i| / half-unit_i < 2e6, so 1e-12 x 2e6.
    """
    row = rows[i]
    floor = 1e-11
    if "observed order" in row["name"] and i > 0:
        prev = rows[i - 1]
        gaps = [g for g in [prev["gap"], *_gaps_in(prev["detail"])] if g > 0]
        floor = sum(2 * 1e-11 / g for g in gaps) / math.log(2) if gaps else floor
    elif "/ span" in row["name"]:
        m = re.search(r"span ([0-9.]+) mrad", row["detail"])
        floor = 1e-11 / (float(m.group(1)) * 1e-3) if m else floor
    elif "half-units" in row["name"]:
        floor = REL * 2e6
    return REL * abs(row["gap"]) + floor


def compare(old: list[dict], new: list[dict]) -> tuple[list[str], list[str]]:
    """(failures, moved): why `new` is not "as before" `old` (empty if it is), and every row whose gap or
    tolerance is not bit-identical, with the move, relative to the recorded value."""
    if [r["name"] for r in old] != [r["name"] for r in new]:
        return [f"rows differ: recorded {[r['name'] for r in old]}, now {[r['name'] for r in new]}"], []
    failures, moved = [], []
    for i, (a, b) in enumerate(zip(old, new)):
        if a["passed"] != b["passed"]:
            failures.append(f"{a['name']}: passed {a['passed']} -> {b['passed']}")
        for key in ("gap", "tolerance"):
            d = abs(b[key] - a[key])
            if d == 0:
                continue
            lim = bound(old, i) if key == "gap" else REL * abs(a[key]) + 1e-11
            rel = d / abs(a[key]) if a[key] else math.inf
            line = f"{a['name']}: {key} {a[key]!r} -> {b[key]!r} (|d| = {d:.2e}, relative {rel:.2e}, bound {lim:.2e})"
            moved.append(line)
            if d > lim:
                failures.append(line)
    return failures, moved


def path(suffix: str) -> Path:
    return HERE / f"crosscheck_{suffix}.json"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--compare", action="store_true", help="compare a fresh run with the files instead of writing")
    p.add_argument("--source", default="", help="what the record is made from, e.g. 'main 31069ec'")
    args = p.parse_args(argv)
    status = 0
    for suffix, robot in RUNS.items():
        command = "mjilc crosscheck" + (f" --robot {robot}" if robot else "")
        rows = run(robot)
        if args.compare:
            record = json.loads(path(suffix).read_text())
            failures, moved = compare(record["cases"], rows)
            print(f"{command}: {len(rows)} rows, {len(moved)} moved, {len(failures)} beyond the bound")
            for line in moved:
                print("  moved:", line)
            for line in failures:
                print("  FAIL:", line)
            status |= bool(failures)
        else:
            path(suffix).write_text(json.dumps({"command": command, "source": args.source, "versions": versions(),
                                                "cases": rows}, indent=1) + "\n")
            print(f"wrote {path(suffix)} ({len(rows)} rows)")
    return status


if __name__ == "__main__":
    sys.exit(main())
