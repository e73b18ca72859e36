"""Samples at the drive limit and the largest requested torque per trial (`mjilc.experiments.runner.drive_use`):
in summary.json per approach and trial, and as two columns of the CLI's table, whenever [plant] u_max is set."""

import json
from types import SimpleNamespace

import numpy as np

from mjilc.cli import main
from mjilc.experiments.runner import AT_LIMIT_TOL, drive_use

SMALL = ('[experiment]\niterations = 2\n[plant]\nkind = "analytic"\n{plant}\n[noise]\nvariance = 0.0\n'
         '[outputs]\nfigures = false\nrerun = false\n[[approach]]\nname = "I"\nkind = "conventional"\n'
         '[[approach]]\nname = "constrained"\nkind = "constrained"\nr2 = 1.0\nu_max = 0.28\n')


def test_drive_use_counts_the_requests_at_or_beyond_either_limit():
    """Counted by hand: trial 0 has 0.3 and -0.3 beyond +-0.28 and 0.28 - 1e-10 on it (within AT_LIMIT_TOL), trial
    1 none; per joint limits on (N, 2) with one joint at its own bound."""
    eps = [SimpleNamespace(u=np.array([0.3, 0.1, -0.3, 0.28 - 0.1 * AT_LIMIT_TOL, 0.2])),
           SimpleNamespace(u=np.array([0.1, -0.27, 0.0, 0.2, 0.05]))]
    use = drive_use(SimpleNamespace(episodes=eps), (-0.28, 0.28))
    assert use["samples_at_limit"] == [3, 0] and use["largest_request"] == [0.3, 0.27]
    arm = [SimpleNamespace(u=np.array([[1.0, 5.0], [-2.0, 4.0], [0.5, -6.0]]))]
    use = drive_use(SimpleNamespace(episodes=arm), (np.array([-2.0, -10.0]), np.array([2.0, 10.0])))
    assert use["samples_at_limit"] == [1] and use["largest_request_per_joint_last"] == [2.0, 6.0]


def test_summary_and_table_report_the_drive_use(tmp_path, capsys):
    """A 2-trial run behind u_max = 0.28 N m: summary.json holds both lists per approach, one entry per trial, the
    largest request at least the 0.2494 N m the reference needs (trial 0 asks for 0.48 N m: docs/constrained.md);
    the table prints the last trial's two cells."""
    path = tmp_path / "lim.toml"
    path.write_text(SMALL.format(plant="u_max = 0.28"))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-rerun", "--threads", "1"]) == 0
    printed = capsys.readouterr().out
    results = json.loads((out / "summary.json").read_text())["results"]["analytic"]
    for name in ("I", "constrained"):
        r = results[name]
        assert len(r["samples_at_limit"]) == len(r["largest_request"]) == 2
        assert all(v >= 0.2494 for v in r["largest_request"])
        line = next(x for x in printed.splitlines() if x.strip().startswith(name + " "))
        assert f"{r['samples_at_limit'][-1]:8d}" in line and f"{r['largest_request'][-1]:8.4f}" in line
    assert results["I"]["largest_request"][0] == results["constrained"]["largest_request"][0]  # the same trial 0
    assert "at limit" in printed and "max |u|" in printed


def test_without_a_limit_there_is_no_column(tmp_path, capsys):
    path = tmp_path / "free.toml"
    path.write_text(SMALL.format(plant="").replace('[[approach]]\nname = "constrained"\nkind = "constrained"\n'
                                                   'r2 = 1.0\nu_max = 0.28\n', ""))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-rerun", "--threads", "1"]) == 0
    assert "at limit" not in capsys.readouterr().out
    assert "samples_at_limit" not in json.loads((out / "summary.json").read_text())["results"]["analytic"]["I"]
