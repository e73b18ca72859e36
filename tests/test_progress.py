"""mjilc.io.progress: the tqdm progress line behind `Progress(enabled=, stream=)`, `update(done, total, label)`,
`close()` (its callers: the runner, the sweep, `mjilc identify`)."""

from __future__ import annotations

import io
import re

import pytest

import mjilc.io.progress as progress_module
from mjilc.io.progress import Progress


class FakeTTY(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


@pytest.fixture
def every_update(monkeypatch):
    """Redraw on every update: the tests then check each state, not what a 0.1 s clock let through."""
    monkeypatch.setattr(progress_module, "MIN_INTERVAL_S", 0.0)


def states(text: str) -> list[str]:
    """The drawn states: tqdm redraws in place, each drawing starting with a carriage return."""
    return [s for s in text.replace("\n", "\r").split("\r") if s.strip()]


def test_a_terminal_shows_label_and_done_over_total(every_update):
    stream = FakeTTY()
    bar = Progress(stream=stream)
    assert bar.enabled  # None: the stream is a terminal
    for done in range(4):
        bar.update(done, 3, f"mujoco gradient it {done}")
    bar.close()
    out = stream.getvalue()
    drawn = states(out)
    # the first state is drawn when the bar is made, then one per update (MIN_INTERVAL_S = 0), then close()'s
    assert [re.search(r"(\d+)/3", s).group(1) for s in drawn] == ["0", "1", "2", "3", "3"]
    assert drawn[0].startswith("mujoco gradient it 0") and drawn[-1].startswith("mujoco gradient it 3")
    assert "100%" in drawn[-1] and "33%" in drawn[1]  # 1/3 rounded as tqdm's {percentage:3.0f}
    assert out.endswith("\n") and out.count("\n") == 1  # close() ends the one line


def test_throttled_redraws_still_end_on_the_last_state():
    # the default MIN_INTERVAL_S (0.1 s): 1000 updates in a tight loop draw far fewer states, but close() draws
    # the last one, so the line always ends on the true count
    stream = FakeTTY()
    bar = Progress(stream=stream)
    for done in range(1, 1001):
        bar.update(done, 1000, "sweep (serial)")
    bar.close()
    drawn = states(stream.getvalue())
    assert len(drawn) < 1000 and "1000/1000" in drawn[-1] and drawn[-1].startswith("sweep (serial)")


def test_unknown_total_is_a_count(every_update):
    stream = FakeTTY()
    bar = Progress(stream=stream, unit=" evaluations")
    for n in (1, 2, 3):
        bar.update(n, None, f"fit ours, rms {40 - n:.2f} mrad")
    bar.close()
    drawn = states(stream.getvalue())
    assert drawn[-1].startswith("fit ours, rms 37.00 mrad: 3 evaluations")
    assert "%" not in stream.getvalue() and "/3" not in stream.getvalue()  # no bar, no total
    assert stream.getvalue().endswith("\n")


@pytest.mark.parametrize("enabled, stream", [(False, FakeTTY()), (None, io.StringIO())],
                         ids=["disabled", "not a tty"])
def test_nothing_written_when_disabled_or_not_a_tty(every_update, enabled, stream):
    bar = Progress(enabled=enabled, stream=stream)
    assert not bar.enabled
    bar.update(1, 2, "sweep (serial)")
    bar.update(2, 2, "sweep (serial)")
    bar.close()
    assert stream.getvalue() == ""


def test_enabled_writes_even_when_not_a_tty(every_update):
    stream = io.StringIO()  # the CLI's --progress (and the sweep's test that reads a piped stderr)
    bar = Progress(enabled=True, stream=stream)
    bar.update(2, 4, "sweep (serial)")
    bar.close()
    assert "sweep (serial)" in stream.getvalue() and "2/4" in stream.getvalue()


def test_total_zero_writes_nothing(every_update):
    stream = FakeTTY()
    bar = Progress(stream=stream)
    bar.update(0, 0, "empty")
    bar.update(3, 0, "empty")
    bar.close()
    assert stream.getvalue() == ""


def test_close_twice_and_a_new_line_after_close(every_update):
    stream = FakeTTY()
    bar = Progress(stream=stream)
    bar.close()  # nothing open: nothing written
    assert stream.getvalue() == ""
    bar.update(1, 2, "mujoco")
    bar.close()
    bar.close()  # the runner closes once after the trials and again in its finally: no second newline
    assert stream.getvalue().count("\n") == 1
    bar.update(1, 5, "analytic")  # a later update opens a new line
    bar.close()
    lines = stream.getvalue().split("\n")
    assert lines[-1] == "" and len(lines) == 3 and "1/5" in lines[1] and "1/2" in lines[0]
