"""Read Rerun recordings back with rerun's own reader (``rerun.chunk.RrdReader``).

Shared by the telemetry unit tests and the end-to-end tests of the demo. A
:class:`Recording` flattens every chunk of the file's recording store into rows
(one per ``log`` call), in logging order, with row and chunk ids dropped, so two
recordings can be compared by content.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
from rerun.chunk import RrdReader, StoreEntry


@dataclass(frozen=True)
class Row:
    """One logged row: where, when and what.

    ``times`` maps timeline -> value (sequences as ints, ``sim_time`` as int
    nanoseconds; empty when static); ``components`` maps e.g. ``TextLog:text`` to its
    Python value (lists turned into tuples).
    """

    entity: str
    static: bool
    times: tuple[tuple[str, Any], ...]
    components: tuple[tuple[str, Any], ...]
    archetypes: frozenset[str]

    def component(self, name: str) -> Any:
        for key, value in self.components:
            if key == name:
                return value
        raise KeyError(name)


@dataclass(frozen=True)
class Recording:
    application_id: str
    recording_id: str
    blueprints: int
    rows: tuple[Row, ...]

    def entities(self) -> set[str]:
        """Entity paths without the leading slash, e.g. ``world/blocks/b1``."""
        return {row.entity for row in self.rows}

    def rows_of(self, entity: str) -> list[Row]:
        return [row for row in self.rows if row.entity == entity]

    def archetypes(self, entity: str) -> set[str]:
        """Short archetype names at ``entity``, e.g. ``{"Boxes3D"}``."""
        return {a.rsplit(".", 1)[-1] for row in self.rows_of(entity) for a in row.archetypes}

    def components(self, entity: str) -> set[str]:
        return {key for row in self.rows_of(entity) for key, _ in row.components}

    def timelines(self) -> set[str]:
        return {name for row in self.rows for name, _ in row.times}

    def texts(self, entity: str) -> list[str]:
        """Every ``TextLog``/``TextDocument`` text logged at ``entity``, in order."""
        out: list[str] = []
        for row in self.rows_of(entity):
            for key, value in row.components:
                if key in ("TextLog:text", "TextDocument:text") and value:
                    out.extend(str(v) for v in value)
        return out

    def values(self, entity: str, component: str) -> list[Any]:
        """The value of ``component`` in each row of ``entity`` that has it."""
        return [dict(row.components)[component] for row in self.rows_of(entity)
                if component in dict(row.components)]

    def content(self) -> tuple[Row, ...]:
        """Everything logged, in logging order, without row or chunk ids: equal for equal runs."""
        return self.rows


def _plain(value: Any) -> Any:
    """Arrow Python values made hashable (lists -> tuples)."""
    if isinstance(value, list):
        return tuple(_plain(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _plain(v)) for k, v in value.items()))
    return value


def _rows_of_batch(batch: pa.RecordBatch, static: bool) -> list[tuple[bytes, Row]]:
    entity = batch.schema.metadata[b"rerun:entity_path"].decode().lstrip("/")
    row_ids: list[bytes] = []
    index_cols: list[tuple[str, list[Any]]] = []
    data_cols: list[tuple[str, str | None, list[Any]]] = []
    for field, column in zip(batch.schema, batch.columns):
        meta = {k.decode(): v.decode() for k, v in (field.metadata or {}).items()}
        kind = meta.get("rerun:kind")
        if kind == "control":
            row_ids = column.to_pylist()
        elif kind == "index":  # durations and timestamps as int64 nanoseconds
            if pa.types.is_temporal(column.type):
                column = column.cast(pa.int64())
            index_cols.append((meta.get("rerun:index_name", field.name), column.to_pylist()))
        else:
            data_cols.append((meta.get("rerun:component", field.name), meta.get("rerun:archetype"),
                              column.to_pylist()))
    out = []
    for i in range(batch.num_rows):
        comps = tuple(sorted((name, _plain(col[i])) for name, _, col in data_cols if col[i] is not None))
        present = {name for name, _ in comps}
        archetypes = frozenset(arch for name, arch, _ in data_cols if arch and name in present)
        times = tuple(sorted((name, col[i]) for name, col in index_cols if col[i] is not None))
        out.append((row_ids[i], Row(entity, static, times, comps, archetypes)))
    return out


def _read_store(reader: RrdReader, store: StoreEntry) -> Recording:
    keyed: list[tuple[bytes, Row]] = []
    for chunk in reader.stream(store=store):
        keyed.extend(_rows_of_batch(chunk.to_record_batch(), chunk.is_static))
    keyed.sort(key=lambda pair: pair[0])  # row ids grow in logging order
    return Recording(store.application_id, store.recording_id, len(reader.blueprints()),
                     tuple(row for _, row in keyed))


def read_recording(path: Path | str) -> Recording:
    """The first recording store of the ``.rrd`` file at ``path``, flattened to rows in logging order."""
    reader = RrdReader(path)
    stores = reader.recordings()
    if not stores:
        raise ValueError(f"{path}: no recording store")
    return _read_store(reader, stores[0])


def read_blueprint(path: Path | str) -> Recording:
    """The first blueprint store of the file (the viewer layout), read like a recording."""
    reader = RrdReader(path)
    stores = reader.blueprints()
    if not stores:
        raise ValueError(f"{path}: no blueprint store")
    return _read_store(reader, stores[0])


def view_origins(blueprint: Recording) -> dict[str, str]:
    """View name -> origin entity of every view in a blueprint, e.g. ``{"rules": "kb/rules"}``."""
    out: dict[str, str] = {}
    for row in blueprint.rows:
        comps = dict(row.components)
        if "ViewBlueprint:space_origin" in comps:
            name = comps.get("ViewBlueprint:display_name", (row.entity,))[0]
            out[str(name)] = str(comps["ViewBlueprint:space_origin"][0]).lstrip("/")
    return out


def has_failure(recording: Recording, action: str) -> bool:
    """True when a warning-level ``failures`` log names ``action`` (e.g. ``put(b3,b2)``) as failed."""
    for row in recording.rows_of("failures"):
        comps = dict(row.components)
        texts, levels = comps.get("TextLog:text", ()), comps.get("TextLog:level", ())
        if any(f"{action} failed" in t for t in texts) and "WARN" in levels:
            return True
    return False


def has_rule(recording: Recording, rule: str) -> bool:
    """True when some revision of ``kb/rules`` contains ``rule`` (whitespace-insensitive)."""
    want = "".join(rule.split())
    return any(want in "".join(text.split()) for text in recording.texts("kb/rules"))


@dataclass(frozen=True)
class View:
    """One view of a blueprint: its name, class (e.g. ``TimeSeries``), origin and contents query."""

    name: str
    kind: str
    origin: str
    contents: tuple[str, ...]

    def shows(self, entity: str) -> bool:
        """Whether the contents query takes in ``entity`` (``+``/``-`` rules, ``/**`` subtrees; an
        exclusion wins)."""
        def matches(rule: str) -> bool:
            path = rule.replace("$origin", self.origin).strip("/")
            if path.endswith("/**"):
                root = path[:-3].rstrip("/")
                return not root or entity == root or entity.startswith(root + "/")
            return entity == path
        rules = [rule.strip() for rule in self.contents]
        included = any(matches(r.lstrip("+ ").strip()) for r in rules if not r.startswith("-"))
        excluded = any(matches(r[1:].strip()) for r in rules if r.startswith("-"))
        return included and not excluded


# The archetypes each view class draws (a style-only row, e.g. a static SeriesPoints, draws nothing).
VIEW_ARCHETYPES: dict[str, set[str]] = {
    "3D": {"Boxes3D", "Mesh3D", "Cylinders3D", "Ellipsoids3D", "Transform3D"},
    "2D": {"Image", "EncodedImage"},
    "TextLog": {"TextLog"},
    "TextDocument": {"TextDocument"},
    "BarChart": {"BarChart"},
    "TimeSeries": {"Scalars"},
}


def views(blueprint: Recording) -> list[View]:
    """Every view of a blueprint, in logging order."""
    queries = {row.entity.rsplit("/", 1)[0]: tuple(str(q) for q in dict(row.components)["ViewContents:query"])
               for row in blueprint.rows if "ViewContents:query" in dict(row.components)}
    out = []
    for row in blueprint.rows:
        comps = dict(row.components)
        if "ViewBlueprint:space_origin" in comps:
            out.append(View(str(comps.get("ViewBlueprint:display_name", (row.entity,))[0]),
                            str(comps["ViewBlueprint:class_identifier"][0]),
                            str(comps["ViewBlueprint:space_origin"][0]).strip("/"),
                            queries.get(row.entity, ("$origin/**",))))
    return out


def time_panel(blueprint: Recording) -> dict[str, Any]:
    """The time panel's settings, e.g. ``{"timeline": "episode", "play_state": "Following",
    "state": "Collapsed"}`` (enums by name)."""
    from rerun.blueprint.components import PanelState, PlayState

    out: dict[str, Any] = {}
    for row in blueprint.rows_of("time_panel"):
        for key, value in row.components:
            field = key.split(":", 1)[1]
            item = value[0] if isinstance(value, tuple) and len(value) == 1 else value
            if field == "play_state":
                item = PlayState(item).name
            elif field == "state":
                item = PanelState(item).name
            out[field] = item
    return out


def empty_views(recording: Recording, blueprint: Recording) -> list[str]:
    """The views that would show nothing on the time panel's timeline with the time cursor at its end:
    no row of an entity the view shows, drawn by the view's class, is static or on that timeline."""
    timeline = time_panel(blueprint).get("timeline")
    empty = []
    for view in views(blueprint):
        drawn = VIEW_ARCHETYPES.get(view.kind, set())
        if not any(view.shows(row.entity) and {a.rsplit(".", 1)[-1] for a in row.archetypes} & drawn
                   and (row.static or timeline in dict(row.times))
                   for row in recording.rows):
            empty.append(view.name)
    return empty
