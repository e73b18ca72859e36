"""Recordings that open fast: chosen iterations by default, every iteration with keep = "all", few series per view."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc import record
from mjilc.errors import ConfigError

import recordings
from support import paper_friction, short_results

ITERATIONS = 12  # last = 11: chosen 0, 1, 2, 3, 6, 10, 11 (geomspace(2, 10, 4) rounds to 2, 3, 6, 10)
CONFIG = {"seed": 0, "iterations": ITERATIONS}


def test_chosen_iterations_closed_forms():
    # geomspace(2, 48, 4) = 2, 5.77, 16.6, 48 -> rounded 2, 6, 17, 48
    assert record.chosen_iterations(50) == [0, 1, 2, 6, 17, 48, 49]
    assert record.chosen_iterations(12) == [0, 1, 2, 3, 6, 10, 11]  # geomspace(2, 10, 4) = 2, 3.42, 5.85, 10
    assert record.chosen_iterations(1) == [0]
    assert record.chosen_iterations(4) == [0, 1, 2, 3]  # up to 4 iterations every one is kept
    assert record.chosen_iterations(50, "all") == list(range(50))
    for K in range(1, 200):  # always 0, 1 and the last, sorted, no repeats, at most 7
        ks = record.chosen_iterations(K)
        assert ks[0] == 0 and ks[-1] == K - 1 and ks == sorted(set(ks)) and len(ks) <= 7
        assert K == 1 or ks[1] == 1


def test_a_bad_keep_is_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match='record must be "selected" or "all", got \'some\''):
        record.chosen_iterations(5, "some")
    with pytest.raises(ConfigError, match="record must be"):
        record.write_recording(tmp_path / "x.rrd", short_results(1), true_friction=paper_friction, config={},
                               keep="some")
    assert not (tmp_path / "x.rrd").exists()


@pytest.fixture(scope="module")
def results():
    return short_results(ITERATIONS)


@pytest.mark.parametrize("keep", ["selected", "all"])
def test_the_file_holds_the_chosen_trajectories_and_every_error_norm(results, tmp_path, keep):
    path = record.write_experiment_recording(tmp_path / "run.rrd", results, config=CONFIG,
                                             true_friction=paper_friction, keep=keep)
    ks = record.chosen_iterations(ITERATIONS, keep)
    entities = recordings.read_entity_paths(path)
    trajectories = {e for e in entities if e.startswith("trajectories/")}
    assert trajectories == {f"trajectories/{name}/{s}/k{k}" for name in results for s in record.SIGNALS for k in ks}
    scalars = recordings.read_scalars(path)
    for k in ks:  # the kept trajectories are the episodes' values
        np.testing.assert_array_equal(scalars[f"trajectories/II-1/e/k{k}"]["scalars"], results["II-1"].episodes[k].e)
    bars = recordings.read_bar_charts(path)
    for name, res in results.items():  # every iteration's scalars either way
        np.testing.assert_array_equal(bars[f"error_norms/{name}"]["values"], res.error_norms)
    # every view of the default blueprint has data and draws at most MAX_SERIES series
    views = recordings.read_blueprint(path)["views"]
    for view in views:
        if view["kind"] == "TimeSeries":
            drawn = recordings.view_entities(view, entities)
            assert 0 < len(drawn) <= record.MAX_SERIES, view["name"]


def test_selected_is_smaller_than_all(results, tmp_path):
    sizes = {keep: record.write_recording(tmp_path / f"{keep}.rrd", results, true_friction=paper_friction,
                                          config=CONFIG, keep=keep).stat().st_size for keep in record.KEEP}
    # 7 of 12 iterations' trajectories (the bulk of the file): at most (7 + slack) / 12 of the size
    assert sizes["selected"] < 0.75 * sizes["all"], sizes


def test_the_one_entry_point_refuses_an_arm_without_its_model(tmp_path):
    class Ep:
        def as_2d(self, name):
            return np.zeros((3, 2))

    class Res:
        iterations_done = 1
        episodes = [Ep()]

    with pytest.raises(ConfigError, match="needs arm="):
        record.write_experiment_recording(tmp_path / "a.rrd", {"I": Res()}, config={})
    with pytest.raises(ConfigError, match="needs true_friction="):
        record.write_experiment_recording(tmp_path / "a.rrd", short_results(1), config={})


def test_the_screenshot_wait_is_derived_from_the_files_size(tmp_path):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "screenshot_recording.py"
    spec = importlib.util.spec_from_file_location("screenshot_recording", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    small, large = tmp_path / "small.rrd", tmp_path / "large.rrd"
    small.write_bytes(b"\0" * 3_000_000)
    large.write_bytes(b"\0" * 28_000_000)
    assert module.default_wait(small) == module.WAIT_BASE_S + 3 * module.WAIT_PER_MB_S  # 70 s for 3 MB
    assert module.default_wait(large) == module.WAIT_BASE_S + 28 * module.WAIT_PER_MB_S  # 320 s for 28 MB
