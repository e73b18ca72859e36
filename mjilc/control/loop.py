"""One closed-loop episode: `run_episode(plant, reference, ...)`, the B = 1 case of `mjilc.control.batch.run_episodes`.

The equations (feedback, feed-forward, learning inputs, noise, the friction measurement u_p) and the `Episode`
record are in `mjilc.control.episode`; this module re-exports them. Which stepper runs the episode is the plant's own
offer (`Plant.lockstep()`, `mjilc.core`): the scalar single-joint loop, the vectorised exact joint, MuJoCo's
batch, or the plant's own `step` one sample at a time; `run_episode(p, r)` is `run_episodes([p], [r])[0]` bit
for bit (docs/architecture.md).

Shapes: (N,) for one joint, (N, n) for n joints (`Episode.as_2d` gives (N, n) always).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .batch import run_episodes
from .episode import (
    ARRAY_FIELDS,
    INJECTIONS,
    PAPER_NOISE_VARIANCE,
    Episode,
    Injection,
    measurement_noise,
    serial_episode,
    signal,
)
from ..errors import require
from .feedback import ControllerParams
from .reference import Reference

__all__ = ["ARRAY_FIELDS", "Episode", "INJECTIONS", "Injection", "PAPER_NOISE_VARIANCE", "measurement_noise",
           "run_episode", "serial_episode", "signal"]


def run_episode(
    plant: Any,
    reference: Reference,
    *,
    controller: Any = ControllerParams(),
    feedforward: Any = None,
    ilc_input: np.ndarray | None = None,
    injection: Injection = "reference",
    friction_feedforward: np.ndarray | None = None,
    noise_variance: Any = PAPER_NOISE_VARIANCE,
    seed: int | tuple[int, ...] | np.random.SeedSequence = 0,
    noise: np.ndarray | None = None,
    friction_torque: np.ndarray | None = None,
    sensor: Any = None,
) -> Episode:
    """Run one trial of `reference` on `plant` (an `mjilc.core.Plant`) in closed loop (equations: `mjilc.control.episode`):
    `run_episodes([plant], [reference], ...)[0]`, raising the member's exception if it failed.

    controller: a `ControllerParams` (the paper's PD, a PID if ki > 0, with eq. 32 unless `feedforward` is given)
    or an `mjilc.core.Controller`; feedforward: an `mjilc.core.FeedForward` (default: eq. 32 with J* = `J_ff` or
    the plant's J for one joint, none for several). ilc_input: u_ilc, entering at the reference of the
    controller (`injection="reference"`, [rad]) or added to the torque (`"torque"`, [N m]).
    friction_feedforward: u_fric [N m] (`friction_torque` is its former name, still accepted).
    Signals have shape (N,) for one joint, (N, n) for n. The noise is `measurement_noise(N, noise_variance, seed, n)`
    unless an explicit `noise` is given. sensor: an `mjilc.model.sensors` sensor (None: `GaussianNoise(noise_variance)`,
    eq. 30), replacing `noise_variance`; an encoder quantises the reading on every plant alike (docs/sensors.md).
    """
    if friction_torque is not None:
        require(friction_feedforward is None, "give friction_feedforward or its former name friction_torque, not both")
        if isinstance(reference, Reference):  # checked under the name it was given
            friction_torque = signal("friction_torque", friction_torque, reference.N, int(getattr(plant, "n_joints", 1)))
        friction_feedforward = friction_torque
    out = run_episodes([plant], [reference], controllers=[controller], feedforwards=[feedforward],
                       ilc_inputs=[ilc_input], injections=[injection], friction_feedforwards=[friction_feedforward],
                       noise_variances=[noise_variance], seeds=[seed], noises=[noise], sensors=[sensor],
                       threads=1)[0]
    if isinstance(out, Exception):
        raise out
    return out
