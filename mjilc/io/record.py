"""Rerun recordings (`.rrd`) of learning runs: the only module that imports rerun (rerun-sdk 0.41).

Entity paths (approach names escaped with `rr.escape_entity_path_part`):

What a file keeps (`chosen_iterations`, docs/recordings.md): every iteration's error norm, and the trajectories of
0, 1, the last and a few log-spaced iterations of each approach (keep = "selected", the default: paper.rrd
20.5 MB -> 3.0 MB), or of every iteration (keep = "all"); the experiment file chooses with ``[outputs] record``,
read from the resolved configuration each writer is given (`record_choice`). No view of the default blueprints
draws more than `MAX_SERIES` series: they are grouped by approach or joint, one tab each.

Lines or bars: Rerun 0.41 plots a line only against a timeline, and one timeline is active in the whole viewer
(rerun-io/rerun#8286 asks for an arbitrary x axis). Everything over the trial time is a line on ``time``;
what is indexed by the iteration or by the velocity (error norms, friction curves, a drifting plant's f_c and
temperature per trial) is a static bar chart, the one plot Rerun draws whatever the active timeline, so every
view of the default blueprint shows its data on open. The friction the viewer shows first is the last trial's,
as lines over time (`log_friction_trial`); the curves over velocity are bars in a tab behind it.

- ``trajectories/{approach}/{signal}/k{k}``: signal in `SIGNALS` of iteration k against the trial time, on the
  ``time`` timeline (duration, t [s]), the only timeline in the file. The iteration is a path part: a
  time-series view plots against the active timeline, so all iterations in one entity would share the same
  t values and draw as a single zig-zag; one entity per iteration overlays cleanly.
- ``error_norms/{approach}``: ||r - x_k||_2 [rad] for k = 0, 1, ... as a static bar chart (bars of the
  approaches side by side, centred within 0.4 of k).
- ``friction/true`` and ``friction/learned/{approach}`` (approaches with a learned model; "learned/" keeps an
  approach called "true" apart): friction torque [N m] over velocity [rad/s] as static bar charts (see
  `log_friction`).
- ``friction_trial/plant`` and ``friction_trial/{approach}``: the plant's friction tau_F(x') along the shown
  trial and each learning approach's feed-forward u_fric [N m] of its last trial, on ``time``; with a drifting
  plant ``friction_trial/plant/{approach}``, each learner's own plant in its last trial, instead of the first;
- ``drift/fc/{approach}`` and ``drift/temperature_start/{approach}`` (runs with [plant.drift], given `drift`): the
  plant's f_c [N m] and temperature [deg C] per trial as static bar charts;
- ``config``: the resolved configuration as a Markdown document with a JSON block (static).

Every view of the default blueprint shows its data when the file is opened (`blueprint`);
`read_blueprint` and `view_entities` (tests/recordings.py) let a test check that without a browser, and
``scripts/screenshot_recording.py`` shows it in one.

An arm's recording (`write_arm_recording`) adds a 3D view:

- ``arm/geoms/g{i}``: the MJCF's geoms as Rerun primitives (capsules, cylinders, spheres, boxes; static, in the
  geom's frame), moved by a `Transform3D` per sample on the ``time`` timeline (the first approach's last trial);
- ``arm/tool``: the tool frame's origin on the ``time`` timeline;
- ``arm/tool_path/reference`` and ``arm/tool_path/{approach}``: the reference and actual tool paths [m] as
  static line strips; ``joint_errors/{approach}/e{j}``: r_j - x_j [rad] and ``tool_path_error/{approach}``:
  ||p_ref - p|| [m] of the last trial on ``time`` (a tab per approach, a series per joint);
- ``arm_iterations/k{k}/geoms/g{i}``: the first approach's arm in trials 0, 1 and 5 (where they exist, before the
  last), each in its own 3D view (tabs beside the last trial's), and ``iteration_errors/{approach}/e{j}/k{k}``:
  r_j - x_j [rad] of the chosen iterations on ``time`` (the first approach's in a tab per joint).

Files carry no wall-clock time: log_time and log_tick are off and the recording properties (which hold a
start time) are not sent. Files of the same data still differ byte-wise (chunk and row ids); compare them
with `read_scalars` (tests/recordings.py).
"""

from __future__ import annotations

import errno
import json
import os
import uuid
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

# Rerun's Rust side logs a failed file write to stderr itself; the failure is detected here (`_check_complete`) and
# reported once, in the run's one-line message, so its own log is off unless the user sets RUST_LOG
os.environ.setdefault("RUST_LOG", "off")
import rerun as rr  # noqa: E402
import rerun.blueprint as rrb  # noqa: E402

