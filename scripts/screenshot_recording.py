"""Screenshot a Rerun recording as a user sees it on open: serve it with `rerun --serve-web`, load the web viewer
in headless Chromium (driven by selenium), wait, save a PNG.

    python scripts/screenshot_recording.py results/paper/paper.rrd docs/paper_rrd.png
    python scripts/screenshot_recording.py results/puma560/puma560.rrd shot.png --at 30,45,60   # when do views fill

A tool for people checking what a recording looks like, not part of the test suite. Needs the `rerun` executable
(rerun-sdk), Chromium with its driver and selenium; when they are missing it installs them (`--install`, the
default: `apt-get install -y chromium chromium-driver` when run as root with apt-get, `pip install selenium`
into this interpreter), or says the command to run. The viewer is WebAssembly on a software rasterizer here
(SwiftShader): it loads slowly and reads a large file slowly, so the wait is derived from the file's size
(`default_wait`, docs/recordings.md) unless `--wait` is given. `renderer=webgl` is required: the WebGPU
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


#: the wait on a loaded 2-core machine: the viewer's start, then its reading and drawing per megabyte (measured
#: in docs/recordings.md: the 4-5 MB recordings drew every panel within 60 s; 20-28 MB ones needed 120-540 s)
WAIT_BASE_S = 40.0
WAIT_PER_MB_S = 10.0


def default_wait(recording: Path) -> float:
    """Seconds to let the viewer load `recording`: WAIT_BASE_S + WAIT_PER_MB_S per MB (10^6 bytes) of the file."""
    return WAIT_BASE_S + WAIT_PER_MB_S * recording.stat().st_size / 1e6


def ensure_browser(install: bool) -> str | None:
    """The fix for a missing Chromium/chromedriver/selenium as one line, or None when all are there (installed
    here first when `install` and this process may: apt-get as root, pip into this interpreter)."""
    have_chrome = any(shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome"))
    if install and not (have_chrome and shutil.which("chromedriver")) and shutil.which("apt-get") and os.geteuid() == 0:
        subprocess.run(["apt-get", "install", "-y", "chromium", "chromium-driver"], check=False,
                       stdout=subprocess.DEVNULL)
        have_chrome = any(shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome"))
    if not (have_chrome and shutil.which("chromedriver")):
        return "chromium and its driver are missing: apt-get install -y chromium chromium-driver (as root)"
    if importlib.util.find_spec("selenium") is None and install:
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "selenium>=4.20"], check=False)
        importlib.invalidate_caches()
    if importlib.util.find_spec("selenium") is None:
        return "selenium is missing: pip install -e '.[screenshot]'"
    return None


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
    # "none": get() returns at once instead of waiting for the viewer's WebAssembly bundle (its load event), so
    # the waits below count from the request and a screenshot at 30 s is taken at 30 s
    options.page_load_strategy = "none"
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


def shot_name(out: Path, at: float) -> Path:
    """The screenshot taken `at` seconds after the request, beside `out`: OUT-30s.png for out = OUT.png."""
    return out.with_name(f"{out.stem}-{at:.0f}s{out.suffix}")


def screenshot(recording: Path, out: Path, *, wait: float, width: int, height: int,
               at: tuple[float, ...] = ()) -> list[tuple[Path, float]]:
    """Serve `recording`, open it in headless Chromium, save a screenshot at each of the times `at` (seconds
    after the page was requested, `shot_name`) and at `wait` (`out`); returns each file with the time it was
    actually taken (a starved renderer answers late)."""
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
            from selenium.common.exceptions import TimeoutException

            # the waits count from the request; a load still pending when one ends is not an error
            browser.set_page_load_timeout(max(wait, 1.0))
            start = time.monotonic()
            try:
                browser.get(f"http://127.0.0.1:{web_port}/?url={source}&renderer=webgl")
            except TimeoutException:
                pass
            out.parent.mkdir(parents=True, exist_ok=True)
            taken = []
            for t, path in [*((t, shot_name(out, t)) for t in sorted(at) if t < wait), (wait, out)]:
                time.sleep(max(0.0, t - (time.monotonic() - start)))
                save(browser, path, attempts=max(5, round(wait / 5)))  # a starved renderer answers late
                taken.append((path, time.monotonic() - start))
            return taken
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
    parser.add_argument("--wait", type=float, default=None,
                        help=f"seconds to let the viewer load (default {WAIT_BASE_S:.0f} + {WAIT_PER_MB_S:.0f} per MB "
                             "of the file)")
    parser.add_argument("--no-install", dest="install", action="store_false",
                        help="do not install a missing Chromium or selenium; say how instead")
    parser.add_argument("--size", default="1600x1000", help="window WIDTHxHEIGHT in pixels (default 1600x1000)")
    parser.add_argument("--at", default="", metavar="T1,T2,...",
                        help="also save screenshots T seconds after opening (OUT-Ts.png), to see when the views fill")
    args = parser.parse_args(argv)
    if not args.recording.is_file():
        parser.error(f"{args.recording} is not a file")
    if shutil.which("rerun") is None:
        parser.error("the rerun executable is not on PATH; install rerun-sdk")
    try:
        width, height = (int(n) for n in args.size.lower().split("x"))
    except ValueError:
        parser.error(f"--size {args.size!r} is not WIDTHxHEIGHT, e.g. 1600x1000")
    if args.wait is not None and not (args.wait >= 0 and args.wait < float("inf")):
        parser.error(f"--wait {args.wait!r} must be a finite number of seconds >= 0")
    try:
        at = tuple(float(t) for t in args.at.split(",") if t.strip())
    except ValueError:
        parser.error(f"--at {args.at!r} is not a list of seconds, e.g. 30,45,60")
    if not all(0 <= t < float("inf") for t in at):
        parser.error(f"--at {args.at!r}: every time must be a finite number of seconds >= 0")
    missing = ensure_browser(args.install)
    if missing:
        parser.error(missing)
    wait = default_wait(args.recording) if args.wait is None else args.wait
    size = args.recording.stat().st_size
    print(f"{args.recording}: {size} B, wait {wait:.0f} s, load average {os.getloadavg()[0]:.1f}", flush=True)
    for path, t in screenshot(args.recording, args.out, wait=wait, width=width, height=height, at=at):
        print(f"wrote {path} (taken {t:.0f} s after opening)")
    print(f"load average at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
