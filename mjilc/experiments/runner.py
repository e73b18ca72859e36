"""Run an `Experiment` and write its outputs: error_norms.csv, summary.json, figures, a Rerun recording.

All approaches advance together, one iteration at a time, and error_norms.csv is rewritten (atomically)
after every iteration, so the file on disk always holds exactly the completed iterations. On Ctrl-C
(SIGINT), SIGTERM or a divergence stop, summary.json is still written, with "status" saying which and the
number of iterations done.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .. import __version__
from ..io.config import Experiment
from ..plants.drift import scaled_friction  # the drifting plant's friction in friction.png
from ..errors import ConfigError, require
from ..learning.driver import Learner, LearningResult, Terminated, drive, held_signals, interrupts
from ..analysis.criteria import FINAL_DEFINITION, final_norm
from ..io.outputs import output_path, prepare_output_dir, reconcile_outputs, write_csv, write_json
from ..plants import Plant, plant_for
from ..plants.mujoco import ROBOT_ASSETS
from ..io.progress import Progress
from ..io.run_outputs import PER_JOINT_OUTPUTS, PER_JOINT_STEMS, run_outputs  # noqa: F401 (PER_JOINT_OUTPUTS re-exported)

PlantKind = Literal["mujoco", "analytic"]
PLANTS: tuple[PlantKind, ...] = ("mujoco", "analytic")


def make_plant(exp: Experiment, kind: str) -> Plant:
    """A fresh plant of `exp.robot` for `kind` ("mujoco" or "analytic", `PLANTS`), with the experiment's
    [plant.mujoco] settings, MJCF, drift, cogging, delay and drive limit: `mjilc.plants.plant_for`, which
    chooses the class (the single joint: `MujocoJoint`, or the exact `AnalyticJoint` for Coulomb friction and
    else `IntegratedJoint` / `LuGreJoint`; an arm: `MujocoArm`, or the reference arm `ReferenceArm`)."""
    if getattr(exp, "servo", None) is not None:  # the XL330 servo's plant (docs/servo.md)
        return exp.servo.plant(kind)
    if kind not in PLANTS:
        raise ConfigError(f"plant must be one of {PLANTS}, got {kind!r}")
    return plant_for(exp.robot, kind, settings=exp.mujoco, mjcf=exp.mjcf, T=exp.controller.T, drift=exp.drift,
                     cogging=exp.cogging, delay=exp.delay, drive_limit=exp.drive_limit)


def drifting_plant(exp: Experiment, kind: str):
    """`mjilc.plants.drift.DriftingPlant` around the plant of `kind`, its friction following `exp.drift`."""
    require(exp.drift is not None, f"experiment {exp.name!r} has no [plant.drift]")
    return plant_for(exp.robot, kind, settings=exp.mujoco, mjcf=exp.mjcf, drift=exp.drift)


def drift_log(learners: list[Learner], n: int) -> dict[str, list[dict]]:
    """Approach name -> the per-trial records of its drifting plant (trials 0 .. n - 1); {} without drift."""
    return {L.approach.name: L.plant.records()[:n] for L in learners if hasattr(L.plant, "records")}


def write_drift_csv(path: Path, log: dict[str, list[dict]]) -> None:
    """drift.csv: approach, trial, the true f_c and f_v of that trial, temperature at its start and end, heat."""
    cols = ["trial", "fc", "fv", "temperature_start", "temperature_end", "heat"]
    write_csv(path, ["approach", *cols], [[name, *(r[c] for c in cols)] for name, recs in log.items() for r in recs])


def plant_friction_of(exp: Experiment):
    """The plant's friction as a run's outputs show it (the summary's "plant_friction", the true curve of the
    friction figures and the recording, the drifting law): the robot's law per joint (`Robot.friction`) when
    "plant_friction" is one of the per-joint outputs (`mjilc.io.run_outputs.run_outputs`), else the one law."""
    per_joint = "plant_friction" in per_joint_outputs(exp)
    return exp.robot.friction if per_joint else exp.robot.drives[0].friction


def true_friction(exp: Experiment):
    """The plant's friction torque as a function of velocity [rad/s] -> [N m]."""
    return plant_friction_of(exp).torque


