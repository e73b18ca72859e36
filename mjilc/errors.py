"""Exceptions raised for bad input and for runs that cannot go on.

`ConfigError` is a `ValueError` whose message is one line naming the offending value and the fix; the CLI
prints that line and exits with status 2 (``--debug`` shows the traceback).

`PluginError` (a `ConfigError`) is a user's class (an ILC update, a friction learner, a plant) that raised,
exited or returned a wrong value (`mjilc.plugin`): found before the first trial (construction, signature,
options) it is bad input, exit 2; during a run `mjilc.learning.driver.drive` ends the run with status "failed" (exit 1),
the iterations done kept. `SimulationError` is physics that cannot be trusted (MuJoCo flagged the simulation
unstable, the integrator failed, a state left the bound derived from the reference): the run ends "failed"
(docs/faults.md, "Physics sanity").
"""

from __future__ import annotations

import math
from typing import Any


class ConfigError(ValueError):
    """Invalid parameter, configuration, argument or input file. The message is one line.

    A `ValueError`, raised before anything runs: the message names the offending value and the fix, and the CLI
    prints it as one line and exits with status 2 (module docstring).

    Parameters
    ----------
    message : str
        The one-line explanation: which value is wrong, what it was, and what to give instead.

    Examples
    --------
    >>> from mjilc import ConfigError, JointParams
    >>> try:
    ...     JointParams(J=-1.0)
    ... except ConfigError as e:
    ...     print(e)
    J must be > 0, got -1.0 kg m^2; use the joint's inertia about its axis
    >>> issubclass(ConfigError, ValueError)
    True
    """


class PluginError(ConfigError):
    """A user's plug-in misbehaved; the message is one line naming the class, the method and the problem."""


class SimulationError(RuntimeError):
    """The simulation of a trial cannot be trusted; the message is one line naming the sample and the cause."""


def require(condition: bool, message: str) -> None:
    """Raise `ConfigError(message)` unless `condition` holds."""
    if not condition:
        raise ConfigError(message)


def finite(name: str, value: Any, unit: str = "") -> float:
    """Return `value` as a float, or raise `ConfigError` naming `name` if it is not a finite real number."""
    suffix = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.isrealobj(value) and not isinstance(value, np.bool_):
                value = float(value)
            else:
                raise TypeError
        except TypeError:
            raise ConfigError(f"{name} must be a real number, got {value!r}{suffix}") from None
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{name} must be finite, got {value!r}{suffix}")
    return value


__all__ = ["ConfigError", "PluginError", "SimulationError", "finite", "require"]
