"""Reading `.rrd` recordings back, for the tests: entity paths, scalar series, bar charts and the default
blueprint of a file that `mjilc.io.record` wrote (formerly `mjilc.record.read_*`; they read files, they write
nothing, and the library itself never needs them)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from rerun.chunk import RrdReader

from mjilc.errors import require

__all__ = ["read_bar_charts", "read_blueprint", "read_entity_paths", "read_scalars", "view_entities"]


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


def read_bar_charts(path: str | os.PathLike) -> dict[str, dict[str, np.ndarray]]:
    """The bar charts of an `.rrd` file: entity path (no leading "/") -> {"values": heights, "abscissa": bar
    centres}."""
    out = {}
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        if "BarChart:values" not in batch.schema.names:
            continue
        values, abscissa = (batch.column(f"BarChart:{name}")[0].as_py() for name in ("values", "abscissa"))
        out[chunk.entity_path.lstrip("/")] = {"values": _tensor(values), "abscissa": _tensor(abscissa)}
    return out


def _tensor(cell: list[dict[str, Any]]) -> np.ndarray:
    """A one-dimensional Rerun tensor cell ([{"shape": [n], "buffer": values, ...}]) as a float array."""
    (tensor,) = cell
    values = np.asarray(tensor["buffer"], dtype=float)
    require(list(values.shape) == list(tensor["shape"]), f"expected a 1-D tensor, got shape {tensor['shape']}")
    return values


def read_blueprint(path: str | os.PathLike) -> dict[str, Any]:
    """The default blueprint stored in an `.rrd` file: {"timeline": the active timeline, "views": [{"kind":
    "TimeSeries" | "BarChart" | "TextDocument" | ..., "name", "origin", "contents": entity queries}], views sorted by name}."""
    views: dict[str, dict[str, Any]] = {}
    timeline = None
    reader = RrdReader(path)
    require(len(reader.blueprints()) == 1, f"{path} holds {len(reader.blueprints())} blueprints, expected 1")
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        row = {name: chunk.to_record_batch().column(name)[0].as_py() for name in chunk.to_record_batch().schema.names
               if ":" in name and name.split(":")[0] in ("ViewBlueprint", "ViewContents", "TimePanelBlueprint")}
        entity = chunk.entity_path.lstrip("/")
        if "TimePanelBlueprint:timeline" in row:
            timeline = row["TimePanelBlueprint:timeline"][0]
        if entity.startswith("view/"):
            view = views.setdefault(entity.split("/")[1], {})
            if "ViewBlueprint:class_identifier" in row:
                view.update(kind=row["ViewBlueprint:class_identifier"][0],
                            name=row["ViewBlueprint:display_name"][0],
                            origin=row["ViewBlueprint:space_origin"][0].strip("/"))
            if "ViewContents:query" in row:
                view["contents"] = list(row["ViewContents:query"])
    return {"timeline": timeline, "views": sorted(views.values(), key=lambda view: view["name"])}


def view_entities(view: Mapping[str, Any], entities: Iterable[str]) -> set[str]:
    """The entities of `entities` that a view from `read_blueprint` includes (queries ``path``,
    ``path/**`` and ``$origin/...``; exclusions are not supported)."""
    chosen = set()
    for query in view["contents"]:
        require(not query.startswith("-"), f"exclusion queries are not supported, got {query!r}")
        query = query.replace("$origin", view["origin"]).strip("/")
        prefix = query.removesuffix("**").rstrip("/")
        for entity in entities:
            if entity == prefix or (query.endswith("**") and (not prefix or entity.startswith(prefix + "/"))):
                chosen.add(entity)
    return chosen
