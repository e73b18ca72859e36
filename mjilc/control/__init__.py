"""The closed loop: the feedback laws and the controller's design (`feedback`: PD, PID, `ControllerDesign`),
the feed-forward (`feedforward`), the arm's PID design and references (`design`), the references
(`reference`), the Episode record (`episode`), `run_episode` (`loop`) and `run_episodes` (`batch`)."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'ControllerDesign': 'feedback',
    'ControllerParams': 'feedback',
    'Episode': 'episode',
    'InertiaFeedForward': 'feedforward',
    'InverseDynamicsFeedForward': 'feedforward',
    'NoFeedForward': 'feedforward',
    'PD': 'feedback',
    'PID': 'feedback',
    'Reference': 'reference',
    'design_pid': 'design',
    'run_episode': 'loop',
    'run_episodes': 'batch',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['ControllerDesign', 'ControllerParams', 'Episode', 'InertiaFeedForward', 'InverseDynamicsFeedForward', 'NoFeedForward', 'PD', 'PID', 'Reference', 'design_pid', 'run_episode', 'run_episodes']
