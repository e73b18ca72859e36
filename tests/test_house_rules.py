"""Rules that keep the house as docs/architecture.md describes it, read from the source with `ast`:

* no module, function or class named `arm_*` / `*_arm` outside the robot description (`mjilc/model/robot.py`):
  the single joint and the arm are one robot model, and a name that says "arm" says there is a second path. The
  former names kept for old callers are allow-listed (`ALIASES`, and the former modules of `mjilc/_aliases.py`);
* the branches on "one joint or an arm" (`n == 1`, `n_joints > 1`, `x.n != 1`, `x.arm is None`, `robot is not
  None`) are each in `BRANCHES`, with the reason the one path needs them. Range checks (`n < 1`, `n >= 1`) accept
  every robot and are not branches. The list may only shrink; the goal is at most 8 (the scalar
  stepper, squeezing at the edge, the choice of figures), and it is not met yet: see docs/architecture.md,
  "Branches on the number of joints".
"""

from __future__ import annotations

import ast
import re
from collections import Counter
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "mjilc"
ARM_NAME = re.compile(r"^_?arm_|_arm$")
ROBOT_DESCRIPTION = {"model/robot.py"}
# former names kept for old callers (module-level assignments `old = new`), each documented as a former name
ALIASES = {("experiments/analyze.py", "arm_theory"), ("experiments/crosscheck.py", "run_crosscheck_arm")}

# (file, function) -> how many branch nodes it holds, and why; nothing may be added
BRANCHES = {
    ("analysis/lifted.py", "axis_learner_size"): (1, "a one-joint learner takes (N,) arrays, an arm's (N, n)"),
    ("cli.py", "_crosscheck"): (1, "the arm's cross-check table (`--robot`) or the joint's"),
    ("control/batch.py", "run_episodes"): (2, "the scalar stepper of a one-joint member (Python floats)"),
    ("control/batch.py", "_lockstep"): (1, "the scalar stepper of a one-joint member (Python floats)"),
    ("control/episode.py", "signal"): (3, "squeezing at the edge: (N,) for one joint, (N, n) for an arm"),
    ("control/episode.py", "measurement_noise"): (1, "squeezing at the edge: one joint's noise is (N,)"),
    ("control/episode.py", "_initial_state"): (2, "squeezing at the edge: a scalar start for one joint"),
    ("control/episode.py", "serial_episode"): (1, "squeezing at the edge: the Episode of one joint is (N,)"),
    ("control/feedback.py", "_per_joint"): (1, "a gain per joint: a float for one joint (the scalar stepper)"),
    ("control/feedback.py", "PD.reset"): (1, "the scalar stepper: one joint's state is a float"),
    ("control/feedback.py", "PID.reset"): (2, "the scalar stepper: one joint's state is a float"),
    ("control/feedforward.py", "resolve"): (1, "eq. 32's inertia feed-forward is the one-joint default"),
    ("experiments/crosscheck.py", "crosscheck_cases"): (1, "the joint's cases or a named arm's"),
    ("experiments/crosscheck.py", "crosscheck_table"): (1, "the joint's table or a named arm's"),
    ("experiments/runner.py", "plant_friction_of"): (1, "the plant's friction: one law, or one per joint"),
    ("experiments/runner.py", "per_joint_outputs"): (1, "per-joint CSV columns exist only for an arm"),
    ("experiments/runner.py", "check_convergence"): (1, "the convergence check of the lifted joint or of the arm"),
    ("experiments/runner.py", "_write_outputs"): (1, "the arm's recording shows its bodies (the choice of figures)"),
    ("io/config.py", "Experiment.joint"): (1, "the single joint's view of the experiment"),
    ("io/config.py", "Experiment.friction"): (1, "the single joint's view of the experiment"),
    ("io/config.py", "Experiment.arm"): (1, "the arm's view of the experiment"),
    ("io/config.py", "_check_robot_keys"): (1, "keys that only an arm (or only the joint) reads are refused"),
    ("io/config.py", "_check_magnitudes"): (1, "the joint's magnitude bounds"),
    ("io/plots.py", "figure_names"): (1, "the choice of figures"),
    ("io/plots.py", "experiment_figures"): (1, "the choice of figures"),
    ("learning/approach.py", "_per_axis"): (1, "an arm learns per axis"),
    ("model/robot.py", "Robot.joint_params"): (1, "the one-link robot's JointParams view"),
    ("model/sensors.py", "Encoder.noise_variance"): (1, "squeezing at the edge: a float for one joint"),
    ("plants/choice.py", "plant_for"): (1, "the one place that chooses the plant class"),
    ("plants/stickslip.py", "StickSlipArm.step"): (1, "squeezing at the edge: a float in, a float out"),
    ("plants/stickslip.py", "StickSlipArm._vector"): (1, "squeezing at the edge: a float in, a float out"),
    ("experiments/runner.py", "_norm_optimal_guard"): (1, "the lifted joint's guard or the arm's per-axis guard"),
    ("io/config.py", "_drive_limit"): (1, "the drive limit against the joint's or each axis's feed-forward need"),
    ("plants/drive.py", "ClippedDrive.__init__"): (1, "squeezing at the edge: a float bound for one joint"),
    ("plants/drive.py", "ClippedDrive.clip"): (1, "squeezing at the edge: a float in, a float out"),
    ("plants/mujoco.py", "actuator_names"): (1, "the one-link asset's actuator name or an arm's per joint"),
    ("plants/mujoco.py", "edit_spec"): (1, "the one-link asset's laws or an arm's per joint"),
}


