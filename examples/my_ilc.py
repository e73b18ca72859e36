"""A user's ILC update (README, "Python API"): conventional ILC without Q, u_{k+1}[n] = u_k[n] + gamma e_k[n + delta].

Run from TOML with kind = "my_ilc.py:PlainILC" (a path relative to the experiment file), or
kind = "my_ilc:PlainILC" with this folder on PYTHONPATH.
"""

import numpy as np


class PlainILC:
    """u_{k+1}[n] = u_k[n] + gamma e_k[n + delta]; the last delta samples keep their input (no error is known
    beyond the trial). From TOML, mjilc passes T [s], N, n_joints and model as keywords; this law needs none."""

    def __init__(self, gamma=0.5, delta=2, *, T=None, N=None, n_joints=1, model=None):
        if not isinstance(delta, int) or delta < 0:
            raise ValueError(f"delta must be an integer >= 0, got {delta!r}")
        self.gamma, self.delta = float(gamma), delta

    def update(self, u, e):
        u_next = np.array(u, dtype=float)
        u_next[: len(u_next) - self.delta] += self.gamma * np.asarray(e)[self.delta:]
        return u_next
