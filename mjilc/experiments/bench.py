"""Benchmarks: the closed loop against MuJoCo's own speed, the paper protocol, and the ILC updates' cost.

`run_bench()` measures, side by side in one process (each figure as min / median / max over repeats after a
warm-up, wall time by `time.perf_counter`):

* **MuJoCo overhead.** Raw: `mujoco.mj_step(m, d, nstep)` for N = 400 samples at a constant control on the
  model `MujocoJoint` builds, nstep = T / timestep (100 at the default 1e-4 s). Replay: the same loop fed
  the torque sequence of a closed-loop episode (identical physics, no controller). Closed loop:
  `run_episode` on `MujocoJoint` with PD + FF + noise + an ILC input + a friction feed-forward.
  ``mujoco_closed_loop_ratio`` = closed-loop samples/s / raw samples/s (1 = no overhead at all); the same
  at timestep = T/10 (``mujoco_closed_loop_ratio_T_over_10``), where the per-sample Python cost weighs 10x
  more against the physics. Raw, replay and closed-loop runs are interleaved repeat by repeat, so that a
  change in machine load hits all of them alike; each ratio is taken per repeat.
* **Analytic plant.** `run_episode` on `AnalyticJoint`: samples/s and the ratio to raw MuJoCo; and on a
  plant whose step does nothing, the loop's own Python cost per sample.
* **The paper protocol** (`mjilc paper`): `run_experiment(paper_experiment(plant=...), tmp, quiet=True)`
  with the default outputs (CSV, JSON, figures, Rerun), and `simulate()` (the iterations alone) on its own;
  outputs = the difference, taken on the analytic plant (the same output work, far less simulation noise).
  Each against the physics alone: iterations x 5 approaches x the raw MuJoCo episode time (250 episodes
  for the full 50 iterations), re-measured beside every run.
* **Stribeck reference.** `run_episode` on `IntegratedJoint` with Stribeck friction (the paper reference,
  N = 400): episode time and samples/s of the scipy-integrated plant.
* **ILC update cost** against the trial length, N = 400, 4,000, 40,000 (4 s at T = 4 / N): the conventional
  update, and the norm-optimal update from `NormOptimalILC.from_loop(N, controller=ControllerParams(T=4/N))`
  (R1 = R2 = 0, the exact inverse) and with the learner's default R2 = 10; each with the least-squares
  slope of log t against log N (``conventional_exponent``, ``norm_optimal_exponent``,
  ``norm_optimal_r2_10_exponent``); the norm-optimal construction time separately.
* **The divergence guard** (`mjilc.analysis.guard`, run before every `mjilc run`/`paper`) against N = 400, 4,000,
  40,000 (T = 4 / N, lead 20 ms): the paper's design, settled by the matrix-free sigma_max, with the slope
  ``guard_paper_exponent``; and Q = 1, dense rho at N = 400 and the guard's whole step budget above (its worst
  case; at the largest N in full mode only).
* **Lock-step batches** (`mjilc.control.batch`, `bench_batch`): serial against batched in the same run, interleaved
  with the physics reference, minimum of repeats: the MuJoCo paper protocol (5 chains) and 64 chains of
  approach I, each as min(run) / min(serial physics of the same episodes)
  (``protocol_mujoco_batched_over_serial_physics``, ``sweep64_mujoco_batched_over_serial_physics``, and the
  serial runs' ``..._serial_over_serial_physics``); the exact plant at B = 64, controller included
  (``analytic_batch64_speedup``: batched / serial samples/s); member-samples/s against B = 1, 2, 5, 16, 64 and
  MuJoCo threads 1, 2 ("batch_scaling", with the 1-minute load average before and after); the MuJoCo
  mechanism, `mujoco.batch.Batch` (what the batch uses) against `mujoco.rollout.Rollout`, per member-sample
  over `mj_step(m, d, nstep)` at B = 5 and 64 on 1 and 2 threads (``batch_mechanism_*``); the PUMA 560
  experiment (`examples/puma560.toml`, 7 approaches, 2 iterations) batched over serial
  (``arm_batched_over_serial``). `mjilc paper` and the protocol figures above run batched (their default).
* **Memory.** The paper protocol (MuJoCo plant) in a fresh subprocess that reports its own peak resident
  memory after its imports and at the end, so neither the bench's own allocations nor other children of
  this process count. The peak is the kernel's VmHWM (/proc/self/status), not ru_maxrss: on Linux a child
  started by fork + exec inherits its parent's ru_maxrss (so RUSAGE_CHILDREN or the child's RUSAGE_SELF
  would report the bench's own peak); ru_maxrss is the fallback where /proc is absent.

* **The arm** (PUMA 560, `MujocoArm` at its default timestep): the closed loop of `mjilc crosscheck --robot`
  (design-rule PID + inverse-dynamics feed-forward, the table's friction, 4 s of the cosine out-and-back,
  no noise) against raw `mj_step(m, d, nstep)` x N on the same model at a constant control (the gravity
  torque of the start pose) and against the closed loop's torques replayed open loop, interleaved;
  ``arm_mujoco_closed_loop_ratio`` = closed / raw samples/s per repeat; and the same episode on the
  reference arm (`ReferenceArm`: Pinocchio + exact stick-slip), ``arm_reference_over_mujoco_ratio`` =
  its episode time / MuJoCo's (medians). Reported under "arm" and in "figures".

* **An unreachable Dask scheduler** (`bench_scheduler`, where the `distributed` extra is installed): the time
  `run_sweep(..., scheduler=<a closed local port>, scheduler_timeout=0.5)` takes to refuse in one line
  (``sweep_unreachable_scheduler_refusal``); the promise is a refusal within about the timeout, and this is
  where it is measured rather than in a test (docs/testing.md).

* **The XL330 servo's identification** (`bench_servo_identify`): one M1 least-squares fit from BAM's m1.json
  on the 9 training logs (kp 100/200/400; docs/servo.md "Fit times"; the goal is <= 60 s on this 2-core
  machine), ``servo_identify_m1``, with the fit's status, evaluations and the load average in its "what".
  Quick mode stops the fit after 2 evaluations (its figure is not the goal's).

`--quick` uses fewer repeats and 5 protocol iterations instead of 50 (the physics reference then is
5 x 5 = 25 episodes); the JSON says so in "settings". No figure is asserted anywhere: they are machine
facts, recorded with the machine (CPU model, cores) and the versions.
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


SCHEMA = "mjilc-bench/1"
N_VALUES = (400, 4000, 40000)
TRIAL_DURATION = 4.0  # [s] of the ILC-scaling trials (T = 4 / N)
APPROACHES_PER_ITERATION = 5  # the paper protocol's I, II-1, II-2, III-1, III-2


def settings(*, quick: bool = False) -> dict[str, Any]:
    """The bench's settings (repeats, iterations, N values): `run_bench(quick=...)` runs with these, and
    scripts and tests that time one row alone take them from here."""
    return {
        "quick": quick,
        "repeats": 5 if quick else 30,  # MuJoCo / analytic episodes per kind (interleaved)
        "repeats_T_over_10": 10 if quick else 60,
        "warmup": 1,
        "protocol_iterations": 5 if quick else 50,
        "protocol_repeats": 1 if quick else 2,  # MuJoCo plant (~45 s each in full mode)
        "protocol_repeats_analytic": 1 if quick else 3,
        "batch_protocol_iterations": 1 if quick else 10,  # serial and batched simulate, side by side
        "batch_repeats": 1 if quick else 3,
        "batch_sweep_iterations": 1,  # 64 chains x 1 trial: 64 MuJoCo episodes per run
        "batch_sweep_N": 100 if quick else 400,
        "batch_scaling_N": 50 if quick else 100,  # throughput against B and threads: short episodes
        "batch_mechanism_samples": 50 if quick else 200,  # Rollout against Batch: samples per timing
        "batch_arm_iterations": 1 if quick else 2,  # examples/puma560.toml, serial against batched
        "batch_B_values": [1, 2, 5, 16, 64],
        "batch_threads": [1, 2],
        "ilc_repeats": 3 if quick else 7,
        "ilc_min_measurement_s": 0.002 if quick else 0.01,
        "guard_repeats": 1 if quick else 3,
        "N_values": list(N_VALUES),
        "episode_N": 400,
        "T": 0.01,
        "note": ("quick mode: fewer repeats and 5 protocol iterations instead of 50 (physics reference "
                 "5 x 5 = 25 episodes, not 250)") if quick else "full mode: 50 protocol iterations (250 episodes)",
    }


def _settings(quick: bool) -> dict[str, Any]:
    """Former name of `settings` (scripts/bench_compare.py reads it), kept for old callers."""
    return settings(quick=quick)


def _stats(values: list[float], unit: str, what: str = "") -> dict[str, Any]:
    v = [float(x) for x in values]
    out: dict[str, Any] = {"min": min(v), "median": statistics.median(v), "max": max(v), "unit": unit,
                           "repeats": len(v)}
    if what:
        out["what"] = what
    return out


def _invert(stat: dict[str, Any], scale: float, unit: str, what: str = "") -> dict[str, Any]:
    """scale / x of a time statistic (min and max swap): e.g. samples / episode time = samples/s."""
    return {"min": scale / stat["max"], "median": scale / stat["median"], "max": scale / stat["min"],
            "unit": unit, "repeats": stat["repeats"], **({"what": what} if what else {})}


def _per_call(fn: Callable[[], Any], *, repeats: int, min_time: float, warmup: int = 1) -> list[float]:
    """Seconds per call of fn: `repeats` measurements, each of enough calls to last >= min_time."""
    for _ in range(warmup):
        fn()
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-7)
    inner = max(1, math.ceil(min_time / once))
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        out.append((time.perf_counter() - t0) / inner)
    return out


def fitted_exponent(N: list[int] | tuple[int, ...], t: list[float]) -> float:
    """Least-squares slope of log t against log N (t ~ N^slope)."""
    return float(np.polyfit(np.log(np.asarray(N, dtype=float)), np.log(np.asarray(t, dtype=float)), 1)[0])


# --- machine -------------------------------------------------------------------------------------------


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "load_average_at_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def versions() -> dict[str, str]:
    from .runner import versions as package_versions

    return package_versions()


# --- MuJoCo and the analytic plant ---------------------------------------------------------------------


def _episode_inputs(reference) -> tuple[np.ndarray, np.ndarray]:
    """A nonzero ILC input (a small smooth position offset [rad]) and friction feed-forward [N m]."""
    t = reference.t
    ilc = 0.01 * np.sin(2 * np.pi * t / reference.t[-1])
    fric = 0.2 * np.tanh(reference.velocity / 0.05)
    return ilc, fric


def raw_mujoco_episode(timestep: float | None = None, T: float = 0.01, N: int = 400) -> Callable[[], float]:
    """A timer of the raw MuJoCo loop: mj_step(m, d, T / timestep) N times at a constant control, on the
    model `MujocoJoint` builds (default timestep); each call returns its wall time [s]."""
    import mujoco

    from ..plants import MujocoJoint

    model = (MujocoJoint() if timestep is None else MujocoJoint(timestep=timestep)).model
    data = mujoco.MjData(model)
    nstep = round(T / model.opt.timestep)

    def raw() -> float:
        mujoco.mj_resetData(model, data)
        data.ctrl[:] = 0.3  # constant, above f_c: the joint slides, the friction constraint is active
        t0 = time.perf_counter()
        for _ in range(N):
            mujoco.mj_step(model, data, nstep)
        return time.perf_counter() - t0

    raw.nstep = nstep  # type: ignore[attr-defined]
    raw.model, raw.data = model, data  # type: ignore[attr-defined]
    return raw


class _NullPlant:
    """A plant whose step costs (almost) nothing: run_episode on it times the closed loop's own Python."""

    def __init__(self) -> None:
        from ..model.joint import JointParams

        self.params = JointParams()
        self.position = self.velocity = 0.0

    def reset(self, position: float = 0.0, velocity: float = 0.0) -> None:
        self.position, self.velocity = float(position), float(velocity)

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        return self.position, self.velocity