from ..errors import ConfigError, require
from .outputs import atomic_write

if TYPE_CHECKING:
    from ..learning.driver import LearningResult

SIGNALS = ("r", "x", "y", "e", "u", "u_fric", "u_ilc")
# matplotlib's tab10, so an approach has the same colour in the recording as in the PNG figures
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
SIGNAL_COLORS = dict(zip(SIGNALS, PALETTE))
TRUE_COLOR = (220, 220, 220)  # light grey: readable on the viewer's dark background
TIMELINE = "time"  # the one timeline: trial time t [s]


KEEP = ("selected", "all")  # what a recording keeps of the trajectories: chosen iterations (default) or every one
MAX_SERIES = 8  # no view of the default blueprints draws more series than this (they are grouped by joint)


def chosen_iterations(iterations: int, keep: str = "selected", *, count: int = 4) -> list[int]:
    """The iterations whose full trajectories a recording holds: with keep = "all" every one; with "selected"
    0, 1, the last and `count` log-spaced ones between (round(geomspace(2, last - 1, count))), sorted, so a
    50-iteration run keeps 0, 1, 2, 6, 17, 48, 49: the early transient densely, the converged tail sparsely.
    Every iteration's scalars (the error norms) are recorded either way."""
    require(keep in KEEP, f'record must be "selected" or "all", got {keep!r}')
    require(isinstance(iterations, (int, np.integer)) and iterations >= 1,
            f"iterations must be an integer >= 1, got {iterations!r}")
    last = int(iterations) - 1
    if keep == "all" or last <= 3:
        return list(range(last + 1))
    between = np.rint(np.geomspace(2, last - 1, count)).astype(int) if last - 1 >= 2 else []
    return sorted({0, 1, last, *(int(k) for k in between)})


def record_choice(config: Mapping[str, Any], keep: str | None = None) -> str:
    """What a recording keeps: `keep` when given, else the experiment file's ``[outputs] record`` key of the
    resolved configuration `config` (``config["outputs"]["record"]``), else "selected". The runner passes the
    resolved configuration to every recording, so an experiment's ``record = "all"`` reaches it without a
    keyword of its own."""
    if keep is None:
        outputs = config.get("outputs") if isinstance(config, Mapping) else None
        keep = outputs.get("record", "selected") if isinstance(outputs, Mapping) else "selected"
    require(keep in KEEP, f'record must be "selected" or "all", got {keep!r} (the [outputs] record key)')
    return keep


def part(name: str) -> str:
    """`name` as one entity-path part (``/``, spaces and other reserved characters escaped)."""
    return rr.escape_entity_path_part(str(name))


def _shade(color: tuple[int, int, int], k: int, last: int) -> list[int]:
    """`color` for the last iteration, blended towards white for earlier ones (k = 0 lightest, 60 % white)."""
    fade = 0.6 * (1 - k / last) if last > 0 else 0.0
    return [round(c + (255 - c) * fade) for c in color]


def _json(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def log_config(rec: rr.RecordingStream, config: Mapping[str, Any]) -> None:
    try:
        text = json.dumps(config, indent=2, default=_json)
    except TypeError as exc:
        raise ConfigError(f"config cannot be written as JSON: {exc}; pass plain numbers, strings, lists, dicts") from None
    rec.log("config", rr.TextDocument(f"# Configuration\n\n```json\n{text}\n```\n", media_type=rr.MediaType.MARKDOWN),
            static=True)


def log_error_norms(rec: rr.RecordingStream, results: Mapping[str, LearningResult]) -> None:
    """||r - x_k||_2 per approach as a static bar chart over k (bars side by side, 0.8 of an iteration wide)."""
    n = len(results)
    width = 0.8 / n
    for i, (name, res) in enumerate(results.items()):
        norms = np.asarray(res.error_norms, dtype=float)
        k = np.arange(norms.size) + (i - (n - 1) / 2) * width
        rec.log(f"error_norms/{part(name)}", rr.BarChart(norms, abscissa=k, widths=np.full(norms.size, width),
                                                           color=PALETTE[i % len(PALETTE)]), static=True)


def log_trajectories(rec: rr.RecordingStream, name: str, res: LearningResult,
                     iterations: Iterable[int] | None = None) -> None:
    """Every signal of the given iterations (default: all, in order) of one approach, on the `time` timeline."""
    last = res.iterations_done - 1
    for k in range(res.iterations_done) if iterations is None else iterations:
        ep = res.episodes[k]
        # whole nanoseconds, rounded (Rerun truncates float seconds: 211 * 0.01 s would become 2.109999999 s)
        t_ns = np.rint(np.asarray(ep.t) * 1e9).astype("timedelta64[ns]")
        indexes = [rr.TimeColumn(TIMELINE, duration=t_ns)]
        for signal in SIGNALS:
            entity = f"trajectories/{part(name)}/{signal}/k{k}"
            rec.log(entity, rr.SeriesLines(names=f"{signal} k={k}", colors=_shade(SIGNAL_COLORS[signal], k, last)),
                    static=True)
            rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=getattr(ep, signal)))


