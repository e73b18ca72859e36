"""`mjilc bench`: the result's structure and the JSON it writes. No test asserts a timing (machine facts).

The quick bench runs once for the module (~20 s on a 2-core machine, most of it MuJoCo episodes and the
5-iteration paper protocol on both plants).
"""

import importlib.util
import json
import math

import pytest

from mjilc.experiments.bench import fitted_exponent, format_bench, run_bench, write_bench

SUMMARY_KEYS = {
    "mujoco_closed_loop_ratio", "mujoco_closed_loop_ratio_T_over_10", "mujoco_closed_over_replay_ratio",
    "loop_null_plant_us_per_sample", "mujoco_raw_samples_per_s", "mujoco_closed_samples_per_s",
    "analytic_closed_samples_per_s", "analytic_over_mujoco_raw_ratio",
    "protocol_mujoco_s", "protocol_mujoco_simulate_s", "protocol_outputs_s", "protocol_mujoco_over_physics",
    "protocol_mujoco_simulate_over_physics", "protocol_analytic_s", "protocol_analytic_simulate_s",
    "protocol_analytic_over_physics", "conventional_exponent", "norm_optimal_exponent",
    "norm_optimal_r2_10_exponent", "conventional_update_N40000_s", "norm_optimal_update_N40000_s",
    "norm_optimal_construct_N40000_s", "norm_optimal_r2_10_update_N40000_s",
    "norm_optimal_r2_10_construct_N40000_s", "protocol_peak_rss_bytes", "protocol_rss_after_imports_bytes",
    "guard_paper_N40000_s", "guard_paper_exponent", "guard_q1_N4000_s",
    "constrained_solve_N400_s", "constrained_solve_N4000_s",  # one constrained ILC iteration's QP
    # serial against lock-step batched (mjilc.control.batch)
    "protocol_mujoco_batched_over_serial_physics", "protocol_mujoco_serial_over_serial_physics",
    "sweep64_mujoco_batched_over_serial_physics", "sweep64_mujoco_serial_over_serial_physics",
    "analytic_batch64_speedup", "arm_batched_over_serial",
    *(f"mujoco_{m}_B{B}_threads2_over_mj_step" for m in ("batch", "rollout") for B in (5, 64)),
}
FIGURE_KEYS = {
    *(f"mujoco_{k}_{t}" for k in ("raw_episode", "replay_episode", "closed_episode", "raw_samples_per_s",
                                  "closed_samples_per_s", "closed_loop_ratio", "closed_over_replay_ratio")
      for t in ("default", "T_over_10")),
    "loop_null_plant_episode", "loop_null_plant_us_per_sample", "analytic_closed_episode",
    "analytic_closed_samples_per_s", "analytic_over_mujoco_raw_ratio",
    *(f"{k}_N{n}" for k in ("conventional_update", "norm_optimal_construct", "norm_optimal_update",
                             "norm_optimal_r2_10_construct", "norm_optimal_r2_10_update") for n in (400, 4000, 40000)),
    "norm_optimal_dense_construct_N400", "norm_optimal_dense_update_N400",
    "protocol_physics_reference", "protocol_outputs", "protocol_peak_rss", "protocol_rss_after_imports",
    "protocol_subprocess_wall",
    *(f"guard_paper_N{n}" for n in (400, 4000, 40000)), "guard_q1_N400", "guard_q1_N4000",
    *(f"protocol_{p}_{k}" for p in ("mujoco", "analytic")
      for k in ("total", "simulate", "total_over_physics", "simulate_over_physics")),
    *(f"batch_{k}_mujoco_{m}" for k in ("protocol", "sweep64")
      for m in ("physics", "serial", "batched", "serial_over_serial_physics", "batched_over_serial_physics")),
    "batch_analytic_serial_samples_per_s_B64", "batch_analytic_batched_samples_per_s_B64",
    "batch_analytic_speedup_B64",
    *(f"batch_mechanism_{m}_B{B}_threads{t}_over_mj_step" for m in ("batch", "rollout") for B in (5, 64) for t in (1, 2)),
    *(f"batch_arm_puma560_{k}" for k in ("serial", "batched", "batched_over_serial")),
    "constrained_solve_N400", "constrained_solve_N4000",
    "servo_identify_m1",  # one M1 fit of the XL330 servo (quick: stopped after 2 evaluations)
}


@pytest.fixture(scope="module")
def result():
    return run_bench(quick=True)


