"""The child program of `mjilc bench`'s memory row (mjilc.experiments.bench.bench_memory): a fresh interpreter
runs the paper protocol and prints its peak resident memory as one JSON line.

    python scripts/bench_memory_child.py PLANT ITERATIONS     # PLANT: mujoco | analytic

It is a file of its own (formerly a string inside the bench) so that it can be read, linted and run alone.
"""

from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
from pathlib import Path


def peak_kib():
    # VmHWM: this process's own resident high-water mark. ru_maxrss is not used: Linux carries the parent's
    # peak over a fork + exec into it, so a child of a big process would report the parent's peak.
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]), "VmHWM"
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "ru_maxrss"


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ("mujoco", "analytic"):
        print(__doc__.strip())
        return 0 if argv[:1] in (["-h"], ["--help"]) else 2
    plant, iterations = argv[0], int(argv[1])
    start = peak_kib()[0]
    from mjilc.io.config import paper_experiment  # noqa: E402 (after the interpreter's own peak)
    from mjilc.experiments.runner import run_experiment
    import matplotlib.pyplot, rerun, mujoco, scipy  # noqa: F401  (the imports the protocol makes)
    base = peak_kib()[0]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_experiment(paper_experiment(plant=plant, iterations=iterations), Path(tmp) / "out", quiet=True)
        wall = time.perf_counter() - t0
    peak, source = peak_kib()
    print(json.dumps({"interpreter_kib": start, "after_imports_kib": base, "peak_kib": peak, "source": source,
                      "wall_s": wall}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
