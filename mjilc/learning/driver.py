"""The iteration driver: repeated trials of one reference, learning between them, for one or many learners.

A `Learner` is one approach (`mjilc.learning.approach.Approach`) on one plant: `run_iteration()` runs trial k with the
current inputs, records it, and learns the inputs of trial k + 1 (friction re-estimation if scheduled, then the
ILC update if k >= ilc_start). `rounds` is the one generator every command uses (`learn`, `mjilc run`, `paper`,
`sweep`, `transfer`): it interleaves learners so that after every round all of them have the same number of trials
(outputs on disk stay consistent if a run is stopped), and `drive` runs it with one handling of the endings:

- divergence: a learner whose ||r - x_k|| is non-finite or exceeds `divergence_factor` x its iteration-0 value
  stops with status "diverged"; by default the round completes and the run stops (`stop="all"`), with
  `stop="member"` the others go on;
- SIGINT (Ctrl-C) and SIGTERM: both end the run with status "interrupted" after the last complete round; the
  trials done are kept (SIGTERM is turned into `Terminated`, a KeyboardInterrupt, while `drive` runs).

The measurement noise of trial k depends only on (seed, k): `numpy.random.default_rng((seed, k))`. So every
approach sees the same noise realisations, and a longer run extends a shorter one.
"""

from __future__ import annotations

import copy
import math
import signal
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .approach import Approach, LearningContext
from ..errors import ConfigError, PluginError, SimulationError, finite, require
from ..plugin import contain_friction, contain_plant  # docs/faults.md: user code behind one guard
from ..sanity import check_trial  # docs/faults.md
from ..startup import Terminated  # SIGTERM, handled like Ctrl-C; defined where a signal handler reaches it cheaply
from ..control.loop import PAPER_NOISE_VARIANCE, Episode, run_episode
from ..model.sensors import check_sensor
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..control.reference import Reference

__all__ = ["DriveOutcome", "HeldSignals", "Learner", "LearningResult", "Terminated", "drive", "held_signals", "interrupts",
           "learn", "rounds"]

Status = Literal["running", "completed", "diverged", "interrupted"]


