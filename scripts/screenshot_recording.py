#!/usr/bin/env python3
"""Screenshot a Rerun recording as a user sees it on open: the web viewer served by `rerun --serve-web`, loaded
in headless Chromium (selenium), captured after the wasm viewer has loaded.

    python scripts/screenshot_recording.py results/puma560-pid/puma560-pid.rrd docs/puma560_rerun.png

Needs chromium, chromium-driver and selenium (`apt-get install -y chromium chromium-driver`, `pip install selenium`).
WebGL (`renderer=webgl`) because the WebGPU path fails on the SwiftShader software rasterizer.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
import urllib.parse


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd", help="the .rrd file")
    ap.add_argument("png", help="the screenshot to write")
    ap.add_argument("--wait", type=float, default=60.0, help="seconds to let the viewer load (default 60)")
    ap.add_argument("--web-port", type=int, default=9190, help="web viewer port (default 9190)")
    ap.add_argument("--grpc-port", type=int, default=9977, help="rerun data port (default 9977)")
    ap.add_argument("--size", default="1600,1000", help="window size W,H (default 1600,1000)")
    args = ap.parse_args()

    from selenium import webdriver

    server = subprocess.Popen(["rerun", "--serve-web", "--web-viewer-port", str(args.web_port), "--port",
                               str(args.grpc_port), args.rrd], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)  # its own group: the wrapper starts the viewer binary
    try:
        time.sleep(5.0)
        data = urllib.parse.quote(f"rerun+http://localhost:{args.grpc_port}/proxy", safe="")
        url = f"http://127.0.0.1:{args.web_port}/?url={data}&renderer=webgl"
        opts = webdriver.ChromeOptions()
        for flag in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                     f"--window-size={args.size}"):
            opts.add_argument(flag)
        driver = webdriver.Chrome(options=opts)
        try:
            driver.get(url)
            time.sleep(args.wait)
            driver.save_screenshot(args.png)
        finally:
            driver.quit()
    finally:
        os.killpg(server.pid, signal.SIGTERM)  # the wrapper and the binary it started
        server.wait(timeout=10)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
