#!/usr/bin/env python3
"""The measurements of the README section "Living friction": drift (thermal and schedule, both plants), the W2
sweep's table (from `mjilc sweep examples/drift-sweep.toml`'s sweep_summary.csv), and the LuGre reversal study.
Writes docs/drift.png and docs/lugre_reversals.png and prints the tables (Markdown).

    python scripts/living_friction.py drift --sweep results/drift-sweep/sweep_summary.csv
    python scripts/living_friction.py lugre [--plant analytic] [--iterations 50]
"""

from __future__ import annotations

import argparse
import csv
import tomllib
from pathlib import Path

import numpy as np

from mjilc.io.config import build
from mjilc.learning.driver import drive
from mjilc.experiments.living import drift_study, reversal_mask, reversal_share
from mjilc.experiments.runner import learners_for

ROOT = Path(__file__).resolve().parents[1]


def _drift_exp(plant: str, law: str):
    raw = tomllib.loads((ROOT / "examples" / "drift.toml").read_text())
    raw["plant"]["kind"] = plant
    if law == "schedule":
        raw["plant"]["drift"] = {"kind": "schedule", "fc_end": 0.14}
    raw["outputs"] = {"figures": False, "rerun": False}
    return build(raw, base=ROOT / "examples")


def drift(args) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {}
    print("| plant | law | approach | ||r-x|| k=1 | final (mean k=40-49) | true f_c k=0 -> 49 | learned f_c k=49 |"
          " Theta k=49 [deg C] |")
    print("|---|---|---|---|---|---|---|---|")
    for plant in args.plants:
        for law in ("thermal", "schedule"):
            res = drift_study(_drift_exp(plant, law))
            runs[plant, law] = res
            for name, r in res.items():
                rec = r["records"]
                theta = f"{rec[-1]['temperature_end']:.1f}" if law == "thermal" else "-"
                lf = r["learned_fc"][-1]
                print(f"| {plant} | {law} | {name} | {r['norms'][1]:.4f} | {r['norms'][-10:].mean():.4f} | "
                      f"{rec[0]['fc']:.4f} -> {rec[-1]['fc']:.4f} | {'-' if np.isnan(lf) else f'{lf:.4f}'} | {theta} |")
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    plant = args.plants[0]
    th = runs[plant, "thermal"]
    k = np.arange(len(next(iter(th.values()))["norms"]))
    for name, r in th.items():
        ax[0, 0].plot(k, [x["temperature_start"] for x in r["records"]], label=name)
        line, = ax[0, 1].plot(k, [x["fc"] for x in r["records"]], label=f"{name}: true")
        if not np.all(np.isnan(r["learned_fc"])):
            ax[0, 1].plot(k, r["learned_fc"], "o", ms=3, color=line.get_color(), label=f"{name}: learned")
    ax[0, 0].set(title=f"thermal drift ({plant}): joint temperature at trial start", xlabel="trial k",
                 ylabel="Theta [deg C]")
    ax[0, 1].set(title="thermal: true f_c per trial (lines), learned f_c in effect (dots)", xlabel="trial k",
                 ylabel="f_c [N m]")
    for name, r in runs[plant, "schedule"].items():
        ax[1, 0].semilogy(k, r["norms"], label=name)
    ax[1, 0].set(title=f"schedule f_c 0.2 -> 0.14 N m ({plant})", xlabel="trial k", ylabel="||r - x_k|| [rad]")
    if args.sweep:
        rows = list(csv.DictReader(open(args.sweep)))
        table = {}
        for r in rows:
            if int(r["iteration"]) >= 40:
                key = (float(r["plant.drift.fc_end"]), float(r["approach.W2_scale"]))
                table.setdefault(key, []).append(float(r["mean"]))
        print("\n| W2_scale | schedule 0.2 -> 0.14: final | constant plant: final |\n|---|---|---|")
        scales = sorted({s for _, s in table})
        for s in scales:
            print(f"| {s:g} | {np.mean(table[0.14, s]):.4f} | {np.mean(table[0.2, s]):.4f} |")
        x = [max(s, 0.1) for s in scales]
        ax[1, 1].semilogx(x, [np.mean(table[0.14, s]) for s in scales], "o-", label="schedule 0.2 -> 0.14")
        ax[1, 1].semilogx(x, [np.mean(table[0.2, s]) for s in scales], "s-", label="constant f_c = 0.2")
        ax[1, 1].set(title="tracking: final error vs W2_scale (8 seeds, exact; 0 at 0.1)",
                     xlabel="W2_scale (1e6 = frozen II-1)", ylabel="mean ||r - x_k||, k = 40-49 [rad]")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "drift.png", dpi=110)
    print("wrote docs/drift.png")


