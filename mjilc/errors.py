"""Exceptions raised for bad input.

`ConfigError` is a `ValueError` whose message is one line naming the offending value and the fix; the CLI
prints that line and exits with status 2 (``--debug`` shows the traceback).
"""

from __future__ import annotations

import math
from typing import Any


class ConfigError(ValueError):
    """Invalid parameter, configuration, argument or input file. The message is one line."""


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


__all__ = ["ConfigError", "finite", "require"]
