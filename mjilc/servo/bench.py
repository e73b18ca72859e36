"""The servo's benchmark row: one M1 least-squares fit on the 9 training logs (kp 100/200/400) of BAM's XL330 data
(docs/servo.md "Identification"; goal <= 60 s on the project's 2-core machine). Run `python -m mjilc.servo.bench`;
it prints one JSON line with the wall time, the fit's result and the machine's load average (`os.getloadavg`)
before and after, since the time depends on what else runs.
"""

from __future__ import annotations

import json
import os
import sys
import time
from typing import Any

from .identify import fit, split_logs
from .logs import data_dir, load_logs

GOAL_S = 60.0  # [s] the goal of this row (docs/servo.md, Fit times)


def bench_identify_m1(*, max_nfev: int | None = None) -> dict[str, Any]:
    """Time one M1 fit (`mjilc.servo.identify.fit`, from BAM's published m1.json) on the 9 processed logs at kp
    100/200/400. max_nfev: stop after this many evaluations (`mjilc bench --quick`: 2, a shortened row; default
    the fit's own budget). Returns seconds (wall, reading the logs excluded), the fit's status, evaluations,
    training RMS [rad], and the load average before and after."""
    logs = load_logs(sorted((data_dir() / "processed").glob("*.json")))
    train, _ = split_logs(logs, 800.0)
    load_before = list(os.getloadavg())
    t0 = time.perf_counter()
    f = fit(train, "m1") if max_nfev is None else fit(train, "m1", max_nfev=max_nfev)
    seconds = time.perf_counter() - t0
    return {"name": "servo_identify_m1_9logs", "seconds": seconds, "goal_s": GOAL_S, "met": seconds <= GOAL_S,
            "status": f.status, "nfev": f.nfev, "njev": f.njev, "rms_rad": f.rms, "logs": len(train),
            "load_average_before": [round(x, 2) for x in load_before],
            "load_average_after": [round(x, 2) for x in os.getloadavg()], "cpus": os.cpu_count()}


def main() -> int:
    print(json.dumps(bench_identify_m1()))
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["GOAL_S", "bench_identify_m1", "main"]