LUGRE_APPROACHES = [
    {"name": "I", "kind": "conventional"},
    {"name": "II-1", "kind": "parametric", "estimations": 1},
    {"name": "II-2", "kind": "parametric", "estimations": 2},
    {"name": "III-1", "kind": "combined", "estimations": 1},
    {"name": "III-2", "kind": "combined", "estimations": 2},
    {"name": "II-bspline", "kind": "parametric", "estimations": 2, "basis": "bspline"},
    {"name": "III-bspline", "kind": "combined", "estimations": 2, "basis": "bspline"},
    {"name": "II-signed", "kind": "parametric", "estimations": 2, "basis": "signed_bspline"},
    {"name": "III-signed", "kind": "combined", "estimations": 2, "basis": "signed_bspline"},
]


def lugre(args) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    raw = tomllib.loads((ROOT / "examples" / "lugre.toml").read_text())
    raw["plant"]["kind"] = args.plant
    raw["experiment"]["iterations"] = args.iterations
    raw["approach"] = LUGRE_APPROACHES
    raw["noise"] = {"variance": args.noise}
    if args.friction == "stribeck":  # the LuGre model's steady curve as a static plant: the dynamic part removed
        raw["plant"].update(friction="stribeck", fv=raw["plant"]["sigma2"])
    exp = build(raw, base=ROOT / "examples")
    learners = learners_for(exp, args.plant)
    drive(learners, exp.iterations)
    masks = {w: reversal_mask(exp.reference, w) for w in (0.05, 0.1)}
    print(f"{args.friction} plant ({args.plant}), noise variance {args.noise:g} rad^2, {exp.iterations} trials; window fractions: "
          + ", ".join(f"+-{w:g} s: {m.mean():.3f}" for w, m in masks.items()))
    print("| approach | final ||r-x|| (mean last 10) | share at reversals +-0.05 s | +-0.1 s | "
          "||r-x|| inside +-0.1 s | outside |")
    print("|---|---|---|---|---|---|")
    last = {}
    for L in learners:
        eps = L.episodes[-10:]
        sh = {w: np.mean([reversal_share(ep, m) for ep in eps]) for w, m in masks.items()}
        m = masks[0.1]
        inside = np.mean([np.linalg.norm((ep.r - ep.x)[m]) for ep in eps])
        outside = np.mean([np.linalg.norm((ep.r - ep.x)[~m]) for ep in eps])
        last[L.approach.name] = L.episodes[-1]
        print(f"| {L.approach.name} | {np.mean(L.norms[-10:]):.4f} | {sh[0.05]:.2f} | {sh[0.1]:.2f} | "
              f"{inside:.4f} | {outside:.4f} |")
    fig, ax = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    t = exp.reference.t
    for a, names in zip(ax, (("I", "II-2", "III-2"), ("II-bspline", "III-bspline", "II-signed", "III-signed"))):
        for n in names:
            a.plot(t, last[n].r - last[n].x, label=n, lw=1)
        ymin, ymax = a.get_ylim()
        a.fill_between(t, ymin, ymax, where=masks[0.1], color="0.85", label="reversal windows +-0.1 s")
        a.set_ylim(ymin, ymax)
        a.set(ylabel="r - x at the last trial [rad]")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7, ncol=5)
    ax[0].set(title=f"LuGre plant ({args.plant}), noise variance {args.noise:g} rad^2: the last trial's error")
    ax[1].set(xlabel="t [s]")
    fig.tight_layout()
    name = "lugre_reversals.png" if args.figure else None
    if name:
        fig.savefig(ROOT / "docs" / name, dpi=110)
        print(f"wrote docs/{name}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    d = sub.add_parser("drift")
    d.add_argument("--sweep", help="sweep_summary.csv of examples/drift-sweep.toml")
    d.add_argument("--plants", nargs="+", default=["mujoco", "analytic"])
    g = sub.add_parser("lugre")
    g.add_argument("--plant", default="analytic", choices=("analytic", "mujoco"))
    g.add_argument("--iterations", type=int, default=50)
    g.add_argument("--noise", type=float, default=2.5e-5, help="measurement-noise variance [rad^2]")
    g.add_argument("--friction", default="lugre", choices=("lugre", "stribeck"))
    g.add_argument("--figure", action="store_true", help="write docs/lugre_reversals.png")
    args = p.parse_args()
    drift(args) if args.what == "drift" else lugre(args)


if __name__ == "__main__":
    main()