def bench_plants(settings: dict[str, Any]) -> dict[str, Any]:
    """Raw / replay / closed-loop MuJoCo at the default timestep and at T/10, and the analytic plant."""
    import mujoco

    from ..control.loop import run_episode
    from ..control.feedback import ControllerParams
    from ..plants import AnalyticJoint, MujocoJoint
    from ..plants.mujoco import DEFAULT_TIMESTEP
    from ..control.reference import paper

    T = settings["T"]
    ref = paper(T)
    N = ref.N
    controller = ControllerParams(T=T)
    ilc, fric = _episode_inputs(ref)
    out: dict[str, Any] = {}

    def mujoco_case(timestep: float, repeats: int, label: str) -> None:
        closed_plant = MujocoJoint(timestep=timestep)
        raw = raw_mujoco_episode(timestep, T, N)  # on the very model MujocoJoint builds
        model, data, nstep = raw.model, raw.data, raw.nstep
        episode = run_episode(closed_plant, ref, controller=controller, ilc_input=ilc, friction_feedforward=fric, seed=1)
        torque = episode.u.tolist()

        def replay() -> float:
            mujoco.mj_resetData(model, data)
            ctrl = data.ctrl
            t0 = time.perf_counter()
            for u_n in torque:
                ctrl[0] = u_n
                mujoco.mj_step(model, data, nstep)
            return time.perf_counter() - t0

        def closed() -> float:
            t0 = time.perf_counter()
            run_episode(closed_plant, ref, controller=controller, ilc_input=ilc, friction_feedforward=fric, seed=1)
            return time.perf_counter() - t0

        for _ in range(settings["warmup"]):
            raw(), replay(), closed()
        times: dict[str, list[float]] = {"raw": [], "replay": [], "closed": []}
        for _ in range(repeats):
            for name, fn in (("raw", raw), ("replay", replay), ("closed", closed)):
                times[name].append(fn())
        ratio = [r / c for r, c in zip(times["raw"], times["closed"])]
        ratio_replay = [r / c for r, c in zip(times["replay"], times["closed"])]
        out[f"mujoco_raw_episode_{label}"] = _stats(times["raw"], "s",
                                                    f"mj_step(m, d, {nstep}) x {N}, constant control")
        out[f"mujoco_replay_episode_{label}"] = _stats(times["replay"], "s",
                                                       "the closed loop's torques replayed open loop")
        out[f"mujoco_closed_episode_{label}"] = _stats(times["closed"], "s",
                                                       "run_episode: PD + FF + noise + ILC + friction FF")
        out[f"mujoco_raw_samples_per_s_{label}"] = _invert(out[f"mujoco_raw_episode_{label}"], N, "samples/s")
        out[f"mujoco_closed_samples_per_s_{label}"] = _invert(out[f"mujoco_closed_episode_{label}"], N, "samples/s")
        out[f"mujoco_closed_loop_ratio_{label}"] = _stats(ratio, "",
                                                          "closed-loop samples/s / raw samples/s, per repeat")
        out[f"mujoco_closed_over_replay_ratio_{label}"] = _stats(ratio_replay, "", "closed-loop / replay samples/s")
        out[f"mujoco_substeps_{label}"] = nstep

    mujoco_case(DEFAULT_TIMESTEP, settings["repeats"], "default")
    mujoco_case(T / 10, settings["repeats_T_over_10"], "T_over_10")

    def episode_on(plant) -> Callable[[], float]:
        def run() -> float:
            t0 = time.perf_counter()
            run_episode(plant, ref, controller=controller, ilc_input=ilc, friction_feedforward=fric, seed=1)
            return time.perf_counter() - t0
        return run

    analytic_episode, null_episode = episode_on(AnalyticJoint()), episode_on(_NullPlant())
    for _ in range(settings["warmup"]):
        analytic_episode(), null_episode()
    a, z = [], []
    for _ in range(settings["repeats"] * 3):
        a.append(analytic_episode())
        z.append(null_episode())
    out["analytic_closed_episode"] = _stats(a, "s", "run_episode on AnalyticJoint, same inputs")
    out["loop_null_plant_episode"] = _stats(z, "s",
                                            "run_episode on a plant whose step does nothing: the loop's own cost")
    out["loop_null_plant_us_per_sample"] = {k: (v * 1e6 / N if k in ("min", "median", "max") else v)
                                            for k, v in out["loop_null_plant_episode"].items()}
    out["loop_null_plant_us_per_sample"]["unit"] = "us"
    out["analytic_closed_samples_per_s"] = _invert(out["analytic_closed_episode"], N, "samples/s")
    raw_med = out["mujoco_raw_episode_default"]["median"]
    an = out["analytic_closed_episode"]
    out["analytic_over_mujoco_raw_ratio"] = {
        "min": raw_med / an["max"], "median": raw_med / an["median"], "max": raw_med / an["min"], "unit": "",
        "repeats": len(a),
        "what": "analytic closed-loop samples/s / raw MuJoCo samples/s (median raw)"}
    return out