def _int(name: str, value: Any, low: int) -> int:
    require(isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= low,
            f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


@contextmanager
def interrupts():
    """While active, SIGTERM raises `Terminated` (a KeyboardInterrupt), so both signals end a run the same way.
    Outside the main thread signals are left alone."""

    def handler(signum, frame):
        raise Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class HeldSignals:
    """`held_signals()`'s report: `pending()` names the first SIGINT/SIGTERM that arrived while held (or None)."""

    def __init__(self) -> None:
        self.got: list[int] = []

    def pending(self) -> str | None:
        return None if not self.got else ("SIGTERM" if self.got[0] == signal.SIGTERM else "SIGINT")


@contextmanager
def held_signals():
    """Hold SIGINT and SIGTERM while the block runs (e.g. while the summary is written, so that a second Ctrl-C
    cannot leave none): their handlers only note them, and on leaving the first one noted raises
    KeyboardInterrupt (`Terminated` for SIGTERM). Python runs a signal's handler at its next check, so a signal
    that arrived just before the block is held too. `pending()` tells, inside the block, whether one is waiting.
    Outside the main thread signals are left alone."""
    held = HeldSignals()

    def note(signum, frame):
        held.got.append(signum)

    try:
        previous = {s: signal.signal(s, note) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main thread
        yield held
        return
    try:
        yield held
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    if held.got:
        raise Terminated() if held.got[0] == signal.SIGTERM else KeyboardInterrupt()


@dataclass(frozen=True)
class LearningResult:
    """What a learner did: its trials, their error norms and the friction parameters, per iteration.

    Per iteration k = 0 .. iterations_done - 1: `episodes[k]`, `error_norms[k]` = ||r - x_k|| on the noise-free
    output [rad] (Frobenius over joints), `error_norms_per_joint[k]` (n,), `thetas[k]` (the friction parameters
    in effect in trial k, or None). Built by `learn` and `Learner.result`, not by hand.

    Parameters
    ----------
    approach : Approach
        The approach that learned.
    episodes : tuple of Episode
        One per trial.
    error_norms : numpy.ndarray
        Shape (iterations_done,) [rad].
    thetas : tuple
        The friction parameters in effect in each trial (None without a friction learner).
    estimates : tuple
        theta after each estimation.
    u_ilc : numpy.ndarray
        The ILC input learned for the next trial, shape (N,) or (N, n) ([rad] or [N m] by the injection).
    u_fric : numpy.ndarray
        The friction feed-forward learned for the next trial [N m], shape (N,) or (N, n).
    status : str
        "completed", "diverged" or "interrupted".
    message : str, default ""
        Why it stopped.

    Examples
    --------
    >>> from mjilc import AnalyticJoint, learn
    >>> from mjilc.control.reference import paper
    >>> result = learn("parametric", plant=AnalyticJoint(), reference=paper(0.01, duration=0.5), iterations=2,
    ...                seed=0)
    >>> result.status, result.iterations_done, result.error_norms_per_joint.shape
    ('completed', 2, (2, 1))
    >>> result.u_fric.shape
    (50,)
    """

    approach: Approach
    episodes: tuple[Episode, ...]
    error_norms: np.ndarray
    thetas: tuple[Any, ...]
    estimates: tuple[Any, ...]
    u_ilc: np.ndarray
    u_fric: np.ndarray
    status: str
    message: str = ""

    @property
    def iterations_done(self) -> int:
        """The number of trials run, len(episodes)."""
        return len(self.episodes)

    @property
    def error_norms_per_joint(self) -> np.ndarray:
        """(iterations_done, n) [rad]."""
        return np.array([ep.error_norms_per_joint for ep in self.episodes]).reshape(len(self.episodes), -1)

    @property
    def friction_model(self):
        """The last learned friction model (a tuple of one per joint for n joints), or None."""
        if not self.estimates or not hasattr(self.approach.friction, "model"):
            return None
        return self.approach.friction.model(self.estimates[-1])


class Learner:
    """One approach learning on one plant, a trial at a time (module docstring).

    `learn` is `Learner(...)` run for `iterations` trials; a `Learner` lets the caller drive the trials one by one
    (`run_iteration`) and read the state in between (`k`, `status`, `episodes`, `norms`, `thetas`, `u_ilc`,
    `u_fric`); `result()` is the `LearningResult` so far.

    Parameters
    ----------
    approach : Approach or str
        The learner, or a preset name (`Approach(name)`).
    plant : mjilc.core.Plant
        What produces the data.
    reference : mjilc.control.reference.Reference
        The reference r [rad], sampled at the controller's T.
    seed : int, default 0
        The seed of the measurement noise; trial k uses the noise of (seed, k), >= 0.
    controller : ControllerParams or mjilc.core.Controller, default ControllerParams()
        As for `run_episode`.
    feedforward : mjilc.core.FeedForward or None, default None
        As for `run_episode`.
    noise_variance : float or sequence of float, default the paper's (eq. 30)
        Variance of the measurement noise [rad^2], as for `run_episode`.
    model : object or None, default None
        The learner's model of the plant (e.g. a `JointParams`); None is the plant's own `params`.
    divergence_factor : float, default 10.0
        The run stops with status "diverged" when ||r - x_k|| exceeds this times its iteration-0 value, > 1.
    sensor : mjilc.model.sensors sensor or None, default None
        As for `run_episode`.

    Raises
    ------
    mjilc.ConfigError
        If the approach, the reference, the seed or divergence_factor is invalid, or the ILC cannot be built for
        this loop; `run_iteration` raises it once the learner has stopped.

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import AnalyticJoint, Learner
    >>> from mjilc.control.reference import paper
    >>> learner = Learner("parametric", plant=AnalyticJoint(), reference=paper(0.01, duration=0.5), seed=0)
    >>> episode = learner.run_iteration()  # trial 0, then theta is estimated
    >>> learner.k, learner.status, round(episode.error_norm, 4)
    (1, 'running', 0.1115)
    >>> _ = learner.run_iteration()  # trial 1 with the learned friction feed-forward
    >>> np.round(learner.result().error_norms, 4)
    array([0.1115, 0.0366])
    """

    def __init__(self, approach: Approach | str, *, plant: Any, reference: Reference, seed: int = 0,
                 controller: Any = ControllerParams(), feedforward: Any = None,
                 noise_variance: Any = PAPER_NOISE_VARIANCE, model: Any = None,
                 divergence_factor: float = 10.0, sensor: Any = None) -> None:
        if isinstance(approach, str):
            approach = Approach(approach)
        if not isinstance(approach, Approach):
            raise ConfigError(f"approach must be an Approach or a preset name, got {type(approach).__name__}")
        self.seed = _int("seed", seed, 0)
        self.factor = finite("divergence_factor", divergence_factor)
        require(self.factor > 1, f"divergence_factor must be > 1, got {self.factor!r}")
        if not isinstance(reference, Reference):
            raise ConfigError(f"reference must be an mjilc.control.reference.Reference, got {type(reference).__name__}")
        n = int(getattr(plant, "n_joints", 1))
        N = reference.N
        T = controller.T
        self.approach, self.plant, self.reference = approach, contain_plant(plant), reference  # docs/faults.md
        self.controller, self.feedforward, self.noise_variance = controller, feedforward, noise_variance
        self.sensor = None if sensor is None else check_sensor(sensor)
        model = model if model is not None else getattr(plant, "params", JointParams())
        self.context = LearningContext(T=T, N=N, n_joints=n, model=model, controller=controller,
                                       injection=approach.injection, start=reference.r[0], reference=reference)
        self.ilc = approach.build_ilc(self.context)
        # Huo et al.'s model-free ILC runs experiments 1 and 2 together: on this plant and a twin of it
        self.twin = copy.deepcopy(plant) if self.model_free else None
        self.friction = contain_friction(approach.friction)  # a user's learner guarded (docs/faults.md)
        self.u_ilc, self.u_fric = np.zeros(reference.r.shape), np.zeros(reference.r.shape)  # (N,) or (N, n)
        self.theta: Any = None
        self.episodes: list[Episode] = []
        self.norms: list[float] = []
        self.thetas: list[Any] = []
        self.estimates: list[Any] = []
        self.status: Status = "running"
        self.message = ""

    @property
    def model_free(self) -> bool:
        """Whether the ILC measures its gradient by experiments (`inputs_for_round`/`take`, no `update`):
        an iteration is then three trials in two lock-step rounds (`run_model_free_iteration`)."""
        return callable(getattr(self.ilc, "inputs_for_round", None)) and callable(getattr(self.ilc, "take", None))

    @property
    def k(self) -> int:
        """The number of trials run so far (the next trial's index)."""
        return len(self.episodes)

    def trial(self) -> dict[str, Any]:
        """The arguments of `run_episode` for trial k (the current inputs; the noise of (seed, k)), after the
        plant's optional `begin_trial(k)` hook (`mjilc.core.Plant`): call it once per trial, serial or batched."""
        begin_trial = getattr(self.plant, "begin_trial", None)
        if begin_trial is not None:
            begin_trial(self.k)
        return {"plant": self.plant, "reference": self.reference, "controller": self.controller,
                "feedforward": self.feedforward, "ilc_input": self.u_ilc, "injection": self.approach.injection,
                "friction_feedforward": self.u_fric, "noise_variance": self.noise_variance,
                "seed": (self.seed, self.k), "sensor": self.sensor}

    def run_iteration(self) -> Episode:
        """Run trial k with the current inputs, record it, and learn the inputs of trial k + 1.

        Sets `status` to "diverged" (and learns nothing more) when ||r - x_k|| is non-finite or exceeds
        `divergence_factor` x its iteration-0 value."""
        require(self.status == "running", f"learner {self.approach.name!r} has stopped ({self.status})")
        if self.model_free:
            return self.run_model_free_iteration()
        trial = self.trial()
        ep = run_episode(trial.pop("plant"), trial.pop("reference"), **trial)
        return self.learn_from(ep)

    def run_model_free_iteration(self) -> Episode:
        """One model-free iteration k (`mjilc.learning.gradient.ModelFreeILC`): round 0 runs a_k on the plant and
        the constant mean(a_k) on its twin in one lock-step `run_episodes` call, round 1 runs
        mean(a_k) + alpha reverse(e_1) on the plant; the noise of experiment j is drawn from (seed, k, j), as in
        `mjilc.learning.gradient.run_model_free`. Experiment 1's episode is the iteration's record."""
        from ..control.batch import run_episodes

        trial = self.trial()
        plant, reference = trial.pop("plant"), trial.pop("reference")
        begin_trial = getattr(self.twin, "begin_trial", None)
        if begin_trial is not None:
            begin_trial(self.k)
        common = {"controllers": trial["controller"], "feedforwards": trial["feedforward"],
                  "injections": trial["injection"], "friction_feedforwards": trial["friction_feedforward"],
                  "noise_variances": trial["noise_variance"]}
        k = self.k
        eps = run_episodes([plant, self.twin], reference, ilc_inputs=self.ilc.inputs_for_round(0),
                           seeds=[(self.seed, k, 0), (self.seed, k, 1)], **common)
        for ep in eps:
            if isinstance(ep, Exception):
                raise ep
        self.ilc.take(0, [eps[0].e, eps[1].e])
        ep3 = run_episodes([plant], reference, ilc_inputs=self.ilc.inputs_for_round(1), seeds=[(self.seed, k, 2)],
                           **common)[0]
        if isinstance(ep3, Exception):
            raise ep3
        self.ilc.take(1, [ep3.e])
        return self.learn_from(eps[0])

    def learn_from(self, ep: Episode) -> Episode:
        """Record trial k's episode `ep` (run elsewhere, e.g. in a batch, from `trial()`) and learn the inputs of
        trial k + 1: the second half of `run_iteration`."""
        require(self.status == "running", f"learner {self.approach.name!r} has stopped ({self.status})")
        a, k = self.approach, self.k
        self.episodes.append(ep)
        self.norms.append(ep.error_norm)
        self.thetas.append(self.theta)
        norm = self.norms[-1]
        if not math.isfinite(norm) or norm > self.factor * self.norms[0]:
            self.status = "diverged"
            self.message = (f"{a.name}: stopped at iteration {k}: ||r - x|| = {norm:.4g} rad exceeds "
                            f"{self.factor:g} x iteration 0 ({self.norms[0]:.4g} rad)")
            return ep
        check_trial(ep, self.plant, who=a.name, k=k)  # docs/faults.md: physics sanity (mjilc.sanity)
        if self.friction is not None and self.friction.estimates_after(k):
            prev = self.theta if self.theta is not None else self.friction.initial_theta(ep.n_joints)
            self.theta = self.friction.estimate(ep, prev)
            self.estimates.append(self.theta)
            self.u_fric = self.friction.feedforward(self.reference, self.theta)
        if self.model_free:  # the update was taken from the iteration's experiments
            self.u_ilc = np.asarray(self.ilc.input, dtype=float).reshape(self.u_ilc.shape)
        elif self.ilc is not None and k >= a.ilc_start:
            if getattr(self.ilc, "needs_total_input", False):  # the torque asked for, before the drive clips
                self.u_ilc = np.asarray(self.ilc.update(self.u_ilc, ep.e, u_total=ep.u), dtype=float)
            else:
                self.u_ilc = np.asarray(self.ilc.update(self.u_ilc, ep.e), dtype=float)
            require(self.u_ilc.shape == ep.e.shape,
                    f"{a.name}: the ILC update returned shape {self.u_ilc.shape}, expected {ep.e.shape}")
        return ep

    def interrupt(self, message: str) -> None:
        """Stop a running learner with status "interrupted" and `message` (the driver's SIGINT/SIGTERM handling)."""
        if self.status == "running":
            self.status, self.message = "interrupted", message

    def result(self, iterations: int | None = None) -> LearningResult:
        """The record of the first `iterations` trials (default: all). Truncating keeps the estimates made from
        the kept trials only."""
        n = self.k if iterations is None else min(iterations, self.k)
        status = "completed" if self.status == "running" else self.status
        message = self.message or f"{n} iterations"
        est = sum(1 for k in range(n) if self.friction is not None and self.friction.estimates_after(k))
        kept = min(len(self.estimates), est)
        return LearningResult(self.approach, tuple(self.episodes[:n]), np.array(self.norms[:n]),
                              tuple(self.thetas[:n]), tuple(self.estimates[:kept]), self.u_ilc.copy(),
                              self.u_fric.copy(), status, message)


def rounds(learners: Sequence[Learner], iterations: int | Sequence[int], *, stop: Literal["all", "member"] = "all",
           on_trial: Callable[[Learner, int], None] | None = None, batch: bool = False,
           threads: int | None = None, groups: Sequence[Any] | None = None,
           on_error: Callable[[Any, BaseException], None] | None = None) -> Iterator[int]:
    """The one iteration generator: round k runs trial k of every running learner (in order), then yields k.

    It ends after `iterations` rounds, or after a round in which a learner diverged (`stop="all"`), or when no
    learner is running (`stop="member"`). `on_trial(learner, k)` is called after each trial.

    groups: one label per learner (e.g. a sweep's task index): learners with the same label stop together, as
    if each group had its own `rounds`, while every round still runs the trials of all running groups
    together. With `stop="all"` a group stops after a round in which one of its learners diverged; the others
    go on. `iterations` may then be one count per learner (a group's learners share theirs): each learner runs
that many further trials. on_error: with
    it, a trial or a learning step that raises stops that learner's group (`on_error(label, exception)`,
    once per group, nothing more of the group runs or learns that round) and the others go on; without it the
    exception propagates.

    batch: run each round's trials together in one lock-step batch (`mjilc.control.batch.run_episodes`, MuJoCo on
    `threads` threads), then let every learner learn from its episode; the same results (docs/batch.md). A
    trial that fails (a non-finite torque or state) raises its error as the serial loop does, after the batch
    (no learner has learned that round)."""
    labels = list(groups) if groups is not None else [0] * len(learners)
    require(len(labels) == len(learners), f"groups must give one label per learner ({len(learners)}), "
                                          f"got {len(labels)}")
    counts = [iterations] * len(learners) if isinstance(iterations, (int, np.integer)) else list(iterations)
    require(len(counts) == len(learners), f"iterations must be one count or one per learner ({len(learners)}), "
                                          f"got {len(counts)}")
    limits = [L.k + int(n) for L, n in zip(learners, counts)]  # each learner runs its count of further trials
    stopped: dict[Any, BaseException | None] = {}  # label -> its error (None: it stopped on a divergence)

    def fail(label: Any, exc: BaseException) -> None:
        if on_error is None:
            raise exc
        if label not in stopped:
            stopped[label] = exc
            on_error(label, exc)

    def run_alone(label: Any, learner: Learner, k: int) -> None:
        """One iteration of one learner by itself: serial rounds, and model-free's two rounds of its own."""
        try:
            learner.run_iteration()
        except Exception as exc:  # noqa: BLE001 -- that group's failure (re-raised without on_error)
            fail(label, exc)
            return
        if on_trial is not None:
            on_trial(learner, k)

    for k in range(max(counts, default=0)):
        running = [(g, L) for g, L, n in zip(labels, learners, limits)
                   if g not in stopped and L.status == "running" and L.k < n]
        if not running:
            return
        if batch:
            from ..control.batch import run_trials

            own = [(g, L) for g, L in running if L.model_free]  # two lock-step rounds of their own per iteration
            for g, L in own:
                run_alone(g, L, k)
            running = [(g, L) for g, L in running if not L.model_free]
            # (none left when every learner is model-free: then there is no lock-step round of the others)
            episodes = run_trials([L.trial() for _, L in running], threads=threads) if running else []
            for (g, _), ep in zip(running, episodes):
                if isinstance(ep, Exception):  # a trial that raised serially raises here
                    try:  # raised here so that it carries a traceback, as a serial trial's error does
                        raise ep
                    except Exception as exc:  # noqa: BLE001 -- that group's own error
                        fail(g, exc)
            for (g, L), ep in zip(running, episodes):
                if g in stopped:
                    continue
                try:
                    L.learn_from(ep)
                except Exception as exc:  # noqa: BLE001 -- e.g. a user's ILC update: that group's failure
                    fail(g, exc)
                    continue
                if on_trial is not None:
                    on_trial(L, k)
        else:
            for g, L in running:
                if g in stopped:
                    continue
                run_alone(g, L, k)
        yield k
        if stop == "all":
            for g, L in zip(labels, learners):
                if L.status == "diverged" and g not in stopped:
                    stopped[g] = None


@dataclass(frozen=True)
class DriveOutcome:
    """How a run of rounds ended: status "completed", "diverged" or "interrupted", a one-line message, the
    number of complete rounds `done`, and `signal` ("SIGINT"/"SIGTERM") for an interrupt."""

    status: str
    message: str
    done: int
    signal: str | None = None


def drive(learners: Sequence[Learner], iterations: int, *, stop: Literal["all", "member"] = "all",
          on_trial: Callable[[Learner, int], None] | None = None,
          on_round: Callable[[int], None] | None = None, what: str = "", batch: bool = False,
          threads: int | None = None) -> DriveOutcome:
    """Run `rounds` to its end, calling `on_round(k)` after each complete round (e.g. to rewrite a CSV), with
    SIGINT and SIGTERM handled the same way (module docstring). `what` names the run in messages. `batch`,
    `threads`: as for `rounds` (each round one lock-step batch of all running learners)."""
    iterations = _int("iterations", iterations, 1)
    status, message, sig = "completed", "", None
    complete = 0  # docs/faults.md: rounds whose on_round ran, i.e. the CSV's rows
    try:
        with interrupts():
            for k in rounds(learners, iterations, stop=stop, on_trial=on_trial, batch=batch, threads=threads):
                if on_round is not None:
                    on_round(k)
                complete = k + 1
    except (PluginError, SimulationError, FloatingPointError) as exc:  # docs/faults.md: plug-in or physics
        status, message = "failed", f"iteration {complete}{' ' + what if what else ''}: {exc}"
        for L in learners:
            L.status, L.message = "failed", message  # type: ignore[assignment]
    except KeyboardInterrupt as exc:
        sig = "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
        done = min(L.k for L in learners) if learners else 0
        status = "interrupted"
        message = f"{sig} during iteration {done}{' ' + what if what else ''}; {done} iterations complete"
        for L in learners:
            L.interrupt(message)
    done = (min(L.k for L in learners) if learners else 0) if status != "failed" else complete
    if status == "completed":
        diverged = [L for L in learners if L.status == "diverged"]
        if diverged:
            status, message = "diverged", diverged[0].message
            if stop == "member":
                done = max(L.k for L in learners)
        else:
            message = f"{done} iterations{' ' + what if what else ''}"
    return DriveOutcome(status, message, done, sig)


def learn(
    approach: Approach | str,
    *,
    plant: Any,
    reference: Reference,
    iterations: int,
    seed: int = 0,
    controller: Any = ControllerParams(),
    feedforward: Any = None,
    noise_variance: Any = PAPER_NOISE_VARIANCE,
    model: Any = None,
    divergence_factor: float = 10.0,
    on_iteration: Callable[[int, Episode], None] | None = None,
    sensor: Any = None,
) -> LearningResult:
    """Run `iterations` trials of `approach` on `plant` (an `mjilc.core.Plant`; see the module docstring).

    After trial k the approach's friction learner re-estimates theta if it estimates after k, and its ILC update
    computes u_{k+1} if k >= `ilc_start`. A run stops early with status "diverged" when ||r - x_k|| exceeds
    `divergence_factor` times its iteration-0 value or becomes non-finite, and with status "interrupted" on
    SIGINT or SIGTERM; the iterations done are kept.

    Parameters
    ----------
    approach : Approach or str
        The learner, or a preset name (`Approach(name)`).
    plant : mjilc.core.Plant
        What produces the data.
    reference : mjilc.control.reference.Reference
        The reference r [rad], sampled at the controller's T.
    iterations : int
        The number of trials, >= 1.
    seed : int, default 0
        The seed of the measurement noise (trial k uses (seed, k)), >= 0; a seeded run is deterministic.
    controller : ControllerParams or mjilc.core.Controller, default ControllerParams()
        As for `run_episode`.
    feedforward : mjilc.core.FeedForward or None, default None
        As for `run_episode`.
    noise_variance : float or sequence of float, default the paper's (eq. 30)
        Variance of the measurement noise [rad^2].
    model : object or None, default None
        The learner's model of the plant (for model-based ILC such as norm-optimal's lifted G, and what a user
        ILC class receives as `model=`); default the plant's own parameters, so plant-model mismatch is one
        argument.
    divergence_factor : float, default 10.0
        The divergence threshold relative to the iteration-0 error norm, > 1.
    on_iteration : callable or None, default None
        `on_iteration(k, episode)` is called after each trial.
    sensor : mjilc.model.sensors sensor or None, default None
        None: `GaussianNoise(noise_variance)`, as for `run_episode`.

    Returns
    -------
    LearningResult
        The trials, error norms [rad], friction estimates and the inputs learned for the next trial.

    Raises
    ------
    mjilc.ConfigError
        If an argument is invalid (before the first trial).

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import AnalyticJoint, learn
    >>> from mjilc.control.reference import paper
    >>> result = learn("parametric", plant=AnalyticJoint(), reference=paper(0.01, duration=0.5), iterations=2,
    ...                seed=0)
    >>> np.round(result.error_norms, 4)  # ||r - x_k|| [rad]: friction learned after trial 0
    array([0.1115, 0.0366])
    >>> learn("parametric", plant=AnalyticJoint(), reference=paper(0.01, duration=0.5),
    ...       iterations=0)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ConfigError: iterations must be an integer >= 1, got 0
    """
    iterations = _int("iterations", iterations, 1)
    learner = Learner(approach, plant=plant, reference=reference, seed=seed, controller=controller,
                      feedforward=feedforward, noise_variance=noise_variance, model=model,
                      divergence_factor=divergence_factor, sensor=sensor)
    hook = None if on_iteration is None else (lambda L, k: on_iteration(k, L.episodes[-1]))
    drive([learner], iterations, on_trial=hook)
    return learner.result()
