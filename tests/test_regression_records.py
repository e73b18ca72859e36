"""`paper`, `run` and `sweep` give the numbers they gave before the one-robot refactoring (docs/architecture.md),
bit for bit (rtol = 0).

The records in tests/data/regression/ were made by `scripts/make_regression_records.py` on the commit before the
refactoring (main 31069ec); every CSV is compared as text (floats are written with repr, so equal text is equal
doubles) and every JSON summary entry except wall times, versions and the list of files written. The suite
reruns a fast subset that still covers each plant kind the commands use (MuJoCo and exact single joint with
Coulomb, asymmetric and LuGre friction, the arm, a sweep); `python scripts/make_regression_records.py --check`
reruns all of them (about 2 min on one core).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("make_regression_records", ROOT / "scripts" / "make_regression_records.py")
records = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(records)

# the paper itself is in tests/test_paper_regression.py's command as well; here every output file of it is held
FAST = ("paper", "run-asymmetric", "run-lugre", "run-puma560-pid", "sweep-sweep")


def test_every_case_has_a_record():
    missing = [name for name in records.cases() if not (records.RECORDS / name).is_dir()]
    assert not missing, f"no record for {missing}; run scripts/make_regression_records.py on the reference commit"
    for name in records.cases():
        files = records.read(name)
        assert any(rel.endswith(".csv") for rel in files) and any(rel.endswith(".json") for rel in files), name


@pytest.mark.parametrize("name", FAST)
def test_outputs_are_bit_identical_to_the_record(name):
    assert records.differences(name) == []
