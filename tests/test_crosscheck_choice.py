"""`mjilc.experiments.crosscheck`'s one registry of tables (`SUITES`, `suite`, `crosscheck_cases`,
`crosscheck_table`): every table of `mjilc crosscheck --robot NAME` by name, the single joint's ("single_joint",
the default) among them, with the checks made before anything runs."""

import pytest

from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.experiments import crosscheck
from mjilc.experiments.crosscheck import (DEFAULT_SUITE, SUITES, Case, crosscheck_cases, crosscheck_table,
                                          format_arm_table, format_table, suite)
from mjilc.model.robot import ROBOTS

CASES = [Case("a", 1e-9, 1e-6, "one"), Case("b", 2e-3, 1e-6, "two")]  # one passes, one fails


def test_every_table_is_named_and_the_single_joint_is_the_default():
    assert list(SUITES) == ["single_joint", *ROBOTS, "xl330"] and DEFAULT_SUITE == "single_joint"
    assert all(s.name == name for name, s in SUITES.items())
    assert [name for name, s in SUITES.items() if s.figure] == ["single_joint"]  # --figure is the joint's
    assert SUITES["single_joint"].table is format_table
    assert all(SUITES[r].table is format_arm_table for r in ROBOTS)


def test_the_table_is_the_named_suites():
    assert crosscheck_table(CASES) == crosscheck_table(CASES, "single_joint") == format_table(CASES)
    assert crosscheck_table(CASES, None) == format_table(CASES)  # the former spelling of the default
    assert crosscheck_table(CASES, "puma560") == format_arm_table(CASES)
    assert format_table(CASES) != format_arm_table(CASES)  # so the choice is seen


def test_the_rows_are_the_named_suites(monkeypatch):
    calls = []
    monkeypatch.setattr(crosscheck, "run_crosscheck", lambda params, timestep, figure=None: calls.append(
        ("joint", params, timestep, figure)) or CASES[:1])
    monkeypatch.setattr(crosscheck, "run_crosscheck_robot", lambda robot, timestep: calls.append(
        ("arm", robot, timestep)) or CASES[1:])
    monkeypatch.setattr("mjilc.plants.pinocchio.import_pinocchio", lambda: None)  # the extra is not needed here
    monkeypatch.setattr("mjilc.servo.crosscheck.run_crosscheck_servo", lambda timestep: calls.append(
        ("servo", timestep)) or CASES)
    assert crosscheck_cases(timestep=1e-4, figure="f.png") == CASES[:1]
    assert crosscheck_cases("single_joint", 3e-4) == CASES[:1]
    assert crosscheck_cases(None, 3e-4) == CASES[:1]  # None: the default's former spelling, kept for old callers
    assert crosscheck_cases("two_link", 2e-4) == CASES[1:]
    assert crosscheck_cases("xl330", 5e-5) == CASES
    assert calls == [("joint", crosscheck.JointParams(), 1e-4, "f.png"), ("joint", crosscheck.JointParams(), 3e-4, None),
                     ("joint", crosscheck.JointParams(), 3e-4, None), ("arm", "two_link", 2e-4), ("servo", 5e-5)]


@pytest.mark.parametrize("name", ["bogus", "", "PUMA560"])
def test_an_unknown_name_is_one_line_before_anything_runs(monkeypatch, name):
    monkeypatch.setattr(crosscheck, "run_crosscheck_robot", lambda *a: pytest.fail("ran the arm's cases"))
    monkeypatch.setattr(crosscheck, "run_crosscheck", lambda *a, **k: pytest.fail("ran the joint's cases"))
    with pytest.raises(ConfigError, match=rf"unknown robot {name!r}; choose one of \['single_joint', 'puma560', "
                                          r"'two_link', 'xl330'\]"):
        crosscheck_cases(name)


@pytest.mark.parametrize("name", ["puma560", "two_link", "xl330"])
def test_a_figure_of_a_suite_that_draws_none_is_one_line(name):
    with pytest.raises(ConfigError, match=rf"--figure is the single joint's LuGre figure; {name!r} draws none"):
        suite(name, figure="f.png")
    assert suite("single_joint", figure="f.png") is SUITES["single_joint"]


def test_the_cli_names_the_single_joint_like_any_table(monkeypatch, capsys):
    # `mjilc crosscheck` and `--robot single_joint` are the one suite; its rows and format as the library's
    calls = []
    monkeypatch.setattr(crosscheck, "run_crosscheck", lambda params, timestep, figure=None: calls.append(
        (timestep, figure)) or CASES)
    assert main(["crosscheck"]) == 1  # one row fails
    plain = capsys.readouterr().out
    assert main(["crosscheck", "--robot", "single_joint", "--timestep", "5e-5"]) == 1
    named = capsys.readouterr().out
    assert plain == named == format_table(CASES) + "\n1 passed, 1 failed\n"
    assert calls == [(1e-4, None), (5e-5, None)]
    assert main(["crosscheck", "--robot", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown robot 'nope'; choose one of" in err[0], err
