"""Physics sanity of a trial: a simulation that cannot be trusted ends the run "failed", never "completed"
(docs/faults.md, "Physics sanity").

`check_trial` is called by `mjilc.learning.driver.Learner.learn_from` for every episode, serial or batched, after the
divergence test (a learner whose error grows is "diverged", as before). It raises `mjilc.errors.SimulationError`,
one line naming the approach, the sample and the cause, when

- MuJoCo flagged the plant's simulation unstable: the warning counters of its MjData (`data.warning`) for a
  non-finite or huge acceleration, position, velocity or control (mjWARN_BADQACC, BADQPOS, BADQVEL, BADCTRL)
  are non-zero. MuJoCo then resets the simulation to the model's initial state and goes on, so the trial's
  numbers are those of a reset joint, not of the loop. `mj_resetData` (every plant's `reset`) zeroes the
  counters, so they count this trial. The lock-step batch (`mjilc.control.batch`) steps rows of states whose counters
  `mjilc.control.batch_warnings.carry_back` adds to each member's MjData as the batch ends, so they are read the same;
- the position left the reference by more than `SPAN_FACTOR` = 100 times the reference's span (max - min over
  the trial, per joint, the largest joint's; floored at `MIN_SPAN` = 0.01 rad for a constant reference). A loop
  that tracks has an error of a fraction of the span; 100 spans is no tracking at all (unstable arm runs
  once came back "completed" with norms of 12.2 rad and 2,077 rad).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import SimulationError

SPAN_FACTOR = 100.0  # the bound on |x - r| in reference spans (module docstring)
MIN_SPAN = 0.01  # rad: the span of a constant reference, so that its bound is 1 rad
_BAD = ("mjWARN_BADQACC", "mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADCTRL")


def state_bound(r: np.ndarray) -> float:
    """SPAN_FACTOR x the reference's span [rad] (the largest joint's, at least MIN_SPAN)."""
    r = np.asarray(r, dtype=float)
    span = float(np.max(np.ptp(r.reshape(r.shape[0], -1), axis=0))) if r.size else 0.0
    return SPAN_FACTOR * max(span, MIN_SPAN)


def mujoco_warnings(plant: Any) -> dict[str, int]:
    """The non-zero instability counters of the plant's MjData (`plant.data`), {} for a plant without one."""
    data = getattr(plant, "data", None)
    warning = getattr(data, "warning", None)
    if warning is None:
        return {}
    import mujoco

    out = {}
    for name in _BAD:
        count = int(warning[int(getattr(mujoco.mjtWarning, name))].number)
        if count:
            out[name] = count
    return out


def check_trial(episode: Any, plant: Any, *, who: str, k: int) -> None:
    """Raise `SimulationError` if trial `k` of approach `who` cannot be trusted (module docstring)."""
    flagged = mujoco_warnings(plant)
    if flagged:
        counts = ", ".join(f"{n.removeprefix('mjWARN_')} x{c}" for n, c in flagged.items())
        raise SimulationError(f"approach {who!r}, trial {k}: MuJoCo flagged the simulation unstable ({counts}: a "
                              "non-finite or huge value, after which it resets the model); lower the gains, the "
                              "timestep or the torques")
    r = np.asarray(episode.r, dtype=float)
    x = np.asarray(episode.x, dtype=float)
    bound = state_bound(r)
    dev = np.abs(x - r).reshape(x.shape[0], -1).max(axis=1)
    bad = np.flatnonzero(~(dev <= bound))  # NaN counts as beyond
    if bad.size:
        i = int(bad[0])
        raise SimulationError(f"approach {who!r}, trial {k}: at sample {i} the position is {float(dev[i]):.4g} rad "
                              f"from the reference, beyond {SPAN_FACTOR:g} x its span ({bound:.4g} rad): the "
                              "simulation has blown up")


__all__ = ["MIN_SPAN", "SPAN_FACTOR", "check_trial", "mujoco_warnings", "state_bound"]
