"""Run the test suite with the machine's cores kept busy, as docs/testing.md describes.

    python scripts/suite_under_load.py [--busy N] [--runs K] [-- PYTEST-ARGS...]

Starts N busy-loop processes (default: one per core, the `yes > /dev/null` of docs/testing.md), runs
`python -m pytest -q -p no:cacheprovider` K times in a row (default 2), then stops the busy processes by their
PIDs, also when a run fails or the script is interrupted. Prints each run's verdict line, wall time and the
load average, and exits with the first failing run's status (0 when every run passed).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=os.cpu_count() or 1, help="busy processes (default: the cores)")
    parser.add_argument("--runs", type=int, default=2, help="suite runs in a row (default 2)")
    parser.add_argument("pytest_args", nargs="*", help="after --: extra pytest arguments")
    args = parser.parse_args(argv)
    if args.busy < 0 or args.runs < 1:
        parser.error("--busy must be >= 0 and --runs >= 1")
    # started in the background (`&`, nohup) this script inherits SIGINT ignored; its children must not, or the
    # suite's signal tests would fail for the harness's sake (docs/testing.md)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    busy = [subprocess.Popen(["yes"], stdout=subprocess.DEVNULL) for _ in range(args.busy)]
    status = 0
    try:
        print(f"{args.busy} busy processes: PIDs {[p.pid for p in busy]}", flush=True)
        for run in range(1, args.runs + 1):
            t0 = time.monotonic()
            done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args.pytest_args],
                                  cwd=ROOT, capture_output=True, text=True)
            wall = time.monotonic() - t0
            verdict = next((line for line in reversed(done.stdout.splitlines()) if line.strip()), "(no output)")
            load = " ".join(f"{x:.2f}" for x in os.getloadavg())
            print(f"run {run}: {verdict.strip('= ')} | wall {wall:.0f} s | load average {load}", flush=True)
            if done.returncode != 0:
                sys.stdout.write(done.stdout[-20000:])
                status = status or done.returncode
    finally:
        for p in busy:  # stopped by their PIDs, whatever happened above
            p.kill()
            p.wait()
    return status


if __name__ == "__main__":
    sys.exit(main())
