"""Rules that keep the house as docs/architecture.md describes it, read from the source with `ast`:

* no module, function or class named `arm_*` / `*_arm` outside the robot description (`mjilc/model/robot.py`):
  the single joint and the arm are one robot model, and a name that says "arm" says there is a second path. The
  former names kept for old callers are allow-listed (`ALIASES`, and the former modules of `mjilc/_aliases.py`);
* the branches on "one joint or an arm" (`n == 1`, `n_joints > 1`, `x.n != 1`, `x.arm is None`, `robot is not
  None`) are each in `BRANCHES`, with the reason the one path needs them. Range checks (`n < 1`, `n >= 1`) accept
  every robot and are not branches. The list may only shrink and holds at most 8 (`GOAL`): the scalar
  stepper, squeezing at the edge, the choices of the plant class, of the figures and outputs and of the
  learner's loop model, and two preconditions of one-axis objects (docs/architecture.md, "Branches on the
  number of joints").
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

# (file, function) -> how many branch nodes it holds, and why; nothing may be added, and the total is held at or
# below `GOAL` (docs/architecture.md, "Branches on the number of joints")
BRANCHES = {
    # squeezing at the edge: the one place (mjilc/model/edge.py) that gives one joint's signals the shape (N,)
    # and its per-joint values Python floats; every caller (Episode.signal, measurement_noise, serial_episode,
    # the PD/PID state and gains, Encoder.noise_variance, StickSlipArm, ClippedDrive, the lock-step batch) uses it
    ("model/edge.py", "joint_shape"): (1, "squeezing at the edge: a sample of one joint is (), of n joints (n,)"),
    ("model/edge.py", "per_sample"): (1, "squeezing at the edge (the scalar stepper's floats): one joint's samples "
                                         "are Python floats, n joints' (n,) rows"),
    # the scalar stepper: a one-joint member's per-sample arithmetic in Python floats
    ("plants/drive.py", "ClippedDrive.clip"): (1, "the scalar stepper: one joint's torque clipped in Python floats "
                                                  "every sample (NumPy's clip costs ~10x as much)"),
    # the choices: of the plant class, of the figures and outputs, of the learner's loop model
    ("plants/choice.py", "plant_for"): (1, "the one place that chooses the plant class"),
    ("io/run_outputs.py", "run_outputs"): (1, "the choice of figures and outputs: the paper's figures and (N,) "
                                               "files for one joint, the per-joint ones for n (every writer, "
                                               "plant_friction_of and Experiment.arm follow what it names)"),
    ("learning/approach.py", "loops_of"): (1, "the one place that chooses the learner's loop, for its learners and "
                                              "its divergence guard: an arm's per axis, else the joint's PD loop"),
    # preconditions of one-axis objects: a refusal, not a second path
    ("analysis/lifted.py", "axis_learner_size"): (1, "a single-axis learner refuses n_joints != 1 (an arm: per axis)"),
    ("model/robot.py", "Robot.joint_params"): (1, "the one-link robot's JointParams view refuses an arm"),
}
GOAL = 8  # the scalar stepper, squeezing at the edge, the three choices, two preconditions
CEILING = 8  # the total today; lowered with every reduction, never raised (it reached GOAL)


def _is_n(e: ast.expr) -> bool:
    return (isinstance(e, ast.Name) and e.id in ("n", "n_joints")) or (
        isinstance(e, ast.Attribute) and e.attr in ("n", "n_joints"))


#: what `len(...)` counts one per joint: a robot's links and drives, a plant's friction laws, a learner's axes
PER_JOINT = ("links", "drives", "laws", "axes", "frictions")


def _is_len(e: ast.expr) -> bool:
    """`len(x)` of a per-joint collection (`PER_JOINT`, a name or an attribute): the number of joints."""
    if not (isinstance(e, ast.Call) and isinstance(e.func, ast.Name) and e.func.id == "len" and len(e.args) == 1):
        return False
    a = e.args[0]
    return (isinstance(a, ast.Name) and a.id in PER_JOINT) or (isinstance(a, ast.Attribute) and a.attr in PER_JOINT)


def _is_n_joints(e: ast.expr) -> bool:
    return (isinstance(e, ast.Name) and e.id == "n_joints") or (isinstance(e, ast.Attribute) and e.attr == "n_joints")


def _is_int(e: ast.expr, value: int) -> bool:
    return isinstance(e, ast.Constant) and type(e.value) is int and e.value == value


def _is_arm_or_robot(e: ast.expr) -> bool:
    return (isinstance(e, ast.Attribute) and e.attr in ("arm", "robot")) or (isinstance(e, ast.Name) and e.id == "robot")


#: predicates that say "one joint" (or "an arm") under another name, where a branch tests them: `x.one_link`,
#: `is_single(x)`, `single_joint` (`single_joint(J)` as a value builds a robot), and the code's own:
#: `per_joint_outputs(exp)` and `run_outputs(n)` (the one choice of outputs, when a test decides on it) and `_per_axis(ctx)` (an arm's learners per axis)
PREDICATES = ("one_link", "is_single", "single_joint", "is_one_joint", "single", "per_joint_outputs", "run_outputs",
              "_per_axis")

# (op, constant) pairs that single out one joint: n == 1, n != 1, n > 1 on any count of joints, and n_joints < 2,
# n_joints >= 2 on the named ones (a bare `n` >= 2 is also the samples' count)
_ONE_JOINT = {(ast.Eq, 1), (ast.NotEq, 1), (ast.Gt, 1)}
_NAMED = {(ast.Lt, 2), (ast.GtE, 2)}
_FLIP = {ast.Eq: ast.Eq, ast.NotEq: ast.NotEq, ast.Gt: ast.Lt, ast.Lt: ast.Gt, ast.GtE: ast.LtE, ast.LtE: ast.GtE}


def _is_predicate(e: ast.expr) -> bool:
    if isinstance(e, ast.Call):
        e = e.func
    return (isinstance(e, ast.Name) and e.id in PREDICATES) or (isinstance(e, ast.Attribute) and e.attr in PREDICATES)


def _tests(node: ast.AST) -> list[ast.expr]:
    """The expressions `node` decides on: an if/while/ternary/assert test, the operands of and/or/not."""
    if isinstance(node, (ast.If, ast.IfExp, ast.While, ast.Assert)):
        return [node.test]
    if isinstance(node, ast.BoolOp):
        return list(node.values)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        return [node.operand]
    return []


def is_branch(node: ast.AST, parent: ast.AST | None = None) -> bool:
    """A comparison that singles out one joint: `n == 1`, `n != 1`, `n > 1` (either side) on `n`, `n_joints`,
    `.n`, `.n_joints` or `len(...)` of a per-joint collection (`PER_JOINT`), `n_joints < 2`, `n_joints >= 2` on
    those but a bare `n`; `is (not) None` on `.arm`, `.robot`, `robot`; or a one-joint predicate (`PREDICATES`: `x.one_link`, `is_single(x)`, ...) that `parent` (an if, a ternary, and/or/not)
    decides on."""
    if _is_predicate(node) and parent is not None and any(t is node for t in _tests(parent)):
        return True
    if not (isinstance(node, ast.Compare) and len(node.ops) == 1):
        return False
    left, right, op = node.left, node.comparators[0], node.ops[0]
    if isinstance(op, (ast.Is, ast.IsNot)):
        return _is_arm_or_robot(left) and isinstance(right, ast.Constant) and right.value is None
    if isinstance(left, ast.Constant) and type(op) in _FLIP:  # 1 == n, 2 > n: read as n == 1, n < 2
        left, right, op = right, left, _FLIP[type(op)]()
    if not (isinstance(right, ast.Constant) and type(right.value) is int):
        return False
    key = (type(op), right.value)
    return ((_is_n(left) or _is_len(left)) and key in _ONE_JOINT) or \
        ((_is_n_joints(left) or _is_len(left)) and key in _NAMED)


def branches(root: Path = PKG) -> Counter:
    """(file, qualified function) -> the number of branch nodes in it."""
    found: Counter = Counter()
    for path in sorted(root.rglob("*.py")):
        def walk(node: ast.AST, where: str) -> None:
            for child in ast.iter_child_nodes(node):
                inner = where
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    inner = f"{where}.{child.name}" if where else child.name
                if is_branch(child, node):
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


def test_the_branch_list_only_shrinks_and_names_what_exists():
    # every listed entry is a function that exists and still branches (no stale entry), each with its reason
    found = branches()
    stale = [k for k in BRANCHES if found.get(k, 0) == 0]
    assert not stale, f"listed but gone (remove them from BRANCHES): {stale}"
    assert all(c >= 1 and reason for c, reason in BRANCHES.values())
    total = sum(c for c, _ in BRANCHES.values())
    assert total <= CEILING, f"{total} branch nodes, above the ceiling {CEILING} (the list may only shrink)"
    assert CEILING <= GOAL, f"the ceiling {CEILING} is above the goal {GOAL}: the list is held at the goal"


def test_the_rules_see_what_they_forbid(tmp_path):
    (tmp_path / "arm_thing.py").write_text(
        "def f(robot, n):\n    if n == 1 or 1 != robot.n_joints or robot is None:\n        pass\n"
        "    if n < 1 or n >= 1:\n        pass\n\n\ndef for_arm():\n    pass\n\n\nold_arm = f\n")
    assert branches(tmp_path) == Counter({("arm_thing.py", "f"): 3})
    assert arm_names(tmp_path) == [("arm_thing.py", "arm_thing"), ("arm_thing.py", "for_arm"),
                                   ("arm_thing.py", "old_arm")]


def test_the_rules_see_a_branch_under_another_name(tmp_path):
    # a predicate that means "one joint" is a branch wherever a test decides on it; a range check, a count of
    # samples and building a robot are not
    (tmp_path / "hidden.py").write_text(
        "def f(robot, x, n, N, J):\n"
        "    a = 1 if robot.one_link else 2\n"                       # 1: an attribute predicate in a ternary
        "    if is_single(robot) or not x.single_joint:\n"           # 2, 3: a call and an attribute, under or/not
        "        pass\n"
        "    if robot.n_joints < 2 or 2 <= x.n_joints:\n"            # 4, 5: n_joints < 2, n_joints >= 2 (flipped)
        "        pass\n"
        "    if len(robot.links) == 1 or len(x.drives) > 1 or len(laws) >= 2:\n"  # 6, 7, 8: joints via len(...)
        "        pass\n"
        "    while 1 == x.n:\n"                                      # 9: a constant on the left
        "        pass\n"
        "    assert n != 1\n"                                        # 10
        "    if n >= 2 or N < 2 or len(items) == 1 or n_joints >= 1:\n"  # samples, a list, a range: none
        "        pass\n"
        "    robot = single_joint(J)\n"                              # building a robot: none
        "    return robot.one_link\n")                              # read, not decided on: none
    assert branches(tmp_path) == Counter({("hidden.py", "f"): 10})