def _is_n(e: ast.expr) -> bool:
    return (isinstance(e, ast.Name) and e.id in ("n", "n_joints")) or (
        isinstance(e, ast.Attribute) and e.attr in ("n", "n_joints"))


def _is_one(e: ast.expr) -> bool:
    return isinstance(e, ast.Constant) and type(e.value) is int and e.value == 1


def _is_arm_or_robot(e: ast.expr) -> bool:
    return (isinstance(e, ast.Attribute) and e.attr in ("arm", "robot")) or (isinstance(e, ast.Name) and e.id == "robot")


def is_branch(node: ast.AST) -> bool:
    """`n == 1`, `n != 1`, `n > 1` (either side) on `n`, `n_joints`, `.n`, `.n_joints`, or `is (not) None` on
    `.arm`, `.robot`, `robot`."""
    if not (isinstance(node, ast.Compare) and len(node.ops) == 1):
        return False
    left, right, op = node.left, node.comparators[0], node.ops[0]
    if isinstance(op, (ast.Eq, ast.NotEq, ast.Gt)):
        return (_is_n(left) and _is_one(right)) or (_is_one(left) and _is_n(right))
    if isinstance(op, (ast.Is, ast.IsNot)):
        return _is_arm_or_robot(left) and isinstance(right, ast.Constant) and right.value is None
    return False


def branches(root: Path = PKG) -> Counter:
    """(file, qualified function) -> the number of branch nodes in it."""
    found: Counter = Counter()
    for path in sorted(root.rglob("*.py")):
        def walk(node: ast.AST, where: str) -> None:
            for child in ast.iter_child_nodes(node):
                inner = where
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    inner = f"{where}.{child.name}" if where else child.name
                if is_branch(child):
                    found[(path.relative_to(root).as_posix(), where)] += 1
                walk(child, inner)
        walk(ast.parse(path.read_text(encoding="utf-8")), "")
    return found


def arm_names(root: Path = PKG) -> list[tuple[str, str]]:
    """(file, name) of every module, function, class and module-level assignment named arm_* / *_arm."""
    out = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if ARM_NAME.search(path.stem):
            out.append((rel, path.stem))
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and ARM_NAME.search(node.name):
                out.append((rel, node.name))
        for node in tree.body:
            if isinstance(node, ast.Assign):
                out += [(rel, t.id) for t in node.targets if isinstance(t, ast.Name) and ARM_NAME.search(t.id)]
    return out


def test_no_arm_names_outside_the_robot_description():
    found = [(f, n) for f, n in arm_names() if f not in ROBOT_DESCRIPTION and (f, n) not in ALIASES]
    assert not found, f"names that make the arm a second path (one robot model: rename them): {found}"


def test_the_alias_names_exist():
    # an allow-listed alias that is gone is removed from the list
    assert ALIASES <= set(arm_names())


def test_the_former_arm_modules_are_aliases_only():
    from mjilc._aliases import ALIASES as MODULES

    former = [old for old in MODULES if ARM_NAME.search(old.rpartition(".")[2])]
    assert {"mjilc.experiments.arm_ablation", "mjilc.experiments.arm_theory"} <= set(former)
    assert not any((PKG.parent / (old.replace(".", "/") + ".py")).exists() for old in former)


def test_every_branch_on_the_number_of_joints_is_listed():
    found = branches()
    new = {k: v for k, v in found.items() if v > BRANCHES.get(k, (0, ""))[0]}
    assert not new, ("branches on one joint vs an arm that are not in BRANCHES (make the joint and the arm one "
                     f"path): {new}")
    gone = {k: v[0] for k, v in BRANCHES.items() if found.get(k, 0) < v[0]}
    assert not gone, f"fewer branches than listed (lower the count in BRANCHES): {gone}"
    assert sum(c for c, _ in BRANCHES.values()) == sum(found.values())


def test_the_rules_see_what_they_forbid(tmp_path):
    (tmp_path / "arm_thing.py").write_text(
        "def f(robot, n):\n    if n == 1 or 1 != robot.n_joints or robot is None:\n        pass\n"
        "    if n < 1 or n >= 1:\n        pass\n\n\ndef for_arm():\n    pass\n\n\nold_arm = f\n")
    assert branches(tmp_path) == Counter({("arm_thing.py", "f"): 3})
    assert arm_names(tmp_path) == [("arm_thing.py", "arm_thing"), ("arm_thing.py", "for_arm"),
                                   ("arm_thing.py", "old_arm")]