def versions() -> dict[str, str]:
    """The versions of mjilc, Python and the libraries a run depends on (read from the installed metadata, so
    nothing is imported for it)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"mjilc": __version__, "python": platform.python_version()}
    for dist in ("numpy", "scipy", "mujoco", "rerun-sdk", "matplotlib"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "not installed"
    return out


sigterm_as_interrupt = interrupts  # the driver's signal handling, under the name sweeps import


def norms_csv_name(plant: str, primary: str) -> str:
    return "error_norms.csv" if plant == primary else f"error_norms_{plant}.csv"


def per_joint_csv_name(plant: str, primary: str, stem: str = "error_norms_per_joint") -> str:
    return f"{stem}.csv" if plant == primary else f"{stem}_{plant}.csv"


def per_joint_outputs(exp: Experiment) -> tuple[str, ...]:
    """The per-joint outputs a run of `exp` writes (`PER_JOINT_OUTPUTS`), as the one choice of a run's outputs
    names them (`mjilc.io.run_outputs.run_outputs`): all for more than one joint, none for one, whose files keep
    their documented (N,) form (error_norms.csv, the summary without per-joint entries, the recording of the
    joint and its friction; docs/architecture.md). The writers write what this names."""
    return run_outputs(exp.n_joints).per_joint


def _last_entries(exp: Experiment, res: LearningResult, stem: str) -> dict[str, Any]:
    """The summary entry "<stem>_last" of a per-joint CSV `stem`: its values at the last trial of `res`."""
    last = res.episodes[-1]
    if stem == "error_norms_per_joint":
        return {"error_norms_per_joint_last": res.error_norms_per_joint[-1].tolist()}
    from ..control.design import tool_path_error

    return {"tool_path_error_last": tool_path_error(exp.robot, last.r, last.x).summary()}


def _write_per_joint_csv(exp: Experiment, stem: str, path: Path, learners: list[Learner], n: int,
                         cache: dict) -> None:
    """One per-joint CSV of iterations 0 .. n - 1: `stem` "error_norms_per_joint" or "tool_path_error"."""
    if stem == "error_norms_per_joint":
        _write_per_joint(path, learners, n)
    else:
        write_csv(path, ["iteration", "approach", *TOOL_PATH_COLUMNS], _tool_path_rows(exp, learners, n, cache))


def _write_per_joint(path: Path, learners: list[Learner], n: int) -> None:
    """error_norms_per_joint.csv: iteration, approach, joint (1-based), ||r_j - x_j||_2 [rad]."""
    rows = []
    for k in range(n):
        for L in learners:
            for j, v in enumerate(L.episodes[k].error_norms_per_joint):
                rows.append([k, L.approach.name, j + 1, float(v)])
    write_csv(path, ["iteration", "approach", "joint", "error_norm"], rows)


TOOL_PATH_COLUMNS = ("max_position_m", "rms_position_m", "max_angle_rad", "rms_angle_rad")


def _tool_path_rows(exp: Experiment, learners: list[Learner], n: int, cache: dict) -> list[list]:
    """tool_path_error.csv rows: iteration, approach, the four summary values of `ToolPathError`."""
    from ..control.design import tool_path_error

    rows = []
    for k in range(n):
        for L in learners:
            key = (L.approach.name, k)
            if key not in cache:
                ep = L.episodes[k]
                cache[key] = tool_path_error(exp.robot, ep.r, ep.x).summary()
            rows.append([k, L.approach.name, *(cache[key][c] for c in TOOL_PATH_COLUMNS)])
    return rows


def _write_norms(path: Path, learners: list[Learner], n: int) -> None:
    header = ["iteration", *(L.approach.name for L in learners)]
    write_csv(path, header, [[k, *(L.norms[k] for L in learners)] for k in range(n)])


def approach_summary(res: LearningResult, exp: Experiment | None = None) -> dict[str, Any]:
    n = res.error_norms
    at = lambda k: float(n[k]) if k < n.size else None  # noqa: E731
    out: dict[str, Any] = {
        "status": res.status, "iterations_done": res.iterations_done,
        "norm_0": at(0), "norm_1": at(1), "norm_5": at(5),
        "final": final_norm(n) if n.size else None,
        "final_definition": FINAL_DEFINITION,
        "approach": res.approach.describe(),
    }
    limit = getattr(exp, "drive_limit", None)
    if limit is not None and res.episodes:  # [plant] u_max: how each trial met the drive's limit
        out.update(drive_use(res, limit))
    if getattr(exp, "servo", None) is not None:  # the servo's duty-limit share, RMS error per trial
        out.update(exp.servo.approach_extras(res))
    for stem in (per_joint_outputs(exp) if exp is not None and res.episodes else ()):
        if stem in PER_JOINT_STEMS:  # (error_norms_per_joint, then tool_path_error)
            out.update(_last_entries(exp, res, stem))
    if res.approach.learns_friction:
        # theta: one array for one joint, a tuple of one per joint for n joints
        per_joint = bool(res.estimates) and isinstance(res.estimates[0], tuple)
        out["theta_per_estimation"] = [[np.asarray(x).tolist() for x in t] if per_joint else np.asarray(t).tolist()
                                       for t in res.estimates]
        if per_joint and hasattr(res.approach.friction, "bases"):
            from ..learning.per_axis import learned_friction

            out["learned_friction"] = learned_friction(res.approach.friction, res.estimates)
        if res.approach.basis.describe()["kind"] in ("coulomb", "coulomb_viscous"):
            out["fc_per_estimation"] = [[float(x[0]) for x in t] if per_joint else float(t[0]) for t in res.estimates]
    return out


AT_LIMIT_TOL = 1e-9  # [N m]: a request within this of a limit is at it (the QP's bound holds to ~1e-10 relative)


def drive_use(res: LearningResult, limit: Any) -> dict[str, Any]:
    """Per trial k of `res`, from `Episode.u` (the torque the controller asked for, before the drive's clip):
    "samples_at_limit"[k], the samples (times joints) with u >= u_max - `AT_LIMIT_TOL` or u <= u_min +
    `AT_LIMIT_TOL` (what the drive clipped, and what a constrained learner put exactly on the bound), and
    "largest_request"[k] = max |u| [N m]; on an arm also "largest_request_per_joint_last" [N m], (n,).
    `limit` = (u_min, u_max), each a number or one per joint [N m]."""
    lo, hi = (np.asarray(x, dtype=float) for x in limit)
    at, largest = [], []
    for ep in res.episodes:
        u = np.asarray(ep.u, dtype=float)
        at.append(int(np.count_nonzero((u >= hi - AT_LIMIT_TOL) | (u <= lo + AT_LIMIT_TOL))))
        largest.append(float(np.max(np.abs(u))))
    out: dict[str, Any] = {"samples_at_limit": at, "largest_request": largest,
                           "drive_limit": {"u_min": lo.tolist(), "u_max": hi.tolist()}}
    last = np.asarray(res.episodes[-1].u, dtype=float)
    if last.ndim == 2 and last.shape[1] > 1:
        out["largest_request_per_joint_last"] = np.max(np.abs(last), axis=0).tolist()
    return out


def plant_agreement(a: dict[str, LearningResult], b: dict[str, LearningResult]) -> dict[str, Any]:
    """Largest relative difference |a - b| / b between two plants' error-norm curves (same approaches)."""
    worst, where = 0.0, None
    for name in a:
        na, nb = a[name].error_norms, b[name].error_norms
        m = min(na.size, nb.size)
        rel = np.abs(na[:m] - nb[:m]) / np.abs(nb[:m])
        if rel.size and rel.max() > worst:
            worst, where = float(rel.max()), {"approach": name, "iteration": int(np.argmax(rel))}
    return {"max_relative_difference": worst, "at": where, "expected_at_most": 0.02}


def check_convergence(exp: Experiment) -> list[tuple[str, Any]]:
    """The divergence guard (`mjilc.analysis.guard`) for every conventional-ILC and norm-optimal approach on the
    friction-free loop, and the gradient, model-free and constrained learners' own reports: (approach name,
    `GuardReport`), one guard per distinct conventional or norm-optimal design (`_guard_of`)."""
    out = []
    cache: dict[tuple, Any] = {}
    for a in exp.approaches:
        if a.ilc_kind in ("gradient", "model-free", "constrained"):  # on an arm: their guard per axis
            out.append((a.name, _guard_of(exp, a)))
            continue
        if a.ilc_kind == "norm-optimal":  # its iteration matrix on the loop that runs (per axis on an arm)
            key: tuple = ("norm-optimal", a.injection,
                          repr(sorted(getattr(a.ilc, "options", {"name": a.name}).items())))
        elif a.ilc_kind == "conventional":  # eq. 2's M = Q(I - L T_u) on the loop (per axis on an arm)
            key = (a.cutoff, a.order, a.gamma, a.delta, a.injection)
        else:
            continue
        if key not in cache:
            cache[key] = _guard_of(exp, a)
        out.append((a.name, cache[key]))
    return out


def _norm_optimal_guard(exp: Experiment, a, ctx: Any) -> Any:
    """`mjilc.analysis.guard.guard_norm_optimal` of a norm-optimal (or two-step) approach built in the context
    `ctx`: each of its learner's axes (the learner itself for the single joint) on its loop model of the context
    (`mjilc.learning.approach.loops_of`: the joint that runs, with an actuator delay the delayed loop,
    docs/disturbances.md; on an arm each joint's own axis model), the reports as one."""
    from ..analysis.guard import guard_norm_optimal
    from ..learning.approach import loops_of

    loops = loops_of(ctx)
    pairs = zip(loops.axes(a.build_ilc(ctx)), loops.models(exp.delay), strict=True)
    return loops.report([guard_norm_optimal(x, m) for x, m in pairs], "norm-optimal")


def _guard_of(exp: Experiment, a) -> Any:
    """The guard's report of approach `a` on the learner's context (its model: the nominal one, else the plant's
    joint; the start pose r[0]; `a`'s injection):

    * conventional ILC: `mjilc.analysis.guard.guard_conventional` on each loop model of the context
      (`mjilc.learning.approach.loops_of`, the choice the learners' factory makes): the single joint's PD loop,
      with an actuator delay the delayed loop (eq. 4 then predicts the lead, docs/disturbances.md); on an arm
      each joint's own loop model at the start pose under its PID (`mjilc.learning.per_axis.per_axis_models` of
      the nominal model), the axes' reports as one (`mjilc.learning.per_axis.per_axis_guard`,
      docs/arm-learning.md);
    * norm-optimal (and two-step): `_norm_optimal_guard`;
    * gradient, model-free, constrained: the learner's own (beta sigma_max(T)^2 < 2, `mjilc.learning.gradient`;
      the constrained one's unconstrained norm-optimal contraction, `mjilc.learning.constrained.ConstrainedILC.guard`)."""
    from ..analysis.guard import guard_conventional
    from ..learning.approach import LearningContext, loops_of

    ctx = LearningContext(T=exp.controller.T, N=exp.reference.N, n_joints=exp.reference.n_joints,
                          model=exp.joint if exp.model is None else exp.model, controller=exp.controller,
                          injection=a.injection, start=exp.reference.r[0], reference=exp.reference)
    if a.ilc_kind == "conventional":
        loops, ilc = loops_of(ctx), a.conventional(exp.controller.T)
        return loops.report([guard_conventional(ilc, m, ctx.N) for m in loops.models(exp.delay)], "conventional")
    if a.ilc_kind == "norm-optimal":
        return _norm_optimal_guard(exp, a, ctx)
    return a.build_ilc(ctx).guard


def learners_for(exp: Experiment, plant_kind: str) -> list[Learner]:
    """One `Learner` per approach of `exp` on a fresh plant of `plant_kind`, with the experiment's controller
    design, its feed-forward (a fresh one per learner; for an arm the inverse dynamics of the nominal model, for
    the joint the design's eq. 32) and its nominal model (None: the plant's own)."""
    return [Learner(a, plant=make_plant(exp, plant_kind), reference=exp.reference, seed=exp.seed,
                    controller=exp.controller, feedforward=exp.feedforward() if exp.feedforward else None,
                    model=exp.model, noise_variance=exp.noise_variance, sensor=exp.sensor) for a in exp.approaches]


def simulate(exp: Experiment, plant_kind: str | None = None, *, threads: int | None = None,
             batch: bool = True) -> dict[str, LearningResult]:
    """Run every approach of `exp` for its iterations (interleaved by `mjilc.learning.driver.drive`, stopping all at a
    divergence) and return approach name -> LearningResult; no files. The building block of sweeps: SIGINT and
    SIGTERM are re-raised (KeyboardInterrupt, `Terminated`) so that the study around it stops. batch: each
    round's trials as one lock-step batch (`mjilc.control.batch`; MuJoCo on `threads` threads, default the cores)."""
    learners = learners_for(exp, plant_kind or exp.plant_kind)
    outcome = drive(learners, exp.iterations, batch=batch, threads=threads)
    if outcome.signal is not None:  # a study of many runs ends on an interrupt: the caller keeps what finished
        raise Terminated() if outcome.signal == "SIGTERM" else KeyboardInterrupt()
    return {L.approach.name: L.result(outcome.done) for L in learners}


def fig5_pair(names: list[str], approaches) -> tuple[str, str]:
    """The two approaches Fig. 5 compares: the first ILC-only approach and the first that learns friction with
    ILC on top (the paper's I and III-1); else the first and the last."""
    ilc_only = [a.name for a in approaches if a.ilc is not None and a.friction is None]
    both = [a.name for a in approaches if a.ilc is not None and a.friction is not None]
    if ilc_only and both:
        return ilc_only[0], both[0]
    return names[0], names[-1]


ARM_FIGURES = ("fig4.png", "joint_errors.png", "tool_path.png")  # former name: `plots.ARM_FIGURES`


def run_experiment(exp: Experiment, out: str | Path, *, force: bool = False, plants: tuple[str, ...] | None = None,
                   quiet: bool = False, rrd_name: str | None = None,
                   guard: list[tuple[str, Any]] | None = None, threads: int | None = None,
                   batch: bool = True) -> dict[str, Any]:
    """Run every approach of `exp` on each plant in `plants` (default: the experiment's) and write the outputs.

    Returns the summary (also written as summary.json). The first plant's curves go to error_norms.csv,
    the others' to error_norms_<plant>.csv. `guard`: the `check_convergence(exp)` already taken (the CLI
    takes it before deciding to run); computed here otherwise. It goes into the summary as
    "convergence_guard": approach name -> the guard's report (decision, criterion, value, structural samples,
    figures); its wall time (all designs, seconds) is "wall_time_s"["convergence_guard"], beside the others.
    batch: all approaches of a plant advance in one lock-step batch per iteration (`mjilc.control.batch`), MuJoCo on
    `threads` threads (default: the cores); the serial loop's numbers (docs/batch.md)."""
    if getattr(exp, "servo", None) is not None and not exp.servo.part:  # one run per servo log
        return exp.servo.run(run_experiment, exp, out, force=force, plants=plants, quiet=quiet, rrd_name=rrd_name,
                             guard=guard, threads=threads, batch=batch)
    plants = plants or (exp.plant_kind,)
    for p in plants:
        if p not in PLANTS:
            raise ConfigError(f"plant must be one of {PLANTS}, got {p!r}")
    if len(plants) > 1:  # `build` bounded one plant's trials; each plant keeps its own (docs/faults.md, Resource bounds)
        from ..io.config import check_resources

        check_resources(exp.reference.N, exp.iterations, exp.approaches, plants=len(plants),
                        n_joints=exp.reference.n_joints)
    if guard is None:
        guard = check_convergence(exp)
    folder = prepare_output_dir(out, force=force)
    progress = Progress(enabled=None if not quiet else False)
    start = time.perf_counter()
    results: dict[str, dict[str, LearningResult]] = {}
    wall: dict[str, float] = {}
    drift_logs: dict[str, dict[str, list[dict]]] = {}
    status, message, done = "completed", "", 0
    per_joint_stems = [o for o in per_joint_outputs(exp) if o in PER_JOINT_STEMS]
    total = len(plants) * exp.iterations * len(exp.approaches)
    steps = 0
    written: list[str] = []
    missing: list[str] = []
    in_outputs = False
    try:
        for plant_kind in plants:
            t_plant = time.perf_counter()
            learners = learners_for(exp, plant_kind)
            csv_path = folder / norms_csv_name(plant_kind, plants[0])

            def on_trial(L: Learner, k: int, plant_kind: str = plant_kind) -> None:
                nonlocal steps
                steps += 1
                progress.update(steps, total, f"{plant_kind} {L.approach.name} it {k}")

            tool_cache: dict = {}

            def on_round(k: int, learners: list[Learner] = learners, csv_path: Path = csv_path,
                         plant_kind: str = plant_kind, tool_cache: dict = tool_cache) -> None:
                if exp.outputs["csv"]:
                    _write_norms(csv_path, learners, k + 1)
                    for stem in per_joint_stems:
                        _write_per_joint_csv(exp, stem, output_path(folder, per_joint_csv_name(plant_kind, plants[0],
                                                                                               stem)),
                                             learners, k + 1, tool_cache)

            outcome = drive(learners, exp.iterations, on_trial=on_trial, on_round=on_round,
                            what=f"on the {plant_kind} plant", batch=batch, threads=threads)
            done = outcome.done
            if outcome.status != "completed":
                status, message = outcome.status, outcome.message
            results[plant_kind] = {L.approach.name: L.result(done) for L in learners}
            drift_logs[plant_kind] = drift_log(learners, done)
            if exp.drift is not None and exp.outputs["csv"] and done:
                name = "drift.csv" if plant_kind == plants[0] else f"drift_{plant_kind}.csv"
                write_drift_csv(folder / name, drift_logs[plant_kind])
                written.append(name)
            wall[plant_kind] = time.perf_counter() - t_plant
            if exp.outputs["csv"] and done:
                written.append(csv_path.name)
                written += [per_joint_csv_name(plant_kind, plants[0], stem) for stem in per_joint_stems]
            if status != "completed":
                break
        progress.close()
        if status == "completed":
            in_outputs = True
            with interrupts():
                _write_outputs(exp, folder, results, plants, rrd_name, written, missing, drift_logs)
    except KeyboardInterrupt as exc:  # the output phase, or a second signal just after the trials' own one
        sig = "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
        if in_outputs:
            status, message = "interrupted", f"{sig} while writing the outputs; missing: {', '.join(missing) or 'none'}"
        elif status != "interrupted":
            status, message = "interrupted", f"{sig} after the trials; {done} iterations complete"
    except OSError as exc:  # disk full, permission, ...: the completed iterations are kept
        status = "failed"
        where = exc.filename or folder
        message = f"writing {where}: {exc.strerror or exc}; missing: {', '.join(missing) or 'none'}"
    finally:
        progress.close()
    summary = None
    try:
        with held_signals() as held:  # a second signal cannot stop the summary from being written
            late = held.pending()
            if late and status == "completed":
                status, message = "interrupted", f"{late} after every output was written"
            summary = _summary(exp, plants, results, status, message, done, guard, wall, start, written, missing)
            reconcile_outputs(folder, summary["outputs"])  # docs/faults.md: the disk's truth, stale files listed
            if exp.drift is not None:  # each approach's true friction and temperature per trial
                summary["plant_drift"] = {"law": exp.drift.describe(), "per_trial": drift_logs}
            if exp.outputs["summary"]:
                try:
                    write_json(folder / "summary.json", summary)
                except OSError as exc:
                    summary["status"] = "failed"
                    summary["message"] = f"writing {exc.filename or folder / 'summary.json'}: {exc.strerror or exc}"
    except KeyboardInterrupt as exc:  # held while the summary was written: it goes on, with the summary written
        exc.summary = summary  # the run's ending as summary.json says it (the CLI's exit follows it, not the signal)
        raise
    return summary


def _planned_outputs(exp: Experiment, primary: dict[str, LearningResult], rrd_name: str) -> list[str]:
    from ..io import plots

    names = []
    if exp.outputs["figures"]:
        names += plots.figure_names(exp.n_joints, any(r.friction_model is not None for r in primary.values()),
                                    plots.iterations_of(primary))  # no Fig. 4 of one trial
    if exp.outputs["rerun"]:
        names.append(rrd_name)
    return names


def _write_outputs(exp: Experiment, folder: Path, results: dict[str, dict[str, LearningResult]],
                   plants: tuple[str, ...], rrd_name: str | None, written: list[str], missing: list[str],
                   drift_logs: dict | None = None) -> None:  # the drifting plant's friction
    """Figures and the recording of the first plant, in order; `missing` holds what is not yet written, so an
    interrupt or an error can say what is missing."""
    primary = results[plants[0]]
    rrd = rrd_name or f"{exp.name}.rrd"
    missing[:] = _planned_outputs(exp, primary, rrd)

    def done(name: str) -> None:
        missing.remove(name)
        written.append(name)

    drift = None if exp.drift is None else ((drift_logs or {}).get(plants[0]),
                                            lambda fc, fv: scaled_friction(plant_friction_of(exp), fc, fv).torque)
    if exp.outputs["figures"]:
        from ..io import plots

        plots.experiment_figures(results, plants, folder, done, name=exp.name, reference=exp.reference,
                                 robot=exp.robot,
                                 true_friction=true_friction(exp), fig5_pair=fig5_pair(list(primary), exp.approaches),
                                 drift=drift)
    if exp.outputs["rerun"]:
        from ..io import record

        config, recording_id = {**exp.config, "plant_run": plants[0]}, f"{exp.name}-seed{exp.seed}"
        if "bodies" in per_joint_outputs(exp):  # the arm's recording shows its bodies, stepped through MuJoCo
            record.write_arm_recording(output_path(folder, rrd), primary, exp.robot, config=config,
                                       recording_id=recording_id, plant=make_plant(exp, "mujoco"))
        else:
            record.write_recording(output_path(folder, rrd), primary, true_friction=true_friction(exp), config=config,
                                   recording_id=recording_id, drift=drift)
        done(rrd)


def _summary(exp: Experiment, plants: tuple[str, ...], results: dict[str, dict[str, LearningResult]], status: str,
             message: str, done: int, guard, wall: dict[str, float], start: float, written: list[str],
             missing: list[str]) -> dict[str, Any]:
    summary: dict[str, Any] = {
        "status": status,
        "message": message or f"{exp.iterations} iterations on {', '.join(plants)}",
        "iterations_done": done if status != "completed" else exp.iterations,
        "iterations_requested": exp.iterations,
        "plants": list(results),
        "outputs": {"written": [*written, "summary.json"] if exp.outputs["summary"] else list(written),
                    "missing": list(missing)},
        "config": exp.config,
        "plant_friction": plant_friction_of(exp).describe(),
        "plant_settings": {"mujoco": {"version": versions()["mujoco"], **exp.mujoco.as_dict(),
                                      "mjcf": str(exp.mjcf) if exp.mjcf else
                                      f"bundled:assets/{ROBOT_ASSETS[exp.robot.name]}"}},
        "results": {p: {name: approach_summary(r, exp) for name, r in res.items()} for p, res in results.items()},
        "convergence_guard": {name: report.as_dict(timing=False) for name, report in guard},
        "versions": versions(),
        "wall_time_s": {**wall, "total": time.perf_counter() - start,
                        "convergence_guard": sum(r.wall_time_s for r in {id(r): r for _, r in guard}.values())},
    }
    if getattr(exp, "servo", None) is not None:  # the servo's settings, not the joint's
        summary.update(exp.servo.summary_extras())
    if "arm" in per_joint_outputs(exp):
        summary["arm"] = exp.arm.describe()
    if len(results) == 2:
        a, b = results[plants[0]], results[plants[1]]
        summary["plant_agreement"] = {"plants": list(plants), **plant_agreement(a, b)}
    return summary


__all__ = ["ARM_FIGURES", "AT_LIMIT_TOL", "drive_use", "PER_JOINT_STEMS", "PLANTS", "PlantKind", "TOOL_PATH_COLUMNS", "Terminated", "approach_summary", "check_convergence",
           "drift_log", "drifting_plant", "fig5_pair", "learners_for", "make_plant", "norms_csv_name",
           "per_joint_csv_name", "per_joint_outputs", "plant_agreement", "plant_friction_of", "run_experiment", "sigterm_as_interrupt",
           "simulate", "true_friction", "versions", "write_drift_csv"]