def bench_puma560(settings: dict[str, Any]) -> dict[str, Any]:
    """Raw / replay / closed-loop MuJoCo arm episodes and the reference arm's episode (module docstring)."""
    import mujoco

    from ..control.design import InverseDynamicsFeedForward, cosine_reference, design_pid, start_pose
    from ..control.loop import run_episode
    from ..plants.arm import MujocoArm
    from ..plants.reference import ReferenceArm
    from ..model.robot import arm_params

    params = arm_params("puma560")
    q0 = start_pose(params)
    ref = cosine_reference(params, q0, T=settings["T"])
    design = design_pid(params, q0, T=settings["T"])
    ff = InverseDynamicsFeedForward(params)
    N = ref.N
    arm = MujocoArm("puma560")
    model, data = arm.model, mujoco.MjData(arm.model)
    nstep = arm.substeps(ref.T)
    hold = arm.gravity_torque(q0)
    offset = -arm.friction.offset

    def episode(plant) -> Any:
        return run_episode(plant, ref, controller=design.controller(), feedforward=ff, noise_variance=0.0)

    torque = episode(arm).u

    def open_loop(controls) -> float:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q0
        data.qfrc_applied[:] = offset
        t0 = time.perf_counter()
        for u_n in controls:
            data.ctrl[:] = u_n
            mujoco.mj_step(model, data, nstep)
        return time.perf_counter() - t0

    def raw() -> float:
        return open_loop([hold] * N)

    def replay() -> float:
        return open_loop(torque)

    def closed() -> float:
        t0 = time.perf_counter()
        episode(arm)
        return time.perf_counter() - t0

    reference_arm = ReferenceArm("puma560")

    def reference() -> float:
        t0 = time.perf_counter()
        episode(reference_arm)
        return time.perf_counter() - t0

    for _ in range(settings["warmup"]):
        raw(), replay(), closed()
    times: dict[str, list[float]] = {"raw": [], "replay": [], "closed": []}
    for _ in range(settings["repeats"]):
        for name, fn in (("raw", raw), ("replay", replay), ("closed", closed)):
            times[name].append(fn())
    ref_times = [reference() for _ in range(1 if settings["quick"] else 3)]
    out = {
        "arm_mujoco_raw_episode": _stats(times["raw"], "s", f"PUMA 560: mj_step(m, d, {nstep}) x {N}, gravity torque"),
        "arm_mujoco_replay_episode": _stats(times["replay"], "s", "the closed loop's torques replayed open loop"),
        "arm_mujoco_closed_episode": _stats(times["closed"], "s", "run_episode: PID + inverse-dynamics FF, friction"),
        "arm_mujoco_closed_loop_ratio": _stats([r / c for r, c in zip(times["raw"], times["closed"])], "",
                                               "closed-loop samples/s / raw samples/s, per repeat"),
        "arm_reference_closed_episode": _stats(ref_times, "s", "the same episode on ReferenceArm (Pinocchio, "
                                                               "exact stick-slip)"),
    }
    out["arm_mujoco_closed_samples_per_s"] = _invert(out["arm_mujoco_closed_episode"], N, "samples/s")
    out["arm_reference_samples_per_s"] = _invert(out["arm_reference_closed_episode"], N, "samples/s")
    return out


# --- the Stribeck reference integration -----------------------------------------------------------------


def bench_stribeck(settings: dict[str, Any]) -> dict[str, Any]:
    """One closed-loop episode (the paper reference, PD + FF + noise) on `IntegratedJoint` with Stribeck
    friction (f_c 0.2, f_s 0.3 N m, v_s 0.1 rad/s, f_v 0.01 N m s/rad): solve_ivp's DOP853 with stop events."""
    from ..control.loop import run_episode
    from ..model.joint import JointParams
    from ..plants import IntegratedJoint
    from ..model.friction import Stribeck
    from ..control.reference import paper

    ref = paper(settings["T"])
    plant = IntegratedJoint(JointParams(), Stribeck(fc=0.2, fs=0.3, vs=0.1, fv=0.01))

    def episode() -> float:
        t0 = time.perf_counter()
        run_episode(plant, ref, seed=0)
        return time.perf_counter() - t0

    for _ in range(settings["warmup"]):
        episode()
    times = [episode() for _ in range(settings["repeats"])]
    out = {"stribeck_reference_episode": _stats(times, "s", f"run_episode on IntegratedJoint(Stribeck), N = {ref.N}")}
    out["stribeck_reference_samples_per_s"] = _invert(out["stribeck_reference_episode"], ref.N, "samples/s")
    return out


# --- the paper protocol ----------------------------------------------------------------------------------


