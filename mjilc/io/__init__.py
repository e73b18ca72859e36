"""In and out: the experiment file's keys (`schema`), its reading into an `Experiment` (`config`), the
output folder (`outputs`), the Rerun recordings (`record`), the figures (`plots`) and the progress bar
(`progress`)."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'Experiment': 'config',
    'build': 'config',
    'load': 'config',
    'paper_experiment': 'config',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['Experiment', 'build', 'load', 'paper_experiment']
