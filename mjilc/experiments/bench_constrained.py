"""Bench of the constrained ILC: one iteration's QP solve time at N = 400 and N = 4,000 (docs/constrained.md).

The problem is the paper joint's (J = 0.0094 kg m^2, f_c = 0.2 N m, f_v = 0.01 N m s/rad, T = 0.01 s, the PD of
eq. 31 with eq. 32's feed-forward, reference injection), the paper's cosine reference over N T seconds, the drive
clipped at `U_MAX` (`ClippedPlant` around the exact `AnalyticJoint`, no noise), weights q = 1, r2 = 10 and the
bounds |u| <= `U_MAX` on the total input and |u'| <= `DU_MAX` on its rate (both active). `iteration_data` runs `ITERATIONS` constrained iterations and keeps
each one's QP; the bench then times, for each N, one iteration's `update` (the solver data update and the
solve; the setup once before) as the minimum over `repeats` on the last iteration's QP, and the one-off setup.
The 1-minute load average before and after is reported beside it: the figures are machine facts.

    python -m mjilc.experiments.bench_constrained [--repeats 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from typing import Any

import numpy as np

from ..errors import require
from ..learning.constrained import ConstrainedILC
from ..control.loop import run_episode
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..plants.analytic import AnalyticJoint
from ..control.reference import paper

__all__ = ["ClippedPlant", "DU_MAX", "ITERATIONS", "U_MAX", "bench_constrained", "iteration_data", "main"]

U_MAX = 0.3  # [N m]: below the ~0.39 N m the paper joint's first trial asks for, above the 0.25 it needs
DU_MAX = 5.0  # [N m/s]: active at ~40 samples of each iteration's prediction (tests/test_ilc_constrained.py)
ITERATIONS = 4


class ClippedPlant:
    """A single-joint plant whose drive clips the torque to [-u_max, u_max] [N m] before it acts (a saturating
    drive). Everything else is the wrapped plant's."""

    def __init__(self, plant: Any, u_max: float) -> None:
        require(u_max > 0, f"u_max must be > 0, got {u_max!r} N m")
        self.plant, self.u_max = plant, float(u_max)
        self.n_joints = 1
        self.params = plant.params

    def reset(self, q: Any = 0.0, qd: Any = 0.0) -> None:
        self.plant.reset(q, qd)

    def step(self, torque: Any, duration: float) -> tuple[Any, Any]:
        return self.plant.step(min(max(float(torque), -self.u_max), self.u_max), duration)

    def state(self) -> np.ndarray:
        return self.plant.state()

    def set_state(self, s: np.ndarray) -> None:
        self.plant.set_state(s)

    @property
    def position(self) -> float:
        return self.plant.position

    @property
    def velocity(self) -> float:
        return self.plant.velocity


def iteration_data(N: int, *, iterations: int = ITERATIONS, u_max: float = U_MAX,
                   du_max: float = DU_MAX) -> tuple[ConstrainedILC, list]:
    """(the ILC after `iterations` updates, [(a_k, e_k, u_k) of each trial]) on the clipped paper joint."""
    T = ControllerParams().T
    ref = paper(T, duration=N * T)
    p = JointParams()
    ilc = ConstrainedILC(T=T, N=N, model=p, q=1.0, r2=10.0, u_max=u_max, du_max=du_max, reference=ref)
    plant = ClippedPlant(AnalyticJoint(p), u_max)
    a = np.zeros(N)
    trials = []
    for _ in range(iterations):
        ep = run_episode(plant, ref, ilc_input=a, noise_variance=0.0)
        trials.append((a, ep.e.copy(), ep.u.copy()))
        a = ilc.update(a, ep.e, u_total=ep.u)
    return ilc, trials


def _load() -> float | None:
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return None


def bench_constrained(sizes: tuple[int, ...] = (400, 4000), *, repeats: int = 5) -> dict[str, Any]:
    """{"N": {setup_s, solve_min_s, solve_median_s, iterations, load_before, load_after}, ...} (module docstring)."""
    require(repeats >= 1, f"repeats must be >= 1, got {repeats!r}")
    out: dict[str, Any] = {"settings": {"u_max": U_MAX, "du_max": DU_MAX, "q": 1.0, "r2": 10.0, "iterations": ITERATIONS,
                                        "repeats": repeats, "solver": "piqp"},
                           "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                                       "python": sys.version.split()[0]}}
    for N in sizes:
        load0 = _load()
        ilc, trials = iteration_data(N)
        a_k, e_k, u_k = trials[-1]
        fresh = ConstrainedILC(T=ilc.T, N=N, model=ilc.model, q=ilc.q, r2=ilc.r2, u_max=U_MAX, du_max=DU_MAX,
                               reference=ilc.reference)
        t0 = time.perf_counter()
        fresh.update(*trials[0][:2], u_total=trials[0][2])  # setup + first solve
        first = time.perf_counter() - t0
        times, iters = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fresh.update(a_k, e_k, u_total=u_k)
            times.append(time.perf_counter() - t0)
            iters.append(fresh.last["iterations"])
        out[str(N)] = {"setup_and_first_solve_s": first, "solve_times_s": times, "solve_min_s": min(times),
                       "solve_median_s": float(np.median(times)), "solver_iterations": int(np.median(iters)),
                       "variables": int(fresh.variables), "load_before": load0, "load_after": _load()}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mjilc.experiments.bench_constrained", description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None, help="write the figures to this JSON file")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        print(f"error: --repeats must be >= 1, got {args.repeats}", file=sys.stderr)
        return 2
    res = bench_constrained(repeats=args.repeats)
    for N in ("400", "4000"):
        r = res[N]
        print(f"N = {N:>5}: one constrained iteration {r['solve_min_s'] * 1e3:.1f} ms (min of {args.repeats}; "
              f"median {r['solve_median_s'] * 1e3:.1f} ms, {r['solver_iterations']} solver iterations, "
              f"{r['variables']} variables), setup + first {r['setup_and_first_solve_s'] * 1e3:.1f} ms; "
              f"load {r['load_before']} -> {r['load_after']}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