def bench_protocol(settings: dict[str, Any]) -> dict[str, Any]:
    """`mjilc paper` (run_experiment with the default outputs) and simulate() alone, on each plant.

    The physics reference (iterations x 5 approaches x one raw MuJoCo episode) is re-measured right before
    each run (median of 5 raw episodes), so that a change of machine load between sections does not skew
    the ratios."""
    from ..io.config import paper_experiment
    from .runner import run_experiment, simulate

    it = settings["protocol_iterations"]
    episodes = it * APPROACHES_PER_ITERATION
    raw = raw_mujoco_episode(None, settings["T"], settings["episode_N"])
    raw()

    def physics() -> float:
        return episodes * statistics.median(raw() for _ in range(5))

    out: dict[str, Any] = {}
    refs: list[float] = []
    with tempfile.TemporaryDirectory(prefix="mjilc-bench-") as tmp:
        # warm-up: imports (matplotlib, rerun), first figure, first recording
        run_experiment(paper_experiment(plant="analytic", iterations=1), Path(tmp) / "warmup", quiet=True)
        for plant in ("mujoco", "analytic"):
            exp = paper_experiment(plant=plant, iterations=it)
            total, sim, ref_total, ref_sim = [], [], [], []
            repeats = settings["protocol_repeats"] if plant == "mujoco" else settings["protocol_repeats_analytic"]
            for r in range(repeats):
                ref_total.append(physics())
                t0 = time.perf_counter()
                run_experiment(exp, Path(tmp) / f"{plant}-{r}", quiet=True)
                total.append(time.perf_counter() - t0)
                ref_sim.append(physics())
                t0 = time.perf_counter()
                simulate(exp)
                sim.append(time.perf_counter() - t0)
            refs += ref_total + ref_sim
            out[f"protocol_{plant}_total"] = _stats(total, "s", f"run_experiment, {it} iterations, default outputs")
            out[f"protocol_{plant}_simulate"] = _stats(sim, "s", "simulate(): the iterations, no files")
            out[f"_protocol_{plant}_difference"] = [a - b for a, b in zip(total, sim)]
            out[f"protocol_{plant}_total_over_physics"] = _stats(
                [t / p for t, p in zip(total, ref_total)], "", "total / MuJoCo physics alone (measured beside it)")
            out[f"protocol_{plant}_simulate_over_physics"] = _stats(
                [t / p for t, p in zip(sim, ref_sim)], "", "simulate / MuJoCo physics alone (measured beside it)")
    # the output part (CSV per iteration, summary.json, three figures, the .rrd) is the same work on either
    # plant; it is measured on the analytic one, whose short simulate() leaves a difference well above the noise
    out["protocol_outputs"] = _stats(out.pop("_protocol_analytic_difference"), "s",
                                     "analytic run_experiment - simulate: CSV, JSON, figures, .rrd")
    out["protocol_physics_reference"] = _stats(
        refs, "s", f"{it} iterations x {APPROACHES_PER_ITERATION} approaches x a raw MuJoCo episode "
                   "(median of 5, before each run)")
    return out


def bench_batch(settings: dict[str, Any]) -> dict[str, Any]:
    """Serial against lock-step batched (`mjilc.control.batch`), side by side in one run, minimum of repeats:

    * the MuJoCo paper protocol (5 chains, `simulate(exp, batch=False)` against `batch=True` on 2 threads) and
      64 chains of approach I (64 learners, seeds 0..63, `drive(..., batch=...)`), each as a ratio to the serial
      physics of the same episodes (episodes x a raw MuJoCo episode, measured beside each run);
    * the exact plant at B = 64: `run_episodes` against 64 `run_episode` calls, samples/s, controller included;
    * batched throughput (member-samples/s) against B and threads on MuJoCo, and against B on the exact plant.
    The machine load (1-minute average) is recorded before and after."""
    from ..control.batch import run_episodes
    from ..io.config import paper_experiment
    from ..learning.driver import Learner, drive
    from .runner import simulate
    from ..control.loop import run_episode
    from ..plants import AnalyticJoint, MujocoJoint
    from ..control.reference import paper

    load = [os.getloadavg()[0]] if hasattr(os, "getloadavg") else []
    out: dict[str, Any] = {}
    repeats = settings["batch_repeats"]
    T = settings["T"]

    def physics(episodes: int, N: int) -> float:
        raw = raw_mujoco_episode(None, T, N)
        raw()
        return episodes * min(raw() for _ in range(3))

    def side_by_side(key: str, episodes: int, N: int, serial, batched, what: str) -> None:
        """Physics, serial, physics, batched, repeat: every figure the minimum of its repeats (the least
        disturbed run), each ratio min(run) / min(physics), and the per-repeat ratios as the spread.
        `serial()` and `batched()` build what they run (plants, learners: not timed) and return the run."""
        ser, bat, ref = [], [], []
        for _ in range(repeats):
            ref.append(physics(episodes, N))
            run = serial()
            t0 = time.perf_counter()
            run()
            ser.append(time.perf_counter() - t0)
            ref.append(physics(episodes, N))
            run = batched()
            t0 = time.perf_counter()
            run()
            bat.append(time.perf_counter() - t0)
        floor = min(ref)
        out[f"batch_{key}_physics"] = _stats(ref, "s", f"{episodes} raw MuJoCo episodes of N = {N} (min of 3 each)")
        out[f"batch_{key}_serial"] = _stats(ser, "s", f"{what}, serial")
        out[f"batch_{key}_batched"] = _stats(bat, "s", f"{what}, batched on 2 threads")
        for name, runs in (("serial", ser), ("batched", bat)):
            ratios = sorted(t / p for t, p in zip(runs, ref[1 if name == "batched" else 0::2]))
            out[f"batch_{key}_{name}_over_serial_physics"] = {
                **_stats(ratios, "", f"{what}, {name} / the serial physics of the same episodes"),
                "min_over_min": min(runs) / floor}

    it = settings["batch_protocol_iterations"]
    exp = paper_experiment(plant="mujoco", iterations=it)
    side_by_side("protocol_mujoco", it * APPROACHES_PER_ITERATION, exp.reference.N,
                 lambda: lambda: simulate(exp, batch=False), lambda: lambda: simulate(exp, batch=True, threads=2),
                 f"the MuJoCo paper protocol (5 chains), {it} iterations")

    # 64 chains of approach I
    Ns = settings["batch_sweep_N"]
    ref64 = paper(T, duration=Ns * T)
    its = settings["batch_sweep_iterations"]

    def chains():
        return [Learner("conventional", plant=MujocoJoint(), reference=ref64, seed=s) for s in range(64)]

    def serial():
        learners = chains()
        return lambda: drive(learners, its)

    def batched():
        learners = chains()
        return lambda: drive(learners, its, batch=True, threads=2)

    side_by_side("sweep64_mujoco", 64 * its, Ns, serial, batched,
                 f"64 chains of approach I, {its} trial(s) of N = {Ns}")

    # the exact plant at B = 64, controller included
    ref400 = paper(T)
    rng = np.random.default_rng(0)
    inputs = [2e-3 * rng.standard_normal(ref400.N) for _ in range(64)]
    ser, bat = [], []
    for _ in range(max(3, 2 * repeats)):
        t0 = time.perf_counter()
        for b in range(64):
            run_episode(AnalyticJoint(), ref400, ilc_input=inputs[b], seed=b)
        ser.append(time.perf_counter() - t0)
        plants = [AnalyticJoint() for _ in range(64)]
        t0 = time.perf_counter()
        run_episodes(plants, ref400, ilc_inputs=inputs, seeds=list(range(64)))
        bat.append(time.perf_counter() - t0)
    samples = 64 * ref400.N
    out["batch_analytic_serial_samples_per_s_B64"] = _stats([samples / t for t in ser], "1/s", "64 x run_episode")
    out["batch_analytic_batched_samples_per_s_B64"] = _stats([samples / t for t in bat], "1/s", "run_episodes, B = 64")
    out["batch_analytic_speedup_B64"] = _stats([min(ser) / t for t in bat], "",
                                               "batched / serial samples/s (serial: its minimum)")

    # throughput against B and threads
    Nb = settings["batch_scaling_N"]
    refb = paper(T, duration=Nb * T)
    rows = []
    for B in settings["batch_B_values"]:
        for threads in settings["batch_threads"]:
            times = []
            for _ in range(repeats):
                plants = [MujocoJoint() for _ in range(B)]
                t0 = time.perf_counter()
                run_episodes(plants, refb, seeds=list(range(B)), threads=threads)
                times.append(time.perf_counter() - t0)
            rows.append({"plant": "mujoco", "B": B, "threads": threads, "samples_per_s": B * Nb / min(times)})
        times = []
        for _ in range(max(3, repeats)):
            plants = [AnalyticJoint() for _ in range(B)]
            t0 = time.perf_counter()
            run_episodes(plants, ref400, seeds=list(range(B)))
            times.append(time.perf_counter() - t0)
        rows.append({"plant": "analytic", "B": B, "threads": 1, "samples_per_s": B * ref400.N / min(times)})
    out.update(bench_mechanism(settings))
    out.update(bench_arm_batch(settings))
    if load:
        load.append(os.getloadavg()[0])
    return {"figures": out, "scaling": rows, "load_1min_before_after": load}


