"""A one-line progress display on stderr, shown only when stderr is a terminal and not quiet."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """`update(done, total, label)` redraws one line: label, a bar, done/total, rate and time left."""

    def __init__(self, *, enabled: bool | None = None, stream: TextIO | None = None, width: int = 24) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.width = width
        self.start = time.perf_counter()
        self._shown = False

    def update(self, done: int, total: int, label: str = "") -> None:
        if not self.enabled or total <= 0:
            return
        elapsed = time.perf_counter() - self.start
        frac = min(1.0, done / total)
        fill = int(round(frac * self.width))
        rate = done / elapsed if elapsed > 0 else 0.0
        left = (total - done) / rate if rate > 0 else float("nan")
        eta = f"{left:5.0f} s left" if left == left else "   ?  s left"
        line = f"\r{label:<28.28} [{'#' * fill}{'.' * (self.width - fill)}] {done}/{total} {rate:6.1f}/s {eta}"
        self.stream.write(line)
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False


__all__ = ["Progress"]
