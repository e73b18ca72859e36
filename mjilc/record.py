"""Rerun recordings (`.rrd`) of learning runs: the only module that imports rerun (rerun-sdk 0.41).

Entity paths (approach names escaped with `rr.escape_entity_path_part`):

- ``trajectories/{approach}/{signal}/k{k}``: signal in `SIGNALS` of iteration k against the trial time, on the
  ``time`` timeline (duration, t [s]) and the ``iteration`` timeline (sequence k). The iteration is a path
  part, not only an index: a time-series view plots against the one active timeline, so all iterations in one
  entity would share the same t values and draw as a single zig-zag; one entity per iteration overlays cleanly.
- ``error_norms/{approach}``: ||r - x_k||_2 [rad] on the ``iteration`` timeline.
- ``friction/true`` and ``friction/learned/{approach}`` (approaches with a learned model; "learned/" keeps an
  approach called "true" apart): friction torque [N m] on the ``velocity_mrad_s`` sequence timeline (the
  velocity in mrad/s; see `log_friction` for why not 2-D line strips).
- ``config``: the resolved configuration as a Markdown document with a JSON block (static).

Files carry no wall-clock time: log_time and log_tick are off and the recording properties (which hold a
start time) are not sent. Files of the same data still differ byte-wise (chunk and row ids); compare them
with `read_scalars`.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from .errors import ConfigError, require
from .outputs import atomic_write

if TYPE_CHECKING:
    from .driver import LearningResult

SIGNALS = ("r", "x", "y", "e", "u", "u_fric", "u_ilc")
# matplotlib's tab10, so an approach has the same colour in the recording as in the PNG figures
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
SIGNAL_COLORS = dict(zip(SIGNALS, PALETTE))
TRUE_COLOR = (220, 220, 220)  # light grey: readable on the viewer's dark background
MARKERS = ("circle", "diamond", "square", "up", "down", "asterisk", "cross", "plus")
VELOCITY_TIMELINE = "velocity_mrad_s"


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
    for i, (name, res) in enumerate(results.items()):
        entity = f"error_norms/{part(name)}"
        color = PALETTE[i % len(PALETTE)]
        rec.log(entity, rr.SeriesLines(names=str(name), colors=color), static=True)
        rec.log(entity, rr.SeriesPoints(names=str(name), colors=color, markers=MARKERS[i % len(MARKERS)],
                                        marker_sizes=3.0), static=True)
        norms = np.asarray(res.error_norms, dtype=float)
        rec.send_columns(entity, indexes=[rr.TimeColumn("iteration", sequence=np.arange(norms.size))],
                         columns=rr.Scalars.columns(scalars=norms))


def log_trajectories(rec: rr.RecordingStream, name: str, res: LearningResult) -> None:
    last = res.iterations_done - 1
    for k, ep in enumerate(res.episodes):
        # whole nanoseconds, rounded (Rerun truncates float seconds: 211 * 0.01 s would become 2.109999999 s)
        t_ns = np.rint(np.asarray(ep.t) * 1e9).astype("timedelta64[ns]")
        indexes = [rr.TimeColumn("time", duration=t_ns), rr.TimeColumn("iteration", sequence=np.full(ep.N, k))]
        for signal in SIGNALS:
            entity = f"trajectories/{part(name)}/{signal}/k{k}"
            rec.log(entity, rr.SeriesLines(names=f"{signal} k={k}", colors=_shade(SIGNAL_COLORS[signal], k, last)),
                    static=True)
            rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=getattr(ep, signal)))


def log_friction(rec: rr.RecordingStream, results: Mapping[str, LearningResult],
                 true_friction: Callable[[np.ndarray], np.ndarray], v_max: float) -> None:
    """Friction torque [N m] over velocity as time series on the `velocity_mrad_s` sequence timeline.

    Chosen over `LineStrips2D` in a 2-D view: Rerun's 2-D views draw y downwards (rerun#1387) at equal
    aspect, so tau (~0.2 N m) over v (~2 rad/s) would be a flat, upside-down line; a time-series view gives
    proper axes and a legend. Select the `velocity_mrad_s` timeline to see it.
    """
    mrad = np.arange(-round(1000 * v_max), round(1000 * v_max) + 1, 10)  # 10 mrad/s steps, includes v = 0
    v = mrad / 1000.0
    index = [rr.TimeColumn(VELOCITY_TIMELINE, sequence=mrad)]
    curves = [("friction/true", "true friction", true_friction, TRUE_COLOR)]
    for i, (name, res) in enumerate(results.items()):
        if res.friction_model is not None:
            curves.append((f"friction/learned/{part(name)}", str(name), res.friction_model.torque,
                           PALETTE[i % len(PALETTE)]))
    for entity, label, curve, color in curves:
        tau = np.asarray(curve(v), dtype=float)
        require(tau.shape == v.shape, f"friction curve {label!r} returned shape {tau.shape} for {v.shape} velocities")
        rec.log(entity, rr.SeriesLines(names=label, colors=color, widths=2.0), static=True)
        rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=tau))


def blueprint(results: Mapping[str, LearningResult]) -> rrb.Blueprint:
    """Error norms beside one approach's trajectories ("III-1" if present, else the last approach, at its last
    iteration); below, tabs with the friction curves, that iteration's torques and the configuration.

    The active timeline is global in the viewer: the file opens on `iteration` (the error norms); the
    trajectory views need `time` and the friction view `velocity_mrad_s` (their titles say so). Trajectory
    views hide the `iteration` timeline, on which their samples would stack at x = k.
    """
    name = "III-1" if "III-1" in results else list(results)[-1]
    k = results[name].iterations_done - 1
    base = f"trajectories/{part(name)}"
    hide_iteration = rrb.VisibleTimeRange("iteration", start=rrb.TimeRangeBoundary.absolute(seq=-1),
                                          end=rrb.TimeRangeBoundary.absolute(seq=-1))

    def trajectory_view(title: str, entities: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=f"{title} (timeline: time)", contents=entities, time_ranges=[hide_iteration])

    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.TimeSeriesView(origin="error_norms", name="Error norm ||r - x_k||_2 [rad] (timeline: iteration)"),
                rrb.Vertical(
                    trajectory_view(f"{name}, iteration {k}: r, x, y [rad]", [f"{base}/{s}/k{k}" for s in "rxy"]),
                    trajectory_view(f"{name}: e = r - y [rad], iterations 0 and {k}",
                                    [f"{base}/e/k0", f"{base}/e/k{k}"]),
                ),
            ),
            rrb.Tabs(
                rrb.TimeSeriesView(origin="friction",
                                   name="Friction torque [N m] vs velocity [mrad/s] (timeline: velocity_mrad_s)"),
                trajectory_view(f"{name}, iteration {k}: u, u_fric [N m]", [f"{base}/u/k{k}", f"{base}/u_fric/k{k}"]),
                rrb.TextDocumentView(origin="config", name="Configuration"),
            ),
            row_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="iteration"),
    )


def write_recording(path: str | os.PathLike, results: Mapping[str, LearningResult], *,
                    true_friction: Callable[[np.ndarray], np.ndarray], config: Mapping[str, Any],
                    application_id: str = "mjilc", recording_id: str | None = None, v_max: float = 2.0) -> Path:
    """Write `results` (approach name -> `LearningResult`) to the `.rrd` file `path`, atomically.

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
    def write(tmp: str) -> None:
        rec = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()),
                                 send_properties=False)
        try:
            rec.set_log_time_enabled(False)
            rec.set_log_tick_enabled(False)
            rec.save(tmp, default_blueprint=blueprint(results))
            log_config(rec, config)
            log_error_norms(rec, results)
            for name, res in results.items():
                log_trajectories(rec, name, res)
            log_friction(rec, results, true_friction, v_max)
            rec.flush()
        finally:
            rec.disconnect()

    atomic_write(path, write)
    return Path(path)