def bench_mechanism(settings: dict[str, Any]) -> dict[str, Any]:
    """The MuJoCo mechanism for a lock-step batch: B copies of the paper joint, a control written every sample
    and the sample's substeps run, by `mujoco.batch.Batch.step(nstep=)` (what `mjilc.control.batch` uses, the warm start
    zeroed per sample as there) and by `mujoco.rollout.Rollout.rollout` (one call per sample, as `mjilc.control.batch`
    did before), each per member-sample over B x `mj_step(m, d, nstep)` (the serial physics, measured beside
    it), minimum of repeats, at B = 5 and 64 on 1 and 2 threads."""
    import mujoco
    import mujoco.batch
    import mujoco.rollout

    from ..plants import MujocoJoint

    m = MujocoJoint().model
    nstep = round(settings["T"] / m.opt.timestep)
    S = settings["batch_mechanism_samples"]
    full, ctrl_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS, mujoco.mjtState.mjSTATE_CTRL
    u = 0.3 * np.sin(0.05 * np.arange(S))  # above f_c most of the time: the friction constraint is active

    def serial(B: int) -> float:
        ds = [mujoco.MjData(m) for _ in range(B)]
        t0 = time.perf_counter()
        for un in u.tolist():
            for d in ds:
                d.ctrl[0] = un
                d.qacc_warmstart[:] = 0.0
                mujoco.mj_step(m, d, nstep)
        return time.perf_counter() - t0

    def batch(B: int, threads: int) -> float:
        b = mujoco.batch.Batch(m, B, nthread=threads)
        b.reset()
        ctrl, warm = b.bind("ctrl"), b.bind("qacc_warmstart")
        t0 = time.perf_counter()
        for un in u.tolist():
            ctrl[:] = un
            warm.fill(0.0)
            b.step(nstep=nstep)
        return time.perf_counter() - t0

    def rollout(B: int, threads: int) -> float:
        d = mujoco.MjData(m)
        nstate = mujoco.mj_stateSize(m, full)
        s0 = np.empty((B, nstate))
        mujoco.mj_getState(m, d, s0[0], full)
        s0[:] = s0[0]
        control = np.zeros((B, nstep, 1))
        state, sens = np.empty((B, nstep, nstate)), np.empty((B, nstep, m.nsensordata))
        scratch = [mujoco.MjData(m) for _ in range(threads)]
        with mujoco.rollout.Rollout(nthread=threads if threads > 1 else 0) as roll:
            t0 = time.perf_counter()
            for un in u.tolist():
                control[:] = un
                roll.rollout([m] * B, scratch, s0, control, control_spec=ctrl_spec, skip_checks=True, nstep=nstep,
                             state=state, sensordata=sens)
                s0[:] = state[:, -1]
            return time.perf_counter() - t0

    out: dict[str, Any] = {}
    repeats = max(3, settings["batch_repeats"])
    for B in (5, 64):
        for threads in settings["batch_threads"]:
            ref, times = [], {"batch": [], "rollout": []}
            for _ in range(repeats):
                ref.append(serial(B))
                times["batch"].append(batch(B, threads))
                times["rollout"].append(rollout(B, threads))
            for name, ts in times.items():
                out[f"batch_mechanism_{name}_B{B}_threads{threads}_over_mj_step"] = {
                    **_stats([t / min(ref) for t in ts], "",
                             f"{name}: {B} members, {threads} thread(s), over {B} x mj_step(m, d, {nstep}) per sample"),
                    "min_over_min": min(ts) / min(ref)}
    return out


def bench_arm_batch(settings: dict[str, Any]) -> dict[str, Any]:
    """`examples/puma560.toml` (7 approaches on the PUMA 560 in MuJoCo) for a few iterations, `simulate` serial
    against batched on 2 threads, interleaved, minimum of repeats."""
    from ..io.config import load
    from .runner import simulate

    example = Path(__file__).resolve().parents[2] / "examples" / "puma560.toml"
    if not example.is_file():  # an installed wheel has no examples/: the row is left out
        return {}
    exp = load(example).with_overrides(iterations=settings["batch_arm_iterations"])
    ser, bat = [], []
    for _ in range(settings["batch_repeats"]):
        t0 = time.perf_counter()
        simulate(exp, "mujoco", batch=False)
        ser.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        simulate(exp, "mujoco", batch=True, threads=2)
        bat.append(time.perf_counter() - t0)
    what = f"examples/puma560.toml, {exp.iterations} iterations x {len(exp.approaches)} approaches"
    return {"batch_arm_puma560_serial": _stats(ser, "s", f"{what}, serial"),
            "batch_arm_puma560_batched": _stats(bat, "s", f"{what}, batched on 2 threads"),
            "batch_arm_puma560_batched_over_serial": {
                **_stats([b / min(ser) for b in bat], "", f"{what}: batched / the serial minimum"),
                "min_over_min": min(bat) / min(ser)}}


#: the memory row's child program: a fresh interpreter that runs the protocol and prints its peak RSS as JSON
MEMORY_CHILD = Path(__file__).resolve().parents[2] / "scripts" / "bench_memory_child.py"