def shown(results: Mapping[str, LearningResult]) -> tuple[str, int]:
    """The approach and iteration the default blueprint shows: "III-1" if present, else the last approach,
    at its last iteration."""
    name = "III-1" if "III-1" in results else list(results)[-1]
    return name, results[name].iterations_done - 1


def log_friction(rec: rr.RecordingStream, results: Mapping[str, LearningResult],
                 true_friction: Callable[[np.ndarray], np.ndarray], v_max: float) -> None:
    """Friction torque [N m] over velocity [rad/s] as static bar charts, one per curve, on a 0.05 rad/s grid
    over [-v_max, v_max] (the curves' bars side by side within 0.4 of a grid step of their velocity).

    A bar chart needs no timeline, so the view shows on open whatever timeline is active. Chosen over a
    time-series view on a velocity "timeline" (empty unless the user selects that timeline) and over
    `LineStrips2D` in a 2-D view (Rerun's 2-D views draw y downwards, rerun#1387, at equal aspect: tau
    ~0.2 N m over v ~2 rad/s would be a flat, upside-down line without axes).
    """
    step = 0.05
    v = np.linspace(-v_max, v_max, 2 * round(v_max / step) + 1)
    curves = [("friction/true", "true friction", true_friction, TRUE_COLOR)]
    for i, (name, res) in enumerate(results.items()):
        if res.friction_model is not None:
            curves.append((f"friction/learned/{part(name)}", str(name), res.friction_model.torque,
                           PALETTE[i % len(PALETTE)]))
    width = 0.8 * step / len(curves)  # 0.8: a gap between the groups of bars
    for j, (entity, label, curve, color) in enumerate(curves):
        tau = np.asarray(curve(v), dtype=float)
        require(tau.shape == v.shape, f"friction curve {label!r} returned shape {tau.shape} for {v.shape} velocities")
        rec.log(entity, rr.BarChart(tau, abscissa=v + (j - (len(curves) - 1) / 2) * width,
                                    widths=np.full(v.size, width), color=color), static=True)


def log_friction_trial(rec: rr.RecordingStream, results: Mapping[str, LearningResult],
                       true_friction: Callable[[np.ndarray], np.ndarray],
                       friction_in_trial: Callable[[str, int], Callable[[np.ndarray], np.ndarray]] | None = None
                       ) -> list[str]:
    """The friction of the last trial as lines on the `time` timeline (shown on open, unlike a curve over
    velocity, which Rerun can draw only as bars: its plots have no x axis but the active timeline).

    Without drift: ``friction_trial/plant``, the plant's friction law at the shown approach's true velocity,
    tau_F(x'(t)) [N m], and ``friction_trial/{approach}``, the friction feed-forward u_fric(t) [N m] each
    approach with a learned model applied in its last trial. With a drifting plant (`friction_in_trial(name, k)`:
    approach `name`'s plant law in its trial k; each approach drives its own plant), the plant line of each
    such approach is its own plant's law in that last trial, ``friction_trial/plant/{approach}``, beside its
    u_fric (the plant of trial 0 would make a correctly tracked estimate look wrong). Returns the entities."""
    entities = []

    def line(entity: str, label: str, color, t: np.ndarray, values: np.ndarray) -> None:
        rec.log(entity, rr.SeriesLines(names=label, colors=color), static=True)
        rec.send_columns(entity, indexes=_time_index(t), columns=rr.Scalars.columns(scalars=values))
        entities.append(entity)

    if friction_in_trial is None:
        name, k = shown(results)
        ep = results[name].episodes[k]
        line("friction_trial/plant", f"plant tau_F(x') ({name}, trial {k})", TRUE_COLOR, ep.t,
             np.asarray(true_friction(np.asarray(ep.velocity, dtype=float)), dtype=float))
    for i, (other, res) in enumerate(results.items()):
        if res.friction_model is None:
            continue
        k = res.iterations_done - 1
        last = res.episodes[k]
        color = PALETTE[i % len(PALETTE)]
        if friction_in_trial is not None:
            law = friction_in_trial(str(other), k)
            line(f"friction_trial/plant/{part(other)}", f"{other}: its plant, trial {k}",
                 _shade(color, 0, 1), last.t, np.asarray(law(np.asarray(last.velocity, dtype=float)), dtype=float))
        line(f"friction_trial/{part(other)}", f"{other} u_fric", color, last.t, np.asarray(last.u_fric))
    return entities


