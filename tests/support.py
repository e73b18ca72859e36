"""Data shared by the output tests (plots, recordings): short learning runs on the exact plant."""

import numpy as np

import mjilc
from mjilc import reference
from mjilc import Approach, learn


def paper_friction(v):
    """The paper plant's friction f_c sign(v) + f_v v [N m] at v [rad/s]."""
    return 0.2 * np.sign(v) + 0.01 * np.asarray(v)


def short_results(iterations: int) -> dict:
    """I, II-1 and III-1 on the paper reference, seed 0."""
    ref = reference.paper()
    approaches = (Approach("conventional", name="I"), Approach("parametric", name="II-1"),
                  Approach("combined", name="III-1"))
    return {a.name: learn(a, plant=mjilc.AnalyticJoint(), reference=ref, iterations=iterations, seed=0)
            for a in approaches}