def read_entity_paths(path: str | os.PathLike) -> set[str]:
    """Entity paths in the first recording of an `.rrd` file, without the leading "/"."""
    return {chunk.entity_path.lstrip("/") for chunk in RrdReader(path).stream().to_chunks()}


def read_scalars(path: str | os.PathLike) -> dict[str, dict[str, np.ndarray]]:
    """The scalar series of an `.rrd` file: entity path (no leading "/") -> {"scalars": values, timeline:
    index} with duration timelines in seconds, sequence timelines as int64, rows sorted by the indexes."""
    parts: dict[str, list[dict[str, np.ndarray]]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        if chunk.is_static or "Scalars:scalars" not in batch.schema.names:
            continue
        values = batch.column("Scalars:scalars").flatten().to_numpy()
        require(values.size == batch.num_rows, f"{chunk.entity_path}: expected one scalar per row")
        columns = {"scalars": values}
        for timeline in chunk.timeline_names:
            index = batch.column(timeline).to_numpy()
            columns[timeline] = index.astype("int64") / 1e9 if index.dtype.kind == "m" else index.astype("int64")
        parts.setdefault(chunk.entity_path.lstrip("/"), []).append(columns)
    out = {}
    for entity, pieces in parts.items():
        merged = {key: np.concatenate([p[key] for p in pieces]) for key in pieces[0]}
        order = np.lexsort([merged[key] for key in reversed(sorted(merged)) if key != "scalars"])
        out[entity] = {key: a[order] for key, a in merged.items()}
    return out
