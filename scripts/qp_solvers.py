"""Which QP solver for the constrained ILC: PIQP, OSQP and Clarabel on the same QPs (docs/constrained.md).

The QPs are those of `mjilc.experiments.bench_constrained.iteration_data` (the clipped paper joint, |u| <= 0.3 N m,
|u'| <= 5 N m/s, 4 iterations) at N = 400 and 4,000, exactly as `ConstrainedILC.qp_data` builds them. Each solver is set up
once on the first iteration's QP and then updated in place iteration by iteration (OSQP also warm-started from
its previous primal-dual solution, which is its default); the last iteration is re-solved `--repeats` times
from the state the previous iteration left (OSQP: warm-started from iteration 3's solution each time) and the
minimum is reported, with the solver's iteration count and max |a - a_PIQP| [rad] over the trial. OSQP runs at
eps = 1e-5 with solution polishing (the polished solution solves the active set's KKT system directly);
Clarabel and PIQP at 1e-10 (Clarabel's vectors updated in place by `DefaultSolver.update(q=, b=)`). Needs `pip install osqp clarabel` beside the package's piqp.

    python scripts/qp_solvers.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import scipy.sparse as sp

from mjilc.experiments.bench_constrained import iteration_data
from mjilc.learning.constrained import SOLVER_TOLERANCE, ConstrainedILC


def _stack(d):
    """(A, l, u) with l <= A x <= u for OSQP: dynamics (l = u), G's rows, then the bounds on a."""
    n = d.P.shape[0]
    blocks, lo, hi = [d.A_eq], [d.b_eq], [d.b_eq]
    if d.G is not None:
        blocks.append(d.G)
        lo.append(d.h_l)
        hi.append(d.h_u)
    box = np.flatnonzero(np.isfinite(d.x_l) | np.isfinite(d.x_u))
    if box.size:
        blocks.append(sp.csc_matrix((np.ones(box.size), (np.arange(box.size), box)), shape=(box.size, n)))
        lo.append(d.x_l[box])
        hi.append(d.x_u[box])
    return sp.vstack(blocks, format="csc"), np.concatenate(lo), np.concatenate(hi)


class Osqp:
    def __init__(self, d):
        import osqp

        A, l, u = _stack(d)
        self.s = osqp.OSQP()
        self.s.setup(P=sp.triu(d.P, format="csc"), q=d.c, A=A, l=l, u=u, eps_abs=1e-5, eps_rel=1e-5,
                     polishing=True, polish_refine_iter=10, verbose=False, max_iter=200000, warm_starting=True)
        self.first = True

    def solve(self, d):
        if not self.first:
            _, l, u = _stack(d)
            self.s.update(q=d.c, l=l, u=u)
        self.first = False
        r = self.s.solve()
        self.y = np.array(r.y)
        return np.array(r.x), f"{r.info.status}, polish {r.info.status_polish}", int(r.info.iter)


class Clarabel:
    def __init__(self, d):
        import clarabel

        self.clarabel = clarabel
        self.st = clarabel.DefaultSettings()
        self.st.verbose = False
        self.st.tol_gap_abs = self.st.tol_gap_rel = self.st.tol_feas = SOLVER_TOLERANCE

    def solve(self, d):
        clarabel = self.clarabel
        n = d.P.shape[0]
        rows, b = [d.A_eq], [d.b_eq]
        cones = [clarabel.ZeroConeT(d.A_eq.shape[0])]
        ineq, rhs = [], []
        if d.G is not None:
            ineq += [d.G, -d.G]
            rhs += [d.h_u, -d.h_l]
        box = np.flatnonzero(np.isfinite(d.x_u))
        if box.size:
            E = sp.csc_matrix((np.ones(box.size), (np.arange(box.size), box)), shape=(box.size, n))
            ineq += [E, -E]
            rhs += [d.x_u[box], -d.x_l[box]]
        if ineq:
            rows += ineq
            b += rhs
            cones.append(clarabel.NonnegativeConeT(sum(M.shape[0] for M in ineq)))
        A = sp.vstack(rows, format="csc")
        if getattr(self, "s", None) is None:
            self.s = clarabel.DefaultSolver(sp.triu(d.P, format="csc"), d.c, A, np.concatenate(b), cones, self.st)
        else:  # the same structure: update the vectors in place (no new setup)
            self.s.update(q=d.c, b=np.concatenate(b))
        r = self.s.solve()
        return np.array(r.x), str(r.status), int(r.iterations)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"load before: {os.getloadavg()[0]:.2f}")
    for N in (400, 4000):
        ilc, trials = iteration_data(N)
        qps = [ilc.qp_data(a, e, u) for a, e, u in trials]
        ref = ConstrainedILC(T=ilc.T, N=N, model=ilc.model, q=ilc.q, r2=ilc.r2, u_max=ilc.bounds.u_max,
                             du_max=ilc.bounds.du_max, reference=ilc.reference)
        t0 = time.perf_counter()
        a_ref = [ref.update(*trials[0][:2], u_total=trials[0][2])]
        cold, it0 = time.perf_counter() - t0, ref.last["iterations"]
        a_ref += [ref.update(a, e, u_total=u) for a, e, u in trials[1:]]
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            ref.update(*trials[-1][:2], u_total=trials[-1][2])
            times.append(time.perf_counter() - t0)
        print(f"N = {N}: piqp     min {min(times) * 1e3:8.1f} ms  iterations {ref.last['iterations']:6d}  "
              f"(data update + solve; setup once); first iteration (setup + cold solve) {cold * 1e3:.1f} ms, {it0} "
              "iterations")
        for name, cls in (("osqp", Osqp), ("clarabel", Clarabel)):
            t0 = time.perf_counter()
            s = cls(qps[0])
            x, status, it0 = s.solve(qps[0])
            cold = time.perf_counter() - t0
            for d in qps[1:-1]:
                x, status, it = s.solve(d)
            x_prev, y_prev = x, getattr(s, "y", None)  # iteration 3's primal-dual solution
            times = []
            for _ in range(args.repeats):
                if name == "osqp":
                    s.s.warm_start(x=x_prev, y=y_prev)
                t0 = time.perf_counter()
                x, status, it = s.solve(qps[-1])
                times.append(time.perf_counter() - t0)
            err = float(np.max(np.abs(x[qps[-1].a_index] - a_ref[-1])))
            print(f"N = {N}: {name:8s} min {min(times) * 1e3:8.1f} ms  iterations {it:6d}  max|a - a_piqp| "
                  f"{err:.2e} rad  ({status}); first iteration (setup + cold solve) {cold * 1e3:.1f} ms, "
                  f"{it0} iterations")
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