def test_structure(result):
    assert result["schema"] == "mjilc-bench/1"
    assert {"schema", "settings", "machine", "versions", "summary", "figures", "derived", "ilc_scaling",
            "mujoco_substeps", "wall_time_s"} <= set(result)
    s = result["settings"]
    assert s["quick"] is True and s["protocol_iterations"] == 5 and s["N_values"] == [400, 4000, 40000]
    assert "quick mode" in s["note"]
    assert set(result["summary"]) == SUMMARY_KEYS
    assert result["not_measured"] == {}  # a checkout measures every row (the memory row's child is in scripts/)
    assert FIGURE_KEYS <= set(result["figures"])
    assert {"cpu", "cores"} <= set(result["machine"]) and result["machine"]["cores"] >= 1
    assert {"mjilc", "python", "numpy", "scipy", "mujoco"} <= set(result["versions"])
    assert result["mujoco_substeps"] == {"mujoco_substeps_default": 100, "mujoco_substeps_T_over_10": 10}
    rows = result["ilc_scaling"]["rows"]
    assert [r["N"] for r in rows] == [400, 4000, 40000]
    assert all(r["norm_optimal_solver"] == "riccati" and r["norm_optimal_r2_10_solver"] == "riccati" for r in rows)
    guard = {(r["N"], r["design"]): r for r in result["guard_scaling"]["rows"]}
    assert all(guard[(n, "paper")]["decision"] == "converges" for n in (400, 4000, 40000))
    assert guard[(400, "q1")]["decision"] == "converges" and guard[(400, "q1")]["structural_count"] == 2
    scaling = result["batch_scaling"]
    assert {(r["plant"], r["B"], r["threads"]) for r in scaling["rows"]} == {
        *(("mujoco", B, t) for B in (1, 2, 5, 16, 64) for t in (1, 2)), *(("analytic", B, 1) for B in (1, 2, 5, 16, 64))}
    assert all(r["samples_per_s"] > 0 for r in scaling["rows"])
    assert len(scaling["load_1min_before_after"]) in (0, 2)  # no os.getloadavg: not recorded
    if importlib.util.find_spec("distributed") is not None:  # the refusal of an unreachable scheduler, measured
        refusal = result["figures"]["sweep_unreachable_scheduler_refusal"]
        assert refusal["repeats"] == s["repeats"] and "0.5 s" in refusal["what"]


def test_every_figure_is_finite_and_positive(result):
    for name, value in result["summary"].items():
        assert isinstance(value, float) and math.isfinite(value), name
        # a fitted exponent is a slope of timings: on a busy machine it can come out of any sign (measured -0.09
        # for the conventional update at load 9), so asserting its sign would assert a timing (docs/testing.md)
        assert name.endswith("_exponent") or value > 0, name
    for name, f in result["figures"].items():
        assert {"min", "median", "max", "unit", "repeats"} <= set(f), name
        assert all(math.isfinite(f[k]) and f[k] > 0 for k in ("min", "median", "max")), name
        assert f["min"] <= f["median"] <= f["max"] and f["repeats"] >= 1, name
    assert all(math.isfinite(v) for v in result["derived"].values())  # signed: closed loop minus replay
    # the riccati and dense norm-optimal updates agree (relative difference; rounding only)
    assert result["ilc_scaling"]["riccati_vs_dense_relative_difference_N400"] <= 1e-8


def test_write_bench_writes_valid_json(result, tmp_path):
    path = tmp_path / "bench.json"
    write_bench(path, result)
    back = json.loads(path.read_text())
    assert back["summary"] == pytest.approx(result["summary"])
    assert back["figures"].keys() == result["figures"].keys()
    assert [p.name for p in tmp_path.iterdir()] == ["bench.json"]  # no temporary file left behind


def test_format_bench_is_a_table(result):
    text = format_bench(result)
    assert "mujoco_closed_loop_ratio" in text and "norm_optimal_exponent" in text
    assert "median" in text.splitlines()[3]
    assert len(text.splitlines()) > len(result["figures"])


def test_fitted_exponent_recovers_a_power_law():
    assert fitted_exponent([400, 4000, 40000], [2e-6 * n**1.5 for n in (400, 4000, 40000)]) == pytest.approx(1.5)


def test_the_memory_row_from_a_wheel_says_it_is_not_measured(monkeypatch, tmp_path):
    # an installed wheel carries no scripts/: the row is left out with its reason, and nothing is run for it
    import subprocess

    from mjilc.experiments import bench

    assert bench.memory_not_measured() is None  # a checkout has the child program
    missing = tmp_path / "scripts" / "bench_memory_child.py"
    monkeypatch.setattr(bench, "MEMORY_CHILD", missing)

    def no_run(*args, **kwargs):
        raise AssertionError(f"the memory row ran {args!r} without its child program")

    monkeypatch.setattr(subprocess, "run", no_run)
    why = bench.memory_not_measured()
    assert why.startswith("not measured:") and str(missing) in why and "wheel" in why
    assert bench.bench_memory(bench.settings(quick=True)) == {}
    result = {"settings": bench.settings(quick=True), "machine": {"cpu": "cpu", "cores": 2},
              "versions": {"mujoco": "m", "numpy": "n", "scipy": "s", "python": "p"},
              "figures": {"x": {"min": 1.0, "median": 1.0, "max": 1.0, "unit": "s"}}, "summary": {"x_s": 1.0},
              "not_measured": {"memory": why}, "wall_time_s": 1.0}
    assert f"  memory: {why}" in bench.format_bench(result).splitlines()


def test_the_settings_are_public():
    from mjilc.experiments import bench

    quick, full = bench.settings(quick=True), bench.settings()
    assert quick["quick"] is True and full["quick"] is False and quick["protocol_iterations"] == 5
    assert bench._settings(True) == quick  # the former name, for old callers
