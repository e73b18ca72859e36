"""A saturating drive: the torque is clipped to [u_min, u_max] before it reaches the plant (`[plant] u_max`).

The clip sits in the loop, between the controller and the plant, as a wrapper around any single-joint plant
(`mjilc.core.Plant`) or arm (per joint: one limit for every joint or one per joint), the same for the exact
plants and for MuJoCo. Why not MuJoCo's own `ctrlrange`: the exact
plants have no actuator to clip, and one clip for both plants keeps the two comparable sample for sample; the
loop's `Episode.u` stays the torque the controller asked for (the constrained ILC's `u_total` needs the request,
docs/constrained.md). The cost: a clipped plant offers no lock-step stepper (`lockstep()`), so its trials run
through the batch's generic per-member path (the same arithmetic, one member at a time).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import finite, require
from ..model.edge import joint_value

__all__ = ["ClippedDrive", "drive_limits"]


def drive_limits(u_min: Any, u_max: Any) -> tuple[float, float] | None:
    """(u_min, u_max) [N m] of a drive limit, None for none; `u_max` alone is the symmetric limit +-u_max.
    Refuses non-finite values, u_max <= 0 alone, and u_min >= u_max."""
    if u_max is None:
        require(u_min is None, f"plant.u_min = {u_min!r} N m needs plant.u_max too (the limit's upper side)")
        return None
    hi = finite("plant.u_max", u_max, "N m")
    if u_min is None:
        require(hi > 0, f"plant.u_max = {hi!r} N m alone is the symmetric limit +-u_max and must be > 0")
        return -hi, hi
    lo = finite("plant.u_min", u_min, "N m")
    require(lo < hi, f"plant.u_min = {lo!r} N m is not below plant.u_max = {hi!r} N m; the lower limit must be "
                     "the smaller")
    return lo, hi


class ClippedDrive:
    """`plant` behind a drive that clips the torque to [u_min, u_max] [N m] (module docstring). Everything but
    `step` and `lockstep` is the wrapped plant's. For an arm (`plant.n_joints` = n > 1) the clip is per joint:
    u_min and u_max are each a number (every joint) or a sequence of n (one per joint), held as (n,) arrays."""

    def __init__(self, plant: Any, u_min: Any, u_max: Any) -> None:
        n = int(getattr(plant, "n_joints", 1))
        self.plant, self.n_joints = plant, n
        require(u_max is not None, "ClippedDrive needs a limit u_max")
        # each side: one value for every joint or n (one per joint), each checked by `drive_limits` as given
        sides = [[None] * n if x is None else list(np.asarray(x, dtype=object).reshape(-1)) for x in (u_min, u_max)]
        require(all(len(s) in (1, n) for s in sides), f"the drive limit needs one number or {n} (one per joint), "
                                                      f"got u_min = {u_min!r}, u_max = {u_max!r}")
        lo, hi = (np.broadcast_to(np.array(s + [None], dtype=object)[:-1], (n,)) for s in sides)  # (None: 1-D)
        pairs = [drive_limits(a, b) for a, b in zip(lo, hi)]  # finite, u_min < u_max, +-u_max alone
        require(None not in pairs, "ClippedDrive needs a limit u_max for every joint")
        pairs = np.array(pairs, dtype=float)  # (n, 2)
        self._lo, self._hi = pairs[:, 0].copy(), pairs[:, 1].copy()
        self.u_min, self.u_max = joint_value(self._lo, n), joint_value(self._hi, n)  # floats for one joint

    def __getattr__(self, name: str) -> Any:
        if name == "plant":  # not yet set (copy, deepcopy, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.plant, name)

    def lockstep(self) -> None:
        """No fast stepper: the clip is in `step`, which the lanes would bypass."""
        return None

    def clip(self, torque: Any) -> Any:
        """min(max(torque, u_min), u_max) (per joint on an arm: an (n,) array); a non-finite torque is passed on
        for the plant to refuse."""
        if self.n_joints > 1:
            t = np.asarray(torque, dtype=float).reshape(self.n_joints)
            return np.where(np.isfinite(t), np.clip(t, self._lo, self._hi), t)
        # the scalar stepper: one joint's torque in Python floats, every sample (NumPy's clip costs ~10x as much)
        t = float(np.asarray(torque, dtype=float).reshape(-1)[0])
        return t if not math.isfinite(t) else min(max(t, self.u_min), self.u_max)

    def step(self, torque: Any, duration: float) -> tuple[Any, Any]:
        return self.plant.step(self.clip(torque), duration)

    def describe(self) -> dict:
        inner = self.plant.describe() if hasattr(self.plant, "describe") else {"plant": type(self.plant).__name__}
        return {**inner, "u_min": np.asarray(self.u_min).tolist(), "u_max": np.asarray(self.u_max).tolist()}