def memory_not_measured() -> str | None:
    """Why the memory row cannot be measured here, or None: its child program (`MEMORY_CHILD`) is a file of the
    repository's scripts/, which an installed wheel does not carry."""
    if MEMORY_CHILD.is_file():
        return None
    return (f"not measured: the memory row runs {MEMORY_CHILD.name} in a fresh interpreter, and {MEMORY_CHILD} is "
            "not there (an installed wheel carries no scripts/); run `mjilc bench` from a checkout of the "
            "repository to measure it")


def bench_memory(settings: dict[str, Any], plant: str = "mujoco") -> dict[str, Any]:
    """Peak resident memory of the protocol, in a fresh interpreter (ru_maxrss is in KiB on Linux); {} when
    `memory_not_measured()` says why it cannot run (the bench then records that reason instead)."""
    it = settings["protocol_iterations"]
    if memory_not_measured() is not None:
        return {}
    p = subprocess.run([sys.executable, str(MEMORY_CHILD), plant, str(it)], capture_output=True, text=True,
                       timeout=1800)
    if p.returncode != 0:
        raise RuntimeError(f"the memory subprocess failed (exit {p.returncode}): {p.stderr.strip()[-500:]}")
    child = json.loads(p.stdout.strip().splitlines()[-1])
    scale = 1 if child["source"] == "ru_maxrss" and sys.platform == "darwin" else 1024  # macOS ru_maxrss: bytes
    peak = float(child["peak_kib"] * scale)
    base = float(child["after_imports_kib"] * scale)
    src = child["source"]
    return {
        "protocol_peak_rss": {"min": peak, "median": peak, "max": peak, "unit": "bytes", "repeats": 1,
                              "what": f"peak RSS ({src}) of `mjilc paper` ({plant}, {it} iterations) in a subprocess"},
        "protocol_rss_after_imports": {"min": base, "median": base, "max": base, "unit": "bytes", "repeats": 1,
                                       "what": f"peak RSS ({src}) of that process after its imports, "
                                               "before the protocol"},
        "protocol_subprocess_wall": {"min": child["wall_s"], "median": child["wall_s"], "max": child["wall_s"],
                                     "unit": "s", "repeats": 1, "what": "run_experiment inside that subprocess"},
    }


# --- ILC updates -------------------------------------------------------------------------------------------


def bench_ilc(settings: dict[str, Any]) -> dict[str, Any]:
    """ILC update (and norm-optimal construction) time against N, with fitted exponents."""
    from ..learning.ilc import ConventionalILC, NormOptimalILC
    from ..control.feedback import ControllerParams

    rng = np.random.default_rng(0)
    rep, min_t = settings["ilc_repeats"], settings["ilc_min_measurement_s"]
    rows: list[dict[str, Any]] = []
    figures: dict[str, Any] = {}
    series: dict[str, list[float]] = {"conventional": [], "norm_optimal": [], "norm_optimal_r2_10": []}
    for N in settings["N_values"]:
        T = TRIAL_DURATION / N
        controller = ControllerParams(T=T)
        u, e = 0.01 * rng.standard_normal(N), 0.01 * rng.standard_normal(N)
        conv = ConventionalILC(T=T)
        t_conv = _per_call(lambda: conv.update(u, e), repeats=rep, min_time=min_t)
        row: dict[str, Any] = {"N": N, "T": T}
        figures[f"conventional_update_N{N}"] = _stats(t_conv, "s", f"ConventionalILC(T={T:g}).update")
        series["conventional"].append(figures[f"conventional_update_N{N}"]["median"])
        for key, kwargs in (("norm_optimal", {}), ("norm_optimal_r2_10", {"R2": 10.0})):
            built: list[NormOptimalILC] = []

            def construct() -> None:
                built.append(NormOptimalILC.from_loop(N, controller=controller, **kwargs))

            t_build = _per_call(construct, repeats=rep, min_time=min_t)
            no = built[-1]
            built.clear()
            t_upd = _per_call(lambda: no.update(u, e), repeats=rep, min_time=min_t)
            what = f"NormOptimalILC.from_loop(N, controller=ControllerParams(T={T:g}){', R2=10' if kwargs else ''})"
            figures[f"{key}_construct_N{N}"] = _stats(t_build, "s", what)
            figures[f"{key}_update_N{N}"] = _stats(t_upd, "s", what + ".update")
            series[key].append(figures[f"{key}_update_N{N}"]["median"])
            row[f"{key}_solver"] = no.solver
            row[f"{key}_riccati_tail"] = no.riccati_tail_length
        rows.append(row)
    # the dense solve at the smallest N, for scale (the dense normal matrix at N = 40,000 would be 12.8 GB)
    N0 = settings["N_values"][0]
    controller = ControllerParams(T=TRIAL_DURATION / N0)
    u, e = 0.01 * rng.standard_normal(N0), 0.01 * rng.standard_normal(N0)
    dense_built: list[NormOptimalILC] = []
    t_build = _per_call(lambda: dense_built.append(
        NormOptimalILC.from_loop(N0, controller=controller, R2=10.0, solver="dense")), repeats=rep, min_time=min_t)
    dense = dense_built[-1]
    dense_built.clear()
    figures[f"norm_optimal_dense_construct_N{N0}"] = _stats(t_build, "s", "solver='dense', R2=10 (for scale)")
    figures[f"norm_optimal_dense_update_N{N0}"] = _stats(
        _per_call(lambda: dense.update(u, e), repeats=rep, min_time=min_t), "s", "solver='dense', R2=10 (for scale)")
    riccati = NormOptimalILC.from_loop(N0, controller=controller, R2=10.0)
    agreement = float(np.linalg.norm(riccati.update(u, e) - dense.update(u, e)) / np.linalg.norm(dense.update(u, e)))
    Ns = settings["N_values"]
    exponents = {f"{k}_exponent": fitted_exponent(Ns, v) for k, v in series.items()}
    return {"figures": figures, "rows": rows, "exponents": exponents,
            "riccati_vs_dense_relative_difference_N400": agreement,
            "dense_matrix_bytes_at_max_N": 8 * max(Ns) ** 2}


# --- the divergence guard ------------------------------------------------------------------------------------


GUARD_LEAD = 0.02  # [s] the guard benchmark's lead, delta = GUARD_LEAD / T samples (the paper's 2 samples at 10 ms)


def bench_guard(settings: dict[str, Any]) -> dict[str, Any]:
    """`mjilc.analysis.guard.guard_conventional` time against N (T = 4 / N, delta = 20 ms / T): the paper's design
    (Q 15 rad/s, gamma 0.5; settled by sigma_max) and Q = 1 (dense rho at N = 400; above DENSE_MAX the whole
    budget of Lanczos and Arnoldi steps, inconclusive; full mode only at the largest N)."""
    from ..analysis.guard import guard_conventional
    from ..learning.ilc import ConventionalILC
    from ..analysis.lifted import loop_model
    from ..control.feedback import ControllerParams

    rep = settings["guard_repeats"]
    figures: dict[str, Any] = {}
    rows: list[dict[str, Any]] = []
    paper_times: list[float] = []
    for N in settings["N_values"]:
        T = TRIAL_DURATION / N
        model = loop_model(controller=ControllerParams(T=T))
        delta = max(1, round(GUARD_LEAD / T))
        for key, cutoff in (("paper", 15.0), ("q1", None)):
            if key == "q1" and settings["quick"] and N == max(settings["N_values"]):
                continue
            ilc = ConventionalILC(T=T, cutoff=cutoff, delta=delta)
            reports = []
            times = _per_call(lambda: reports.append(guard_conventional(ilc, model, N)), repeats=rep, min_time=0.0,
                              warmup=0)
            r = reports[-1]
            figures[f"guard_{key}_N{N}"] = _stats(times, "s", f"guard_conventional, cutoff={cutoff}, delta={delta}")
            rows.append({"N": N, "design": key, "delta": delta, "decision": r.decision, "criterion": r.criterion,
                         "value": r.value, "structural_count": len(r.structural_samples)})
            if key == "paper":
                paper_times.append(figures[f"guard_{key}_N{N}"]["median"])
    return {"figures": figures, "rows": rows, "exponent": fitted_exponent(settings["N_values"], paper_times)}


