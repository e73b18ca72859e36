"""`mjilc transfer`: learned inputs replayed on motions never seen in learning."""

import csv

import numpy as np

from mjilc.cli import main
from mjilc.experiments.transfer import resample


def test_resample_holds_time_not_index():
    u = np.arange(5.0)
    np.testing.assert_array_equal(resample(u, 0.01, 3), [0.0, 1.0, 2.0])  # truncated
    np.testing.assert_array_equal(resample(u, 0.01, 7), [0, 1, 2, 3, 4, 0, 0])  # zero past the training trial


def test_short_transfer_run(tmp_path, capsys):
    out = tmp_path / "t"
    assert main(["transfer", "--plant", "analytic", "--iterations", "8", "--out", str(out)]) == 0
    with open(out / "transfer.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["reference", "pd_only", "ilc_signal", "friction_model"]
    assert rows[1][0] == "paper (training)" and len(rows) == 1 + 5
    vals = np.array([r[1:] for r in rows[1:]], dtype=float)
    assert np.all(vals > 0)
    # on the training motion both learned inputs beat PD + FF; on the motions with other timing (faster, slower,
    # point-to-point) the replayed ILC signal is worse than nothing and the friction model is not
    assert vals[0, 1] < vals[0, 0] and vals[0, 2] < vals[0, 0]
    for i in (2, 3, 4):
        assert vals[i, 1] > vals[i, 0] and vals[i, 2] < min(vals[i, 0], vals[i, 1])
    assert (out / "transfer.png").read_bytes()[:4] == b"\x89PNG" and (out / "transfer.json").is_file()
    assert "friction FF" in capsys.readouterr().out
