"""The constrained input against its limit on the paper joint: docs/constrained.png and docs/constrained.json.

The paper joint (J = 0.0094 kg m^2, f_c = 0.2 N m, f_v = 0.01 N m s/rad), its PD + eq. 32 loop at T = 0.01 s and
the paper reference, on the exact plant (`AnalyticJoint`) behind a drive that clips the torque at +-u_max
(`ClippedPlant`), no measurement noise (the PD turns the paper's noise into ~0.33 N m rms of torque, more than
the margin to any limit that matters here: docs/constrained.md). Two learners, reference injection, q = 1,
r2 = 1 (`--r2`), the learner's model = the plant's parameters, u_max = 0.28 N m (`--u-max`):

* norm-optimal ILC (eq. 15, `NormOptimalILC.from_loop`), unconstrained: the drive clips what it asks for;
* constrained ILC (`ConstrainedILC`) with |u| <= u_max on the predicted total input.

The JSON also holds a sweep over u_max (0.3, 0.28, 0.255 N m) and r2 (10, 1): final and best errors, samples at the limit and
the largest torque asked for in the last trial, and why a run stopped (10 x its first error, or the QP failing).

    python scripts/constrained_demo.py [--u-max 0.28] [--r2 1] [--iterations 40] [--out docs]
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mjilc.experiments.bench_constrained import ClippedPlant  # noqa: E402
from mjilc.learning.ilc import NormOptimalILC  # noqa: E402
from mjilc.learning.constrained import ConstrainedILC  # noqa: E402
from mjilc.control.loop import run_episode  # noqa: E402
from mjilc.control.feedback import JointParams  # noqa: E402
from mjilc.plants.analytic import AnalyticJoint  # noqa: E402
from mjilc.control.reference import paper  # noqa: E402


def learn(ilc, u_max: float, iterations: int, *, constrained: bool):
    """(reference, last episode, error norms, samples at the limit per trial, why it stopped or None). A run stops
    like the driver's at 10 x its first error, or when the QP fails (the message is kept)."""
    ref = paper()
    plant = ClippedPlant(AnalyticJoint(JointParams()), u_max)
    a = np.zeros(ref.N)
    norms, at_limit, last, stopped = [], [], None, None
    requests = []
    for k in range(iterations):
        ep = run_episode(plant, ref, ilc_input=a, noise_variance=0.0)
        norms.append(ep.error_norm)
        requests.append(ep.u)
        at_limit.append(int(np.sum(np.abs(ep.u) >= u_max - 1e-9)))
        last = ep
        if ep.error_norm > 10 * norms[0]:
            stopped = f"diverged: ||r - x|| = {ep.error_norm:.3g} rad > 10 x the first at iteration {k}"
            break
        try:
            a = ilc.update(a, ep.e, u_total=ep.u) if constrained else ilc.update(a, ep.e)
        except (RuntimeError, ValueError) as exc:
            stopped = f"iteration {k}: {exc}"
            break
    learn.requests = np.array(requests)  # (trials, N): the torque asked for in each trial [N m]
    return ref, last, np.array(norms), np.array(at_limit), stopped


