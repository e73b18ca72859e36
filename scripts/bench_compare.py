"""The one-robot comparison's rows of `mjilc bench` (full settings) in the tree of the running venv: `bench_plants` and
`bench_batch` (which holds the arm's batch), written to OUT.json with the load before and after (docs/architecture.md
"The comparison, benched alternately twice").

    python scripts/bench_compare.py OUT.json
"""
import json, os, sys, time
from mjilc.experiments import bench as b
s = b.settings(quick=False)
t0 = time.perf_counter()
load0 = os.getloadavg()
figs = {}
figs.update(b.bench_plants(s))
figs.update(b.bench_batch(s)["figures"])
rows = ["mujoco_closed_loop_ratio_default", "batch_protocol_mujoco_batched_over_serial_physics",
        "batch_sweep64_mujoco_batched_over_serial_physics", "batch_analytic_speedup_B64",
        "batch_arm_puma560_batched_over_serial", "batch_analytic_serial_samples_per_s_B64",
        "batch_analytic_batched_samples_per_s_B64"]
out = {"load_start": load0, "load_end": os.getloadavg(), "wall_s": time.perf_counter() - t0,
       "rows": {r: {k: figs[r].get(k) for k in ("min", "median", "max", "min_over_min")} for r in rows if r in figs},
       "missing": [r for r in rows if r not in figs]}
json.dump(out, open(sys.argv[1], "w"), indent=1)
print(json.dumps(out, indent=1))
