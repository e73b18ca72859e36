"""Screenshot a Rerun recording as a user sees it on open: serve it with `rerun --serve-web`, load the web viewer
in headless Chromium (driven by selenium), wait, save a PNG.

    python scripts/screenshot_recording.py results/paper/paper.rrd docs/paper_rrd.png

A tool for people checking what a recording looks like, not part of the test suite. Needs the `rerun` executable
(rerun-sdk), Chromium with its driver (Debian: `apt-get install chromium chromium-driver`) and selenium
(`pip install -e '.[screenshot]'`). The viewer is WebAssembly on a software rasterizer here (SwiftShader):
it takes tens of seconds to load, hence the long default wait. `renderer=webgl` is required: the WebGPU
path fails on SwiftShader ("createBuffer ... too large"); `chromium --screenshot` alone captures the
"Loading Application Bundle" page, so the page is driven and waited for.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise SystemExit(f"rerun did not open port {port} within {timeout:.0f} s")


def chrome(width: int, height: int):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for flag in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 f"--window-size={width},{height}", "--disable-dev-shm-usage"):
        options.add_argument(flag)
    binary = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if binary:
        options.binary_location = binary
    driver = shutil.which("chromedriver")
    return webdriver.Chrome(options=options, service=Service(driver) if driver else None)


def save(browser, out: Path, attempts: int = 5) -> None:
    """Save a screenshot, retrying while the renderer is too busy to answer (a loaded machine, a large file)."""
    from selenium.common.exceptions import TimeoutException

    for attempt in range(attempts):
        try:
            if browser.save_screenshot(str(out)):
                return
        except TimeoutException:
            if attempt == attempts - 1:
                raise
            time.sleep(10)
    raise SystemExit(f"chromium did not write {out}")


def screenshot(recording: Path, out: Path, *, wait: float, width: int, height: int) -> None:
    web_port, grpc_port = free_port(), free_port()
    server = subprocess.Popen(["rerun", "--serve-web", "--web-viewer-port", str(web_port), "--port", str(grpc_port),
                               str(recording)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)  # its own process group: the wrapper starts a child binary
    try:
        wait_for_port(web_port, 30)
        wait_for_port(grpc_port, 30)
        source = urllib.parse.quote(f"rerun+http://localhost:{grpc_port}/proxy", safe="")
        browser = chrome(width, height)
        try:
            browser.get(f"http://127.0.0.1:{web_port}/?url={source}&renderer=webgl")
            time.sleep(wait)
            out.parent.mkdir(parents=True, exist_ok=True)
            save(browser, out)
        finally:
            browser.quit()
    finally:
        os.killpg(server.pid, signal.SIGTERM)  # the wrapper and the viewer binary it started
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path, help="the .rrd file")
    parser.add_argument("out", type=Path, help="the PNG to write")
    parser.add_argument("--wait", type=float, default=60.0, help="seconds to let the viewer load (default 60)")
    parser.add_argument("--size", default="1600x1000", help="window WIDTHxHEIGHT in pixels (default 1600x1000)")
    args = parser.parse_args(argv)
    if not args.recording.is_file():
        parser.error(f"{args.recording} is not a file")
    if shutil.which("rerun") is None:
        parser.error("the rerun executable is not on PATH; install rerun-sdk")
    try:
        width, height = (int(n) for n in args.size.lower().split("x"))
    except ValueError:
        parser.error(f"--size {args.size!r} is not WIDTHxHEIGHT, e.g. 1600x1000")
    if importlib.util.find_spec("selenium") is None:
        parser.error("selenium is missing: pip install -e '.[screenshot]'")
    screenshot(args.recording, args.out, wait=args.wait, width=width, height=height)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
