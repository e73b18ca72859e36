"""The linear theory of the loop: the dense criteria (`criteria`), the lifted models (`lifted`), the
coupled arm linearised about its trajectory (`linearised`), the matrix-free guard (`guard`) and the
feedback loop's stability (`stability`). The names of the former `mjilc.analysis` module (the criteria)
are re-exported here."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'Convergence': 'criteria',
    'GuardReport': 'guard',
    'LinearisedLoop': 'linearised',
    'LoopModel': 'lifted',
    'analyze_conventional': 'criteria',
    'frequency_criterion': 'guard',
    'lifted_tr': 'lifted',
    'lifted_tu': 'lifted',
    'linearise': 'linearised',
    'loop_model': 'lifted',
    'measured_rate': 'criteria',
    'plant_zoh': 'lifted',
    'spectral_radius': 'criteria',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['Convergence', 'GuardReport', 'LinearisedLoop', 'LoopModel', 'analyze_conventional', 'frequency_criterion', 'lifted_tr', 'lifted_tu', 'linearise', 'loop_model', 'measured_rate', 'plant_zoh', 'spectral_radius']
