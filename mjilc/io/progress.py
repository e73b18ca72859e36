"""A one-line progress display on stderr through tqdm, shown only when stderr is a terminal and not quiet.

`Progress` keeps the small interface its callers use (`update(done, total, label)`, `close()`) and leaves the
drawing to tqdm: the label, a bar, done/total, the elapsed time, the time left and the rate, redrawn in place
at most every `MIN_INTERVAL_S` (the last state is always drawn by `close()`). With `total=None` (a count with
no known end, e.g. a least-squares fit's evaluations) the line is the label, the count, the elapsed time and
the rate, without bar or time left.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm

MIN_INTERVAL_S = 0.1  # [s] at most one redraw per 0.1 s (tqdm's default): a terminal is not flooded by fast loops


class _Bar(tqdm):
    """tqdm without its monitor thread: `miniters=1` below makes the redraws depend on time alone, so the thread
    (which only re-tunes a dynamic `miniters`) has nothing to do, and no thread is left in a sweep's process."""

    monitor_interval = 0


class Progress:
    """A progress line on `stream` (default stderr), drawn by tqdm.

    Parameters
    ----------
    enabled
        True: draw even when `stream` is not a terminal (the CLI's `--progress`); False: draw nothing (quiet);
        None (default): draw only when `stream.isatty()`.
    stream
        Where the line goes (default `sys.stderr`, read when the `Progress` is made).
    unit
        tqdm's unit, written after the count and in the rate as given (e.g. ``" evaluations"``; default "it").

    `update(done, total, label)` sets the state (done of total, absolute, not an increment); the first call
    with something to show opens the line. `close()` draws the last state and ends the line with a newline; a
    second `close()` does nothing, and a later `update` opens a new line.
    """

    def __init__(self, *, enabled: bool | None = None, stream: TextIO | None = None, unit: str = "it") -> None:
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = (bool(isatty()) if callable(isatty) else False) if enabled is None else bool(enabled)
        self.unit = unit
        self._bar: _Bar | None = None

    def update(self, done: int, total: int | None, label: str = "") -> None:
        """Show `done` of `total` with `label`. total None: a count with no known end; total <= 0: nothing is
        shown (an empty run has no progress to draw)."""
        if not self.enabled or (total is not None and total <= 0):
            return
        bar = self._bar
        if bar is None:
            self._bar = _Bar(total=total, initial=done, desc=label, file=self.stream, unit=self.unit,
                             mininterval=MIN_INTERVAL_S, miniters=1, leave=True)
            return  # tqdm draws its first state when it is made
        if bar.total != total:
            bar.total = total
        bar.set_description_str(label, refresh=False)
        bar.update(done - bar.n)  # tqdm redraws when MIN_INTERVAL_S has passed since its last drawing

    def close(self) -> None:
        """Draw the last state and end the line (nothing if no line is open)."""
        if self._bar is not None:
            bar, self._bar = self._bar, None
            bar.close()
            self.stream.flush()


__all__ = ["MIN_INTERVAL_S", "Progress"]
