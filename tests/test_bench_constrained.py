"""The constrained-ILC bench runs and reports its figures (no wall time is asserted: they are machine facts)."""

import json

from mjilc.experiments import bench_constrained as bc


def test_bench_reports_each_size_with_the_load(tmp_path):
    res = bc.bench_constrained((60,), repeats=2)
    r = res["60"]
    assert r["variables"] == 4 * 60 - 3 and r["solver_iterations"] >= 1
    assert 0 < r["solve_min_s"] <= r["solve_median_s"] and r["setup_and_first_solve_s"] > 0
    assert "load_before" in r and "load_after" in r and res["settings"]["solver"] == "piqp"


def test_iteration_data_keeps_each_trial_and_stays_within_the_bound():
    ilc, trials = bc.iteration_data(100, iterations=3)
    assert len(trials) == 3
    # the QP's prediction stays within |u| <= U_MAX to the solver's primal tolerance
    assert abs(ilc.predicted_total_input).max() <= bc.U_MAX + 1e-8


def test_main_rejects_bad_repeats(capsys):
    assert bc.main(["--repeats", "0"]) == 2
    assert "--repeats must be >= 1" in capsys.readouterr().err
    json.dumps(bc.bench_constrained((40,), repeats=1))  # JSON-ready