DRIFT_QUANTITIES = (("fc", "plant f_c [N m]"), ("temperature_start", "temperature at the trial's start [deg C]"))


def log_drift(rec: rr.RecordingStream, drift: Mapping[str, Iterable[Mapping[str, Any]]]) -> list[str]:
    """The drifting plant's f_c [N m] and temperature [deg C] per trial (drift.csv's `fc` and
    `temperature_start`), as static bar charts ``drift/{quantity}/{approach}`` over the trial k (bars of the
    approaches side by side within 0.4 of k, as `log_error_norms`); a schedule's temperature (NaN) is not
    logged. Returns the quantities logged."""
    logged = []
    names = list(drift)
    width = 0.8 / max(1, len(names))
    for quantity, _ in DRIFT_QUANTITIES:
        for i, name in enumerate(names):
            records = list(drift[name])
            values = np.array([float(r[quantity]) for r in records])
            if values.size == 0 or not np.all(np.isfinite(values)):
                continue
            k = np.array([float(r["trial"]) for r in records]) + (i - (len(names) - 1) / 2) * width
            rec.log(f"drift/{quantity}/{part(name)}", rr.BarChart(values, abscissa=k, widths=np.full(k.size, width),
                                                                  color=PALETTE[i % len(PALETTE)]), static=True)
            if quantity not in logged:
                logged.append(quantity)
    return logged


