"""The paper's numbers do not move: `mjilc paper --plant both --iterations 10 --seed 0 --no-rerun` against the
values main wrote before the one-robot refactoring (tests/data/, regenerated on main 31069ec, docs/architecture.md)."""

import csv
from pathlib import Path

import numpy as np

from mjilc.cli import main

DATA = Path(__file__).parent / "data"


def _read(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def test_paper_error_norms_unchanged(tmp_path):
    out = tmp_path / "paper"
    code = main(["paper", "--plant", "both", "--iterations", "10", "--seed", "0", "--no-rerun", "--quiet",
                 "--out", str(out)])
    assert code == 0
    for new, old in (("error_norms.csv", "paper_error_norms_mujoco.csv"),
                     ("error_norms_analytic.csv", "paper_error_norms_analytic.csv")):
        h_new, v_new = _read(out / new)
        h_old, v_old = _read(DATA / old)
        assert h_new == h_old
        # the same floating-point operations in the same order give the same numbers: bit for bit (rtol = 0),
        # against the values main 31069ec wrote (tests/data/regression/paper, docs/architecture.md)
        np.testing.assert_array_equal(v_new, v_old)
