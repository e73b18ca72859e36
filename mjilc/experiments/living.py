"""Living friction: the studies behind the README section of that name.

- `drift_study(exp, plant_kind)`: every approach of `exp` on its own drifting plant; per approach the error norms,
  the true f_c, f_v and temperature per trial (`mjilc.plants.drift.DriftingPlant.records`) and the learned f_c.
- `reversal_mask(reference, half_width)`, `reversal_share(episode, mask)`: how much of a trial's remaining error
  sits at the reversals. A reversal is a sign change of the reference velocity r'; its window is the samples
  within `half_width` seconds of the crossing instant (linear interpolation between the two samples of opposite
  sign). The share is sum over the window of (r - x)^2 over the sum over the trial (x noise-free): 1 when all
  error is there, the window's fraction of the samples when the error is spread evenly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..io.config import Experiment
from ..learning.driver import drive
from ..errors import finite, require
from .runner import learners_for

__all__ = ["drift_study", "reversal_crossings", "reversal_mask", "reversal_share"]


def reversal_crossings(reference) -> np.ndarray:
    """The instants [s] where r' changes sign (single joint), interpolated linearly between samples."""
    v, t = np.asarray(reference.velocity, dtype=float), np.asarray(reference.t, dtype=float)
    require(v.ndim == 1, "reversal windows are defined for one joint")
    nz = np.flatnonzero(v != 0.0)
    out = []
    for a, b in zip(nz[:-1], nz[1:]):
        if np.sign(v[a]) != np.sign(v[b]):
            out.append(t[a] + (t[b] - t[a]) * v[a] / (v[a] - v[b]))
    return np.array(out)


def reversal_mask(reference, half_width: float) -> np.ndarray:
    """(N,) bool: samples within `half_width` [s] of a reversal of the reference (module docstring)."""
    w = finite("half_width", half_width, "s")
    require(w > 0, f"half_width must be > 0, got {w!r} s")
    t = np.asarray(reference.t, dtype=float)
    mask = np.zeros(t.size, dtype=bool)
    for tc in reversal_crossings(reference):
        mask |= np.abs(t - tc) <= w + 1e-9  # 1e-9 s of slack: a window of k T holds its 2k + 1 samples
    return mask


def reversal_share(episode, mask: np.ndarray) -> float:
    """sum_mask (r - x)^2 / sum (r - x)^2 of one trial (noise-free x); 0 for a trial without error."""
    e2 = np.square(np.asarray(episode.r) - np.asarray(episode.x))
    total = float(e2.sum())
    return float(e2[mask].sum()) / total if total > 0 else 0.0


def drift_study(exp: Experiment, plant_kind: str | None = None) -> dict[str, dict[str, Any]]:
    """Run `exp` (with `[plant.drift]`) and return approach name -> {"norms", "records", "learned_fc",
    "episodes"}; `learned_fc[k]` is the first coefficient of the estimate in effect in trial k (nan before the
    first estimate)."""
    require(exp.drift is not None, f"experiment {exp.name!r} has no [plant.drift]")
    learners = learners_for(exp, plant_kind or exp.plant_kind)
    outcome = drive(learners, exp.iterations)
    out = {}
    for L in learners:
        res = L.result(outcome.done)
        learned = [float(np.ravel(th)[0]) if th is not None else float("nan") for th in res.thetas]
        out[L.approach.name] = {"norms": res.error_norms, "records": L.plant.records()[:outcome.done],
                                "learned_fc": np.array(learned), "episodes": res.episodes}
    return out
