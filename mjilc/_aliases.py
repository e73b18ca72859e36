"""The former module paths of mjilc, kept working without a file per old name (docs/architecture.md, "Old
paths").

`ALIASES` maps each former dotted module name to the module that now holds its code. `install()` (called by
`mjilc/__init__.py`) puts `AliasFinder` on `sys.meta_path`: importing a former name imports the new module and
binds the SAME module object under the old name, so `import mjilc.loop`, `from mjilc.batch import run_episodes`
and `mjilc.loop is mjilc.control.loop` all hold, and `python -m mjilc.experiments.arm_ablation` runs the new
module's code as `__main__` (the finder's loader offers `get_code`, what `runpy` asks for). Nothing here imports
numpy or any module of mjilc until an old name is imported.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import CodeType, ModuleType

#: former module name -> the module that holds its code now
ALIASES: dict[str, str] = {
    "mjilc.robots": "mjilc.model.robot",
    "mjilc.sensors": "mjilc.model.sensors",
    "mjilc.drift": "mjilc.plants.drift",
    "mjilc.plants.pinocchio_arm": "mjilc.plants.pinocchio",
    "mjilc.plants.reference_arm": "mjilc.plants.reference",
    "mjilc.plants.joint_friction": "mjilc.model.friction",
    "mjilc.params": "mjilc.control.feedback",
    "mjilc.feedback": "mjilc.control.feedback",
    "mjilc.controllers": "mjilc.control.feedforward",
    "mjilc.arm_control": "mjilc.control.design",
    "mjilc.reference": "mjilc.control.reference",
    "mjilc.episode": "mjilc.control.episode",
    "mjilc.loop": "mjilc.control.loop",
    "mjilc.batch": "mjilc.control.batch",
    "mjilc.lifted": "mjilc.analysis.lifted",
    "mjilc.arm_lifted": "mjilc.analysis.linearised",
    "mjilc.guard": "mjilc.analysis.guard",
    "mjilc.stability": "mjilc.analysis.stability",
    "mjilc.ilc": "mjilc.learning.ilc",
    "mjilc.ilc_constrained": "mjilc.learning.constrained",
    "mjilc.ilc_gradient": "mjilc.learning.gradient",
    "mjilc.friction": "mjilc.learning.friction_model",
    "mjilc.arm_learning": "mjilc.learning.per_axis",
    "mjilc.approach": "mjilc.learning.approach",
    "mjilc.driver": "mjilc.learning.driver",
    "mjilc.schema": "mjilc.io.schema",
    "mjilc.config": "mjilc.io.config",
    "mjilc.outputs": "mjilc.io.outputs",
    "mjilc.record": "mjilc.io.record",
    "mjilc.plots": "mjilc.io.plots",
    "mjilc.progress": "mjilc.io.progress",
    "mjilc.experiments.arm_ablation": "mjilc.experiments.ablation",
    "mjilc.experiments.arm_theory": "mjilc.experiments.theory",
    "mjilc.limits": "mjilc.model.limits",
    "mjilc.batch_warnings": "mjilc.control.batch_warnings",
    "mjilc.disk": "mjilc.io.disk",
    "mjilc.endings": "mjilc.io.endings",
}


class AliasLoader(importlib.abc.Loader):
    """Loads a former name as the module that holds its code now (the same object, its own `__spec__` kept)."""

    def __init__(self, target: str) -> None:
        self.target = target
        self._spec: importlib.machinery.ModuleSpec | None = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.target)
        self._spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        # the import system set module.__spec__ to the alias's spec: give the module its own back
        module.__spec__ = self._spec

    def get_code(self, fullname: str) -> CodeType | None:
        """The new module's code, for `python -m OLD.NAME` (runpy runs it as `__main__`)."""
        spec = importlib.util.find_spec(self.target)
        if spec is None or spec.loader is None:
            raise ImportError(f"{fullname}: its new module {self.target} has no loader")
        return spec.loader.get_code(self.target)  # type: ignore[attr-defined]

    def is_package(self, fullname: str) -> bool:
        return False


class AliasFinder(importlib.abc.MetaPathFinder):
    """Finds the former names of `ALIASES` (and nothing else)."""

    def find_spec(self, fullname: str, path=None, target=None) -> importlib.machinery.ModuleSpec | None:
        new = ALIASES.get(fullname)
        if new is None:
            return None
        # the new module's file as the origin: `python -m OLD.NAME` shows it as argv[0], as `python -m NEW.NAME` does
        found = importlib.util.find_spec(new)
        return importlib.machinery.ModuleSpec(fullname, AliasLoader(new), origin=found.origin if found else None)


def install() -> None:
    """Put one `AliasFinder` on `sys.meta_path` (idempotent)."""
    if not any(isinstance(f, AliasFinder) for f in sys.meta_path):
        sys.meta_path.append(AliasFinder())


__all__ = ["ALIASES", "AliasFinder", "AliasLoader", "install"]
