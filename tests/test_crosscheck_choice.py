"""`mjilc.experiments.crosscheck`'s one choice of a table (`crosscheck_cases`, `crosscheck_table`): the single
joint's rows and format for robot=None, a named arm's otherwise, with the arm's checks made before anything runs."""

import pytest

from mjilc.errors import ConfigError
from mjilc.experiments import crosscheck
from mjilc.experiments.crosscheck import Case, crosscheck_cases, crosscheck_table, format_arm_table, format_table

CASES = [Case("a", 1e-9, 1e-6, "one"), Case("b", 2e-3, 1e-6, "two")]  # one passes, one fails


def test_the_table_is_the_joints_or_the_arms():
    assert crosscheck_table(CASES) == format_table(CASES)
    assert crosscheck_table(CASES, "puma560") == format_arm_table(CASES)
    assert format_table(CASES) != format_arm_table(CASES)  # so the choice is seen


def test_the_rows_are_the_joints_or_the_arms(monkeypatch):
    calls = []
    monkeypatch.setattr(crosscheck, "run_crosscheck", lambda params, timestep, figure=None: calls.append(
        ("joint", params, timestep, figure)) or CASES[:1])
    monkeypatch.setattr(crosscheck, "run_crosscheck_robot", lambda robot, timestep: calls.append(
        ("arm", robot, timestep)) or CASES[1:])
    monkeypatch.setattr("mjilc.plants.pinocchio.import_pinocchio", lambda: None)  # the extra is not needed here
    assert crosscheck_cases(None, 1e-4, figure="f.png") == CASES[:1]
    assert crosscheck_cases("two_link", 2e-4) == CASES[1:]
    assert calls == [("joint", crosscheck.JointParams(), 1e-4, "f.png"), ("arm", "two_link", 2e-4)]


def test_an_unknown_robot_is_one_line_before_anything_runs(monkeypatch):
    monkeypatch.setattr(crosscheck, "run_crosscheck_robot", lambda *a: pytest.fail("ran the arm's cases"))
    with pytest.raises(ConfigError, match=r"unknown robot 'bogus'; choose one of \['puma560', 'two_link'\]"):
        crosscheck_cases("bogus")