def sweep(limits, weights, iterations: int) -> list[dict]:
    """Norm-optimal clipped against constrained at each u_max and r2 (q = 1)."""
    ref, p = paper(), JointParams()
    rows = []
    for r2, u_max in itertools.product(weights, limits):
        row = {"u_max": u_max, "r2": r2}
        for name in ("norm_optimal_clipped", "constrained"):
            ilc = (NormOptimalILC.from_loop(ref.N, params=p, Q=1.0, R2=r2) if name != "constrained" else
                   ConstrainedILC(N=ref.N, model=p, q=1.0, r2=r2, u_max=u_max, reference=ref))
            _, ep, norms, lim, stopped = learn(ilc, u_max, iterations, constrained=name == "constrained")
            row[name] = {"final_error_norm": float(norms[-1]), "best_error_norm": float(norms.min()),
                         "samples_at_limit_last": int(lim[-1]), "max_requested_torque_last": float(np.max(np.abs(ep.u))),
                         "trials": int(norms.size), "stopped": stopped}
        rows.append(row)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--u-max", type=float, default=0.28)
    ap.add_argument("--r2", type=float, default=1.0)
    ap.add_argument("--iterations", type=int, default=40)
    ap.add_argument("--out", default="docs")
    ap.add_argument("--sweep", type=float, nargs="*", default=[0.3, 0.28, 0.255],
                    help="u_max values of the table (norm-optimal clipped against constrained)")
    ap.add_argument("--sweep-r2", type=float, nargs="*", default=[10.0, 1.0], help="r2 values of the table")
    args = ap.parse_args()
    u_max, K, r2 = args.u_max, args.iterations, args.r2
    ref = paper()
    p = JointParams()
    no = NormOptimalILC.from_loop(ref.N, params=p, Q=1.0, R2=r2)
    co = ConstrainedILC(N=ref.N, model=p, q=1.0, r2=r2, u_max=u_max, reference=ref)
    _, ep_no, n_no, lim_no, _ = learn(no, u_max, K, constrained=False)
    u_no = learn.requests
    _, ep_co, n_co, lim_co, stop_co = learn(co, u_max, K, constrained=True)
    u_co = learn.requests
    # the trial where the two learners' largest requests differ most
    k_star = int(np.argmax(np.max(np.abs(u_no), axis=1) - np.max(np.abs(u_co), axis=1)))
    # the free-running reference: norm-optimal ILC on the same plant without a torque limit
    _, ep_free, n_free, _, _ = learn(NormOptimalILC.from_loop(ref.N, params=p, Q=1.0, R2=r2), 1e6, K,
                                     constrained=False)

    out = Path(args.out)
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), constrained_layout=True)
    t = ref.t
    ax[0].plot(t, u_no[k_star], color="tab:red", lw=1, label="norm-optimal: torque asked for")
    ax[0].plot(t, np.clip(u_no[k_star], -u_max, u_max), color="tab:red", lw=1, ls=":",
               label="norm-optimal: what the drive gives")
    ax[0].plot(t, u_co[k_star], color="tab:blue", lw=1.2, label="constrained ILC")
    for sgn in (1, -1):
        ax[0].axhline(sgn * u_max, color="k", lw=0.8, ls="--")
    ax[0].set(xlabel="t [s]", ylabel="total input u [N m]", ylim=(-1.6 * u_max, 1.6 * u_max),
              title=f"trial k = {k_star} (where the two differ most): u against |u| <= {u_max} N m")
    ax[0].legend(fontsize=8, loc="lower center", ncol=3)
    ax[1].plot(np.arange(u_no.shape[0]), np.max(np.abs(u_no), axis=1), "o-", ms=3, color="tab:red",
               label="norm-optimal, clipped at u_max")
    ax[1].plot(np.arange(u_co.shape[0]), np.max(np.abs(u_co), axis=1), "s-", ms=3, color="tab:blue",
               label="constrained ILC")
    ax[1].axhline(u_max, color="k", lw=0.8, ls="--", label="u_max")
    ax[1].set(xlabel="iteration k", ylabel="max |u| over the trial [N m]", title="largest torque asked for, per trial")
    ax[1].legend(fontsize=8)
    ax[2].semilogy(np.arange(n_no.size), n_no, "o-", ms=3, color="tab:red", label="norm-optimal, clipped at u_max")
    ax[2].semilogy(np.arange(n_co.size), n_co, "s-", ms=3, color="tab:blue", label="constrained ILC")
    ax[2].semilogy(np.arange(n_free.size), n_free, "-", color="0.5", label="norm-optimal, no limit")
    ax[2].set(xlabel="iteration k", ylabel="||r - x|| [rad]", title="tracking error")
    ax[2].legend(fontsize=8)
    fig.savefig(out / "constrained.png", dpi=110)
    table = {
        "settings": {"u_max": u_max, "iterations": K, "figure_trial": k_star, "q": 1.0, "r2": r2, "noise_variance": 0.0,
                     "plant": "AnalyticJoint(J=0.0094, fc=0.2, fv=0.01) clipped at +-u_max"},
        "norm_optimal_clipped": {"final_error_norm": float(n_no[-1]), "samples_at_limit_last": int(lim_no[-1]),
                                 "max_requested_torque_last": float(np.max(np.abs(ep_no.u))),
                                 "max_requested_torque_after_trial_0": float(np.max(np.abs(u_no[1:])))},
        "constrained": {"final_error_norm": float(n_co[-1]), "samples_at_limit_last": int(lim_co[-1]),
                        "max_requested_torque_last": float(np.max(np.abs(ep_co.u))), "stopped": stop_co,
                        "max_requested_torque_after_trial_0": float(np.max(np.abs(u_co[1:])))},
        "norm_optimal_no_limit": {"final_error_norm": float(n_free[-1]),
                                  "max_requested_torque_last": float(np.max(np.abs(ep_free.u)))},
        "error_norms": {"norm_optimal_clipped": n_no.tolist(), "constrained": n_co.tolist(),
                        "norm_optimal_no_limit": n_free.tolist()},
    }
    table["sweep"] = sweep(args.sweep, args.sweep_r2, K)
    (out / "constrained.json").write_text(json.dumps(table, indent=2) + "\n", encoding="utf-8")
    print(json.dumps({k: v for k, v in table.items() if k != "error_norms"}, indent=2))


if __name__ == "__main__":
    main()