def blueprint(results: Mapping[str, LearningResult], drift: Iterable[str] = ()) -> rrb.Blueprint:
    """Error norms (with the drifting plant's f_c and temperature per trial in tabs behind, for the quantities
    in `drift`) beside one approach's trajectories (`shown`); below, the friction of the last trial as lines
    (`log_friction_trial`; the curves over velocity, bars, in a tab behind) and that iteration's torques with
    the configuration in a tab behind them.

    Every view shows its data on open: the trajectory views plot against `time`, the one timeline in the
    file and the active one; the error norms and friction curves are bar charts, which need no timeline (a
    time-series view plots only against the active timeline, which is global in the viewer). Side panels
    start collapsed so the plots get the window.
    """
    name, k = shown(results)
    base = f"trajectories/{part(name)}"

    def trajectory_view(title: str, entities: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=title, contents=entities)

    norms = rrb.BarChartView(origin="error_norms", name="Error norm ||r - x_k||_2 [rad] per iteration")
    labels = dict(DRIFT_QUANTITIES)
    drift_views = [rrb.BarChartView(origin=f"drift/{q}", name=f"Drift: {labels[q]} per trial") for q in drift]
    learned = [n for n, r in results.items() if r.friction_model is not None]
    plant = "each learner's own plant" if drift else "plant"
    trial_title = (f"Friction [N m], last trial: {plant} tau_F(x') and u_fric of {', '.join(learned)}" if learned
                   else "Friction [N m], last trial: plant tau_F(x')")
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.Tabs(norms, *drift_views) if drift_views else norms,
                rrb.Vertical(
                    trajectory_view(f"{name}, iteration {k}: r, x, y [rad]", [f"{base}/{s}/k{k}" for s in "rxy"]),
                    trajectory_view(f"{name}: e = r - y [rad], iterations 0 and {k}",
                                    [f"{base}/e/k0", f"{base}/e/k{k}"]),
                ),
            ),
            rrb.Horizontal(
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="friction_trial", name=trial_title),
                    rrb.BarChartView(origin="friction", name="Friction torque [N m] vs velocity [rad/s] (bars)"),
                ),
                rrb.Tabs(
                    trajectory_view(f"{name}, iteration {k}: u, u_fric [N m]",
                                    [f"{base}/u/k{k}", f"{base}/u_fric/k{k}"]),
                    rrb.TextDocumentView(origin="config", name="Configuration"),
                ),
            ),
            row_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="time", state="collapsed", play_state="paused"), rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def write_recording(path: str | os.PathLike, results: Mapping[str, LearningResult], *,
                    true_friction: Callable[[np.ndarray], np.ndarray], config: Mapping[str, Any],
                    application_id: str = "mjilc", recording_id: str | None = None, v_max: float = 2.0,
                    keep: str | None = None,
                    drift: tuple[Mapping[str, Iterable[Mapping[str, Any]]], Callable] | None = None) -> Path:
    """Write `results` (approach name -> `LearningResult`) to the `.rrd` file `path`, atomically.

    keep: "selected" records the trajectories of `chosen_iterations` of each approach (a file that opens fast:
    docs/recordings.md), "all" those of every iteration; the error norms of every iteration are kept either way.
    None (the default) reads the experiment file's ``[outputs] record`` from `config` (`record_choice`).
    drift: for a run with [plant.drift], (records, friction_at) as `mjilc.io.plots.experiment_figures` takes it:
    approach name -> the drifting plant's per-trial records (drift.csv's rows: trial, fc, fv,
    temperature_start, ...), drawn per trial (`log_drift`), and friction_at(fc, fv), the plant's law at those
    levels (v [rad/s] -> [N m]), with which the last trial's friction is drawn (`log_friction_trial`); None
    without drift.

    true_friction maps velocities [rad/s] to the plant's friction torque [N m]; learned curves are drawn for
    approaches with a `friction_model`, on [-v_max, v_max] rad/s. config: the resolved run configuration
    (JSON-serialisable). recording_id: None gives a fresh random id (Rerun's own default is one id per
    process, so two files written by one process would merge in the viewer). The data goes to a temporary
    file beside `path`, which replaces `path` only when everything is written; on failure `path` is untouched.
    """
    require(len(results) > 0, "write_recording needs at least one LearningResult, got an empty mapping")
    require(np.isfinite(v_max) and v_max > 0, f"v_max must be finite and > 0, got {v_max!r} rad/s")
    for name, res in results.items():
        require(res.iterations_done > 0, f"approach {name!r} has no iterations to record")
    keep = record_choice(config, keep)
    records: dict[str, list] = {}
    in_trial = None
    if drift is not None and drift[0]:
        require(len(drift) == 2 and callable(drift[1]), "drift must be (records, friction_at(fc, fv))")
        records = {str(name): list(rows) for name, rows in drift[0].items()}
        friction_at = drift[1]

        def in_trial(name: str, k: int) -> Callable[[np.ndarray], np.ndarray]:
            rows = records.get(name) or []
            row = next((r for r in rows if int(r["trial"]) == k), None)
            require(row is not None, f"drift: no record of approach {name!r}'s trial {k}")
            return friction_at(float(row["fc"]), float(row["fv"]))

    drifted = [q for q, _ in DRIFT_QUANTITIES
               if any(rows and all(np.isfinite(float(r[q])) for r in rows) for rows in records.values())]

    def content(rec: rr.RecordingStream) -> None:
        log_config(rec, config)
        # what the default views show goes first: the viewer draws while it is still reading a large file
        log_error_norms(rec, results)
        log_friction_trial(rec, results, true_friction, in_trial)
        if records:
            log_drift(rec, records)
        log_friction(rec, results, true_friction, v_max)
        name, k = shown(results)
        log_trajectories(rec, name, results[name], iterations=dict.fromkeys([k, 0]))
        log_trajectories(rec, name, results[name],
                         iterations=[i for i in chosen_iterations(results[name].iterations_done, keep) if 0 < i < k])
        for other, res in results.items():
            if other != name:
                log_trajectories(rec, other, res, iterations=chosen_iterations(res.iterations_done, keep))

    return write_rrd(path, application_id, recording_id, blueprint(results, drifted), content)


def write_rrd(path: str | os.PathLike, application_id: str, recording_id: str | None, default_blueprint,
               content: Callable[[rr.RecordingStream], None]) -> Path:
    """The one writer of `.rrd` files: a fresh recording stream (no log time or tick timelines) saved to a
    temporary file beside `path` with `default_blueprint`, filled by `content(rec)`, flushed, checked complete
    (`_check_complete`) and renamed into place (`atomic_write`); on failure `path` is untouched."""

    def write(tmp: str) -> None:
        rec = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()),
                                 send_properties=False)
        try:
            rec.set_log_time_enabled(False)
            rec.set_log_tick_enabled(False)
            rec.save(tmp, default_blueprint=default_blueprint)
            content(rec)
            rec.flush()
        finally:
            rec.disconnect()
        _check_complete(tmp, path)

    atomic_write(path, write)
    return Path(path)


