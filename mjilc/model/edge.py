"""The edge of the one object model: where a one-joint robot's signals and values are squeezed.

Inside the library an n-joint robot's signal has n values per sample and a per-joint quantity n values. The
single joint (the paper's, n = 1) is the one-link case of that model, but at the library's edge its signals are
(N,) arrays and its per-joint values Python floats (the shape the paper's code, the records and the scalar
stepper use; Python floats are several times cheaper to compute with in a per-sample loop than NumPy scalars).
This module is the one place that squeezes (docs/architecture.md, "Branches on the number of joints"):

* `joint_shape(n)`: the trailing shape of one sample, () for one joint and (n,) for n, so a signal of N samples
  has shape (N, *joint_shape(n)): (N,) or (N, n);
* `per_sample(a, n)`: the N samples of such a signal as N Python floats (one joint) or N (n,) arrays, what a
  per-sample loop indexes;
* `joint_value(v, n)`: n per-joint values (shape (n,)) as a float for one joint or an (n,) array (a copy).

Examples
--------
>>> import numpy as np
>>> from mjilc.model.edge import joint_shape, joint_value, per_sample
>>> (5, *joint_shape(1)), (5, *joint_shape(3))
((5,), (5, 3))
>>> per_sample(np.array([1.0, 2.0]), 1)
[1.0, 2.0]
>>> [row.tolist() for row in per_sample(np.array([[1.0, 2.0], [3.0, 4.0]]), 2)]
[[1.0, 2.0], [3.0, 4.0]]
>>> joint_value(np.array([0.5]), 1), joint_value([0.5, 0.25], 2).tolist()
(0.5, [0.5, 0.25])
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["joint_shape", "joint_value", "per_sample"]


def joint_shape(n: int) -> tuple[int, ...]:
    """The shape of one sample of an n-joint signal at the edge: () for one joint, (n,) for n joints."""
    return () if n == 1 else (int(n),)


def per_sample(a: Any, n: int) -> list:
    """The samples of `a` (shape (N, *joint_shape(n)), or (N, 1) for one joint) as a list of N Python floats
    for one joint, or of N fresh (n,) float arrays (rows of a copy, so later writes to `a` do not reach them)."""
    if n == 1:
        return np.asarray(a, dtype=float).reshape(-1).tolist()
    return list(np.array(a, dtype=float).reshape(-1, int(n)))


def joint_value(v: Any, n: int) -> float | np.ndarray:
    """n per-joint values `v` (shape (n,), or a number for one joint) as the edge holds them: a Python float
    for one joint, an (n,) float array (a copy) for n joints."""
    return per_sample(np.reshape(np.asarray(v, dtype=float), (1, int(n))), n)[0]
