"""The crosscheck gaps stay as before through the one-robot refactor: `mjilc crosscheck`, `--robot puma560` and `--robot two_link`
against their rows recorded from main at 31069ec (tests/data/regression/crosscheck_*.json, written by
tests/data/regression/make_crosscheck.py, which also defines "as before": the same rows, the same pass/fail,
each gap within 1e-12 relative plus a floor derived in its `bound`). Every row runs in full: the three
together take ~25 s on one core."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent / "data" / "regression"
_spec = importlib.util.spec_from_file_location("make_crosscheck", HERE / "make_crosscheck.py")
mk = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mk)


@pytest.mark.parametrize("suffix", list(mk.RUNS))
def test_crosscheck_gaps_as_before(suffix):
    robot = mk.RUNS[suffix]
    if robot is not None:
        pytest.importorskip("pinocchio")
    record = json.loads(mk.path(suffix).read_text())
    failures, moved = mk.compare(record["cases"], mk.run(robot))
    assert not failures, (f"{record['command']} moved beyond the bound (recorded with {record['versions']}):\n"
                          + "\n".join(failures) + "\nall moved rows:\n" + "\n".join(moved))
    assert all(row["passed"] for row in record["cases"])  # main passed every row


def _row(name="closed loop, paper episode, no noise", gap=1.318e-05, detail="dt/2 gap 6.60e-06 rad", passed=True):
    return {"name": name, "gap": gap, "tolerance": 1e-4, "passed": passed, "detail": detail}


def test_compare_catches_a_moved_gap_a_flipped_row_and_a_renamed_row():
    old = [_row(), _row("closed loop, no noise: observed order |1 - p|", 1.74e-3, "")]
    assert mk.compare(old, old) == ([], [])
    # 1e-12 relative plus the 1e-11 rad floor is allowed; 1e-9 rad is not
    nudged = [dict(old[0], gap=old[0]["gap"] + 5e-12), old[1]]
    failures, moved = mk.compare(old, nudged)
    assert failures == [] and len(moved) == 1
    assert mk.compare(old, [dict(old[0], gap=old[0]["gap"] + 1e-9), old[1]])[0]
    assert mk.compare(old, [dict(old[0], passed=False), old[1]])[0]
    assert mk.compare(old, [dict(old[0], name="other"), old[1]])[0]
    # the order row's bound follows from its gaps: (2 x 1e-11 / ln 2)(1/1.318e-5 + 1/6.6e-6) = 6.6e-6
    assert mk.bound(old, 1) == pytest.approx(1e-12 * 1.74e-3 + 2e-11 / 0.6931471805599453
                                             * (1 / 1.318e-05 + 1 / 6.60e-06))