RRD_FOOTER = b"RRF2FOOT"  # the last bytes of a complete .rrd file (rerun-sdk 0.41's file format)


def _check_complete(tmp: str, path: str | os.PathLike) -> None:
    """Rerun's file sink writes in a background thread and reports a failed write (a full disk) only in its log:
    a recording is complete only if it ends with the format's footer. An incomplete one raises OSError naming
    `path`, so atomic_write removes the temporary and the run says what is missing."""
    with open(tmp, "rb") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - 64))
        tail = f.read()
    if RRD_FOOTER not in tail:
        raise OSError(errno.EIO, "the recording was not completely written (Rerun's file sink failed; disk full?)",
                      str(path))


def _geom_primitive(model: Any, g: int):
    """The Rerun primitive of MuJoCo geom `g` in its own frame (None for types without one here)."""
    import mujoco

    size, rgba = model.geom_size[g], np.asarray(model.geom_rgba[g])
    color = [int(round(255 * c)) for c in rgba]
    kind = model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:  # radius, half-length along z; Rerun's runs from the origin up
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=[color])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[[0, 0, 0]], colors=[color],
                              fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
    return None


def geom_poses(model: Any, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World poses of every geom along joint angles q (N, n): positions (N, ngeom, 3) [m], quaternions
    (N, ngeom, 4) in Rerun's x, y, z, w order, and the tool site's positions (N, 3) (forward kinematics only)."""
    import mujoco

    d = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    N = q.shape[0]
    pos = np.empty((N, model.ngeom, 3))
    quat = np.empty((N, model.ngeom, 4))
    tool = np.empty((N, 3))
    wxyz = np.empty(4)
    for n in range(N):
        d.qpos[:] = q[n]
        mujoco.mj_kinematics(model, d)
        pos[n] = d.geom_xpos
        for g in range(model.ngeom):
            mujoco.mju_mat2Quat(wxyz, d.geom_xmat[g])
            quat[n, g] = (wxyz[1], wxyz[2], wxyz[3], wxyz[0])
        tool[n] = d.site_xpos[site] if site >= 0 else np.nan
    return pos, quat, tool


def _time_index(t: np.ndarray) -> list:
    return [rr.TimeColumn("time", duration=np.rint(np.asarray(t) * 1e9).astype("timedelta64[ns]"))]


def _log_geoms(rec: rr.RecordingStream, model: Any, prefix: str, index: list, pos: np.ndarray,
               quat: np.ndarray) -> None:
    """Every geom with a Rerun primitive as ``{prefix}/g{i}``: the primitive static, its pose (from `geom_poses`)
    on the time `index`."""
    for g in range(model.ngeom):
        prim = _geom_primitive(model, g)
        if prim is None:
            continue
        entity = f"{prefix}/g{g}"
        rec.log(entity, prim, static=True)
        rec.send_columns(entity, indexes=index,
                         columns=rr.Transform3D.columns(translation=pos[:, g], quaternion=quat[:, g]))


def log_robot(rec: rr.RecordingStream, model: Any, results: Mapping[str, LearningResult],
            tool_path: Callable[[np.ndarray], np.ndarray],
            tool_error: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> str:
    """The 3D arm of the first approach's last trial, the tool paths and the per-joint errors (module
    docstring); `tool_path(q)` maps joint angles (N, n) to tool positions (N, 3), `tool_error(r, x)` gives
    ||p_ref - p|| (N,) [m] (logged as ``tool_path_error/{approach}``). Returns the approach shown."""
    name, res = next(iter(results.items()))
    ep = res.episodes[-1]
    x = ep.as_2d("x")
    index = _time_index(ep.t)
    pos, quat, tool = geom_poses(model, x)
    _log_geoms(rec, model, "arm/geoms", index, pos, quat)
    rec.log("arm/tool", rr.Points3D([tool[0]], radii=0.015, colors=[(255, 102, 0)]), static=True)
    rec.send_columns("arm/tool", indexes=index, columns=rr.Points3D.columns(positions=tool))
    rec.log("arm/tool_path/reference", rr.LineStrips3D([tool_path(ep.as_2d("r"))], radii=0.005,
                                                       colors=[TRUE_COLOR]), static=True)
    for i, (other, r) in enumerate(results.items()):
        last = r.episodes[-1]
        color = PALETTE[i % len(PALETTE)]
        rec.log(f"arm/tool_path/{part(other)}", rr.LineStrips3D([tool_path(last.as_2d("x"))], radii=0.0015,
                                                                colors=[color]), static=True)
        if tool_error is not None:
            entity = f"tool_path_error/{part(other)}"
            rec.log(entity, rr.SeriesLines(names=f"{other} ||p_ref - p|| [m]", colors=color), static=True)
            rec.send_columns(entity, indexes=_time_index(last.t),
                             columns=rr.Scalars.columns(scalars=tool_error(last.as_2d("r"), last.as_2d("x"))))
        err = last.as_2d("r") - last.as_2d("x")
        for j in range(err.shape[1]):
            entity = f"joint_errors/{part(other)}/e{j + 1}"
            rec.log(entity, rr.SeriesLines(names=f"e{j + 1}", colors=PALETTE[j % len(PALETTE)]), static=True)
            rec.send_columns(entity, indexes=_time_index(last.t), columns=rr.Scalars.columns(scalars=err[:, j]))
    return name


def selected_iterations(res: LearningResult) -> list[int]:
    """The trials an arm recording shows in 3D besides the last: 0, 1 and 5 where they exist."""
    last = res.iterations_done - 1
    return [k for k in (0, 1, 5) if k < last]


def log_arm_iterations(rec: rr.RecordingStream, model: Any, results: Mapping[str, LearningResult],
                       keep: str = "selected") -> None:
    """The first approach's arm in 3D for `selected_iterations` (``arm_iterations/k{k}/geoms/g{i}``, moved on
    ``time``), and the per-joint error r_j - x_j [rad] of every approach in its `chosen_iterations`
    (``iteration_errors/{approach}/e{j}/k{k}`` on ``time``; not for runs of one trial, which ``joint_errors``
    shows)."""
    name, res = next(iter(results.items()))
    for k in selected_iterations(res):
        ep = res.episodes[k]
        index = _time_index(ep.t)
        pos, quat, _ = geom_poses(model, ep.as_2d("x"))
        _log_geoms(rec, model, f"arm_iterations/k{k}/geoms", index, pos, quat)
    if all(r.iterations_done == 1 for r in results.values()):
        return  # one trial: joint_errors already shows it
    for other, r in results.items():
        for k in chosen_iterations(r.iterations_done, keep):
            ep = r.episodes[k]
            err = ep.as_2d("r") - ep.as_2d("x")
            index = _time_index(ep.t)
            for j in range(err.shape[1]):
                entity = f"iteration_errors/{part(other)}/e{j + 1}/k{k}"
                rec.log(entity, rr.SeriesLines(names=f"{other} e{j + 1} k={k}",
                                               colors=_shade(PALETTE[j % len(PALETTE)], k, r.iterations_done - 1)),
                        static=True)
                rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=err[:, j]))


def robot_blueprint(results: Mapping[str, LearningResult], shown: str, robot: str = "arm",
                  keep: str = "selected") -> rrb.Blueprint:
    """The 3D arm and tool paths (large), beside the per-joint errors of the last trial (a tab per approach, one
    series per joint) and, in tabs below, the tool path error, the error norms per iteration (a bar chart), the
    per-joint error of the chosen iterations of `shown` (a tab per joint, one series per iteration) and the
    configuration. No view draws more than about `MAX_SERIES` series (one per joint, approach or chosen
    iteration). Every view shows its data on open: the time series and the arm's motion are on `time`, the one
    timeline and the active one; the time panel stays open to scrub the arm through the trial, the side panels
    start collapsed."""
    k = results[shown].iterations_done - 1
    arms = [rrb.Spatial3DView(origin="arm", name=f"{robot}: {shown}, trial {k}; tool path: reference (grey), actual")]
    arms += [rrb.Spatial3DView(origin=f"arm_iterations/k{i}", name=f"{robot}: {shown}, trial {i}")
             for i in selected_iterations(results[shown])]
    n = results[shown].episodes[-1].as_2d("x").shape[1]
    every = []
    if any(r.iterations_done > 1 for r in results.values()):
        ks = chosen_iterations(results[shown].iterations_done, keep)
        label = "iterations " + ", ".join(map(str, ks)) if len(ks) <= MAX_SERIES else f"{len(ks)} iterations"
        every = [rrb.TimeSeriesView(origin=f"iteration_errors/{part(shown)}/e{j + 1}",
                                    name=f"{shown}: joint {j + 1} error r - x [rad], {label}") for j in range(n)]
    joints = [rrb.TimeSeriesView(origin=f"joint_errors/{part(name)}",
                                 name=f"{name}: per-joint error r - x [rad], last trial (timeline: time)")
              for name in results]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Tabs(*arms) if len(arms) > 1 else arms[0],
            rrb.Vertical(
                rrb.Tabs(*joints) if len(joints) > 1 else joints[0],
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="tool_path_error",
                                       name="Tool path error ||p_ref - p|| [m], last trial (timeline: time)"),
                    rrb.BarChartView(origin="error_norms", name="Error norm ||r - x_k||_2 [rad] per iteration"),
                    *every,
                    rrb.TextDocumentView(origin="config", name="Configuration"),
                ),
                row_shares=[3, 2],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="time", play_state="paused"), rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def write_arm_recording(path: str | os.PathLike, results: Mapping[str, LearningResult], params: Any, *,
                        config: Mapping[str, Any], plant: Any, application_id: str = "mjilc",
                        recording_id: str | None = None, keep: str | None = None) -> Path:
    """An arm run as an `.rrd` file (module docstring), atomically: `params` the arm's `ArmParams` (tool path by
    forward kinematics), `plant` a `MujocoArm` whose `.model` supplies the geoms; keep as in `write_recording`
    (None: the configuration's ``[outputs] record``)."""
    from ..control.design import tool_path, tool_path_error

    require(len(results) > 0, "write_arm_recording needs at least one LearningResult, got an empty mapping")
    for name, res in results.items():
        require(res.iterations_done > 0, f"approach {name!r} has no iterations to record")
    model = getattr(plant, "model", None)
    require(model is not None and hasattr(model, "ngeom"), "plant must be a MujocoArm (its .model has the geoms)")
    keep = record_choice(config, keep)

    def content(rec: rr.RecordingStream) -> None:
        log_config(rec, config)
        log_error_norms(rec, results)
        log_robot(rec, model, results, lambda q: tool_path(params, q)[0],
                lambda r, x: tool_path_error(params, r, x).position)
        log_arm_iterations(rec, model, results, keep)

    blueprint_ = robot_blueprint(results, next(iter(results)), getattr(params, "name", "arm"), keep)
    return write_rrd(path, application_id, recording_id, blueprint_, content)


def write_experiment_recording(path: str | os.PathLike, results: Mapping[str, LearningResult], *,
                               config: Mapping[str, Any], recording_id: str | None = None,
                               true_friction: Callable[[np.ndarray], np.ndarray] | None = None,
                               arm: Any = None, plant: Any = None, keep: str | None = None,
                               drift: tuple[Mapping[str, Iterable[Mapping[str, Any]]], Callable] | None = None) -> Path:
    """The recording of a run, its layout chosen by the number of joints: `write_recording` for one joint
    (`true_friction` its tau_F(v) [N m]), `write_arm_recording` for several (`arm` the `ArmParams`, `plant` the
    `MujocoArm` whose model has the geoms). keep: "selected" or "all" (`chosen_iterations`); None (the default)
    reads the experiment file's ``[outputs] record`` from `config` (`record_choice`)."""
    require(len(results) > 0, "write_experiment_recording needs at least one LearningResult, got an empty mapping")
    first = next(iter(results.values()))
    require(first.iterations_done > 0, "the first approach has no iterations to record")
    if first.episodes[0].as_2d("x").shape[1] > 1:
        require(arm is not None and plant is not None, "a recording of several joints needs arm= (ArmParams) and "
                "plant= (a MujocoArm)")
        return write_arm_recording(path, results, arm, config=config, plant=plant, recording_id=recording_id,
                                   keep=keep)
    require(true_friction is not None, "a recording of one joint needs true_friction= (tau_F(v) [N m])")
    return write_recording(path, results, true_friction=true_friction, config=config, recording_id=recording_id,
                           keep=keep, drift=drift)


__all__ = ["DRIFT_QUANTITIES", "KEEP", "MAX_SERIES", "PALETTE", "RRD_FOOTER", "SIGNALS", "SIGNAL_COLORS", "TIMELINE", "TRUE_COLOR", "robot_blueprint",
           "blueprint", "chosen_iterations", "geom_poses", "log_robot", "log_arm_iterations", "log_config", "log_error_norms",
           "log_drift", "log_friction", "log_friction_trial", "log_trajectories", "part", "record_choice", "selected_iterations", "shown", "write_arm_recording",
           "write_experiment_recording", "write_recording", "write_rrd"]
