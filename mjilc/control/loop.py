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
    """Run one trial of `reference` on `plant` (an `mjilc.core.Plant`) in closed loop (equations: `mjilc.control.episode`).

    It is `run_episodes([plant], [reference], ...)[0]`, raising the member's exception if it failed. The loop at
    sample n: y[n] = x[n] + v[n], e_c[n] = r[n] (+ u_ilc[n] for reference injection) - y[n], u[n] = u_fb[n] +
    u_ff[n] + u_fric[n] (+ u_ilc[n] for torque injection), held over [nT, (n+1)T).

    Parameters
    ----------
    plant : mjilc.core.Plant
        What produces the data; reset to the reference's start at rest before the trial.
    reference : mjilc.control.reference.Reference
        r [rad] and r' [rad/s], N samples at the controller's T.
    controller : ControllerParams or mjilc.core.Controller, default ControllerParams()
        A `ControllerParams` (the paper's PD, a PID if ki > 0, with eq. 32 unless `feedforward` is given) or an
        `mjilc.core.Controller`.
    feedforward : mjilc.core.FeedForward or None, default None
        Default: with a `ControllerParams`, eq. 32 with J* = `J_ff` (None: the plant's J); with a controller
        object, `mjilc.control.feedforward.model_feedforward(plant)`: the plant's own model inverted with eq. 32's
        backward difference (eq. 32 with the plant's J, or M r'' + c + g of the plant's `Robot`).
    ilc_input : numpy.ndarray or None, default None
        u_ilc, shape (N,) or (N, n), entering at the reference of the controller (`injection="reference"`, [rad])
        or added to the torque (`"torque"`, [N m]); None is zero.
    injection : {"reference", "torque"}, default "reference"
        Where `ilc_input` enters.
    friction_feedforward : numpy.ndarray or None, default None
        u_fric [N m], shape (N,) or (N, n); None is zero.
    noise_variance : float or sequence of float, default the paper's (eq. 30)
        Variance of the measurement noise [rad^2], one value or one per joint.
    seed : int, tuple of int or numpy.random.SeedSequence, default 0
        The noise's seed: `measurement_noise(N, noise_variance, seed, n)`; the same seed gives the same trial.
    noise : numpy.ndarray or None, default None
        An explicit measurement noise v [rad], shape (N,) or (N, n), instead of the seeded one.
    friction_torque : numpy.ndarray or None, default None
        The former name of `friction_feedforward`, still accepted (not both).
    sensor : mjilc.model.sensors sensor or None, default None
        None: `GaussianNoise(noise_variance)`, eq. 30, replacing `noise_variance`; an encoder quantises the
        reading on every plant alike (docs/sensors.md).

    Returns
    -------
    Episode
        The trial; signals have shape (N,) for one joint, (N, n) for n.

    Raises
    ------
    mjilc.ConfigError
        If an argument is invalid (wrong shape, non-finite, a reference at another sample time), before the trial.
    mjilc.errors.SimulationError
        If the simulation cannot be trusted (a non-finite state or torque).

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import AnalyticJoint, run_episode
    >>> from mjilc.control.reference import paper
    >>> ep = run_episode(AnalyticJoint(), paper(0.01, duration=0.5), seed=0)  # the paper's PD + eq. 32
    >>> ep.N, ep.u.shape, round(ep.error_norm, 4)
    (50, (50,), 0.1115)
    >>> again = run_episode(AnalyticJoint(), paper(0.01, duration=0.5), seed=0)
    >>> bool(np.array_equal(again.y, ep.y))  # seeded: the same trial to the bit
    True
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