# --- the whole bench -------------------------------------------------------------------------------------------


def bench_scheduler(settings: dict[str, Any]) -> dict[str, Any]:
    """How long a sweep takes to refuse an unreachable Dask scheduler (timeout 0.5 s); {} without the extra."""
    try:
        import distributed  # noqa: F401 -- the optional extra; without it there is nothing to measure
    except ImportError:
        return {}
    import socket

    from ..errors import ConfigError
    from .sweep import run_sweep

    example = Path(__file__).resolve().parents[2] / "examples" / "sweep.toml"
    if not example.exists():  # an installed wheel has no examples/
        return {}
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(settings["repeats"]):
            with socket.socket() as sock:  # a port nothing listens on: bound, then released
                sock.bind(("127.0.0.1", 0))
                port = sock.getsockname()[1]
            t0 = time.perf_counter()
            try:
                run_sweep(example, Path(tmp) / "out", scheduler=f"tcp://127.0.0.1:{port}", quick=True,
                          scheduler_timeout=0.5, progress=False)
            except ConfigError:
                times.append(time.perf_counter() - t0)
            else:  # pragma: no cover -- something answered on the port: not the case measured
                continue
    if not times:
        return {}
    return {"sweep_unreachable_scheduler_refusal": _stats(
        times, "s", "run_sweep refusing a closed local port with scheduler_timeout = 0.5 s")}


def bench_constrained_solve(settings: dict[str, Any]) -> dict[str, Any]:
    """One constrained ILC iteration's QP solve (warm, after setup) at N = 400 and N = 4000 on the clipped paper
    joint (`mjilc.experiments.bench_constrained`: u_max = 0.3 N m, du_max = 5 N m/s, PIQP)."""
    from .bench_constrained import bench_constrained

    res = bench_constrained((400, 4000), repeats=settings["guard_repeats"] + 2)
    return {f"constrained_solve_N{N}": _stats(res[str(N)]["solve_times_s"], "s",
                                              f"one constrained ILC iteration (PIQP, warm) at N = {N}, "
                                              f"{res[str(N)]['variables']} QP variables")
            for N in (400, 4000)}


def bench_servo_identify(settings: dict[str, Any]) -> dict[str, Any]:
    """One M1 least-squares fit of the XL330 servo (`mjilc.servo.bench.bench_identify_m1`, from BAM's m1.json;
    goal: <= 60 s on the 9 training logs on a 2-core machine). Quick mode stops the fit after 2
    evaluations (status 0), so its figure is not the goal's."""
    from ..servo.bench import bench_identify_m1

    r = bench_identify_m1(max_nfev=2 if settings["quick"] else None)
    short = "; quick: stopped after 2 evaluations" if settings["quick"] else ""
    return {"servo_identify_m1": _stats([r["seconds"]], "s",
                                        f"one M1 fit of the XL330 servo on {r['logs']} logs (goal <= {r['goal_s']:g} "
                                        f"s{short}): status {r['status']}, {r['nfev']} evaluations, training RMS "
                                        f"{1e3 * r['rms_rad']:.1f} mrad, load {r['load_average_before'][0]:.1f} "
                                        f"-> {r['load_average_after'][0]:.1f}")}


