"""MuJoCo's instability counters of a lock-step batch carried back to each member's plant (docs/faults.md,
"Physics sanity").

`mujoco.batch.Batch` steps rows of states, not the plants' own MjData, and keeps each simulation's warning
counters in `Batch.warning`, an (nsim, mjNWARNING, 2) int32 array of (lastinfo, number). MuJoCo resets a row
after a non-finite or huge acceleration, position, velocity or control and goes on, as `mj_step` does on one
MjData; without the counters a member's trial would look like a reset joint's, not the loop's.
`carry_back(batch, plants)` adds row i's counts to plant i's `data.warning` when the batch ends, so that
`mjilc.sanity.check_trial` sees them as for a serial trial (every plant's `reset` zeroes them, so they count
one trial).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["carry_back"]


def carry_back(batch: Any, plants: Sequence[Any]) -> None:
    """Add the batch's per-row warning counters (row i = plants[i]) to each plant's MjData counters."""
    counters = getattr(batch, "warning", None)
    if counters is None:
        return
    counters = np.asarray(counters)
    for i, plant in enumerate(plants):
        data = getattr(plant, "data", None)
        if data is None or i >= counters.shape[0]:
            continue
        for w in np.flatnonzero(counters[i, :, 1]).tolist():
            stat = data.warning[w]
            stat.number = int(stat.number) + int(counters[i, w, 1])
            stat.lastinfo = int(counters[i, w, 0])
