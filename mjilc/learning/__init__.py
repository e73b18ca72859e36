"""Learning: the ILC updates (`ilc`, `constrained`, `gradient`), the per-axis learners of an arm
(`per_axis`), the friction models (`friction_model`), an approach composed of parts (`approach`) and the
iteration driver (`driver`)."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'Approach': 'approach',
    'ConstrainedILC': 'constrained',
    'ConventionalILC': 'ilc',
    'FrictionLearner': 'approach',
    'FrictionModel': 'friction_model',
    'GradientILC': 'gradient',
    'Learner': 'driver',
    'LearningResult': 'driver',
    'ModelFreeILC': 'gradient',
    'NormOptimalILC': 'ilc',
    'drive': 'driver',
    'learn': 'driver',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['Approach', 'ConstrainedILC', 'ConventionalILC', 'FrictionLearner', 'FrictionModel', 'GradientILC', 'Learner', 'LearningResult', 'ModelFreeILC', 'NormOptimalILC', 'drive', 'learn']