def run_bench(*, quick: bool = False) -> dict[str, Any]:
    """Run every benchmark (module docstring) and return the result as a JSON-ready dict.

    Keys: "schema", "settings", "machine", "versions", "summary" (the headline numbers, flat, all > 0),
    "figures" (every measured figure as {min, median, max, unit, repeats, what}, all > 0), "derived" (signed
    differences of medians: closed loop minus replay per sample [us], MuJoCo protocol minus simulate [s]),
    "ilc_scaling" (rows per N, fitted exponents), "guard_scaling" (the guard's decision per N and design),
    "mujoco_substeps", "not_measured" (a row that cannot run here -> why: the memory row from an installed wheel,
    `memory_not_measured`), "wall_time_s". Full mode takes a few minutes, quick mode well under one."""
    t_start = time.perf_counter()
    settings_ = settings(quick=quick)
    result: dict[str, Any] = {"schema": SCHEMA, "settings": settings_, "machine": machine(), "versions": versions()}
    figures: dict[str, Any] = {}
    plants = bench_plants(settings_)
    substeps = {k: plants.pop(k) for k in [k for k in plants if k.startswith("mujoco_substeps_")]}
    figures.update(plants)
    ilc = bench_ilc(settings_)
    figures.update(ilc["figures"])
    guard = bench_guard(settings_)
    figures.update(guard["figures"])
    figures.update(bench_stribeck(settings_))
    protocol = bench_protocol(settings_)
    mujoco_difference = protocol.pop("_protocol_mujoco_difference")
    figures.update(protocol)
    figures.update(bench_memory(settings_))
    not_measured = {"memory": why} if (why := memory_not_measured()) is not None else {}
    batch = bench_batch(settings_)
    figures.update(batch["figures"])
    arm = bench_puma560(settings_)
    figures.update(arm)
    figures.update(bench_scheduler(settings_))
    figures.update(bench_constrained_solve(settings_))
    figures.update(bench_servo_identify(settings_))
    result["arm"] = {
        "closed_loop_ratio": arm["arm_mujoco_closed_loop_ratio"]["median"],
        "closed_over_replay_ratio": arm["arm_mujoco_replay_episode"]["median"] / arm["arm_mujoco_closed_episode"]["median"],
        "mujoco_closed_episode_s": arm["arm_mujoco_closed_episode"]["median"],
        "reference_episode_s": arm["arm_reference_closed_episode"]["median"],
        "reference_over_mujoco_ratio": arm["arm_reference_closed_episode"]["median"]
        / arm["arm_mujoco_closed_episode"]["median"],
    }
    N_max = max(settings_["N_values"])
    summary = {
        "mujoco_closed_loop_ratio": figures["mujoco_closed_loop_ratio_default"]["median"],
        "mujoco_closed_loop_ratio_T_over_10": figures["mujoco_closed_loop_ratio_T_over_10"]["median"],
        "mujoco_closed_over_replay_ratio": figures["mujoco_closed_over_replay_ratio_default"]["median"],
        "loop_null_plant_us_per_sample": figures["loop_null_plant_us_per_sample"]["median"],
        "mujoco_raw_samples_per_s": figures["mujoco_raw_samples_per_s_default"]["median"],
        "mujoco_closed_samples_per_s": figures["mujoco_closed_samples_per_s_default"]["median"],
        "analytic_closed_samples_per_s": figures["analytic_closed_samples_per_s"]["median"],
        "analytic_over_mujoco_raw_ratio": figures["analytic_over_mujoco_raw_ratio"]["median"],
        "protocol_mujoco_s": figures["protocol_mujoco_total"]["median"],
        "protocol_mujoco_simulate_s": figures["protocol_mujoco_simulate"]["median"],
        "protocol_outputs_s": figures["protocol_outputs"]["median"],
        "protocol_mujoco_over_physics": figures["protocol_mujoco_total_over_physics"]["median"],
        "protocol_mujoco_simulate_over_physics": figures["protocol_mujoco_simulate_over_physics"]["median"],
        "protocol_analytic_s": figures["protocol_analytic_total"]["median"],
        "protocol_analytic_simulate_s": figures["protocol_analytic_simulate"]["median"],
        "protocol_analytic_over_physics": figures["protocol_analytic_total_over_physics"]["median"],
        **ilc["exponents"],
        f"conventional_update_N{N_max}_s": figures[f"conventional_update_N{N_max}"]["median"],
        f"norm_optimal_update_N{N_max}_s": figures[f"norm_optimal_update_N{N_max}"]["median"],
        f"norm_optimal_construct_N{N_max}_s": figures[f"norm_optimal_construct_N{N_max}"]["median"],
        f"norm_optimal_r2_10_update_N{N_max}_s": figures[f"norm_optimal_r2_10_update_N{N_max}"]["median"],
        f"norm_optimal_r2_10_construct_N{N_max}_s": figures[f"norm_optimal_r2_10_construct_N{N_max}"]["median"],
        f"guard_paper_N{N_max}_s": figures[f"guard_paper_N{N_max}"]["median"],
        "guard_paper_exponent": guard["exponent"],
        "guard_q1_N4000_s": figures["guard_q1_N4000"]["median"],
        "constrained_solve_N400_s": figures["constrained_solve_N400"]["median"],
        "constrained_solve_N4000_s": figures["constrained_solve_N4000"]["median"],
        **({"protocol_peak_rss_bytes": figures["protocol_peak_rss"]["median"],
            "protocol_rss_after_imports_bytes": figures["protocol_rss_after_imports"]["median"]}
           if "protocol_peak_rss" in figures else {}),
        # serial against lock-step batched (`bench_batch`): minimum of repeats
        **{f"{k}_mujoco_{m}_over_serial_physics": figures[f"batch_{k}_mujoco_{m}_over_serial_physics"]["min_over_min"]
           for k in ("protocol", "sweep64") for m in ("batched", "serial")},
        "analytic_batch64_speedup": figures["batch_analytic_speedup_B64"]["max"],
        **{f"mujoco_{name}_B{B}_threads2_over_mj_step":
           figures[f"batch_mechanism_{name}_B{B}_threads2_over_mj_step"]["min_over_min"]
           for name in ("batch", "rollout") for B in (5, 64)},
        **({"arm_batched_over_serial": figures["batch_arm_puma560_batched_over_serial"]["min_over_min"]}
           if "batch_arm_puma560_batched_over_serial" in figures else {}),
    }
    result["summary"] = summary
    result["not_measured"] = not_measured  # row -> why it was not measured here (the memory row from a wheel)
    N_ep = settings_["episode_N"]
    result["derived"] = {  # signed differences of medians (may be <= 0 within the noise)
        f"mujoco_overhead_us_per_sample_{t}": (figures[f"mujoco_closed_episode_{t}"]["median"]
                                               - figures[f"mujoco_replay_episode_{t}"]["median"]) / N_ep * 1e6
        for t in ("default", "T_over_10")}
    result["derived"]["protocol_mujoco_total_minus_simulate_s"] = statistics.median(mujoco_difference)
    result["figures"] = figures
    result["ilc_scaling"] = {"rows": ilc["rows"], "exponents": ilc["exponents"],
                             "riccati_vs_dense_relative_difference_N400":
                                 ilc["riccati_vs_dense_relative_difference_N400"],
                             "dense_matrix_bytes_at_max_N": ilc["dense_matrix_bytes_at_max_N"]}
    result["guard_scaling"] = {"rows": guard["rows"], "paper_exponent": guard["exponent"]}
    result["mujoco_substeps"] = substeps
    result["batch_scaling"] = {"rows": batch["scaling"], "load_1min_before_after": batch["load_1min_before_after"],
                               "what": "member-samples/s of run_episodes against B and MuJoCo threads"}
    result["machine"]["load_average_at_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    result["wall_time_s"] = time.perf_counter() - t_start
    return result


def _si(x: float, unit: str) -> str:
    if unit == "s":
        for scale, name in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us")):
            if abs(x) >= scale:
                return f"{x / scale:.3g} {name}"
        return f"{x * 1e9:.3g} ns"
    if unit == "bytes":
        return f"{x / 2**20:.0f} MiB"
    if unit == "samples/s":
        return f"{x / 1e3:.3g} k/s"
    if unit == "us":
        return f"{x:.3g} us"
    return f"{x:.3g}"


def format_bench(result: dict[str, Any]) -> str:
    """The result as a plain-text table: figure, min, median, max (then the headline numbers)."""
    s = result["settings"]
    m = result["machine"]
    v = result["versions"]
    lines = [f"mjilc bench ({'quick' if s['quick'] else 'full'}): {m['cpu']}, {m['cores']} cores; "
             f"mujoco {v['mujoco']}, numpy {v['numpy']}, scipy {v['scipy']}, python {v['python']}",
             f"  {s['note']}", ""]
    rows = [(name, f) for name, f in result["figures"].items()]
    width = max(len(n) for n, _ in rows)
    lines.append(f"{'figure':<{width}}  {'min':>11}  {'median':>11}  {'max':>11}")
    lines.append("-" * (width + 39))
    for name, f in rows:
        u = f["unit"]
        lines.append(f"{name:<{width}}  {_si(f['min'], u):>11}  {_si(f['median'], u):>11}  {_si(f['max'], u):>11}")
    lines += ["", "headline (medians; the batch, mechanism and arm ratios: minimum of repeats)"]
    sw = max(len(k) for k in result["summary"])
    for k, val in result["summary"].items():
        unit = "bytes" if k.endswith("_bytes") else "samples/s" if k.endswith("samples_per_s") else \
            "s" if k.endswith("_s") else "us" if k.endswith("_us_per_sample") else ""
        lines.append(f"  {k:<{sw}}  {_si(val, unit)}")
    for k, val in result.get("derived", {}).items():
        lines.append(f"  {k:<{sw}}  {val:.3g} {'s' if k.endswith('_s') else 'us'} (signed difference)")
    for row, why in result.get("not_measured", {}).items():
        lines.append(f"  {row}: {why}")
    lines.append(f"  wall time of the bench: {result['wall_time_s']:.1f} s")
    return "\n".join(lines)


def write_bench(path: str | Path, result: dict[str, Any]) -> None:
    """Write the result as JSON, atomically (`mjilc.io.outputs.write_json`)."""
    from ..io.outputs import write_json

    write_json(path, result)


__all__ = ["bench_memory", "bench_servo_identify", "memory_not_measured", "run_bench", "settings", "format_bench", "write_bench", "fitted_exponent", "machine",
           "versions"]
