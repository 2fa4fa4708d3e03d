"""Rerun telemetry of a run: the one module of the benchmark that imports ``rerun``.

A :class:`Telemetry` observes a run and changes nothing. It writes the 3-D scene
(table, blocks with their true shapes, the gripper), the robot's plans, the legal
actions its KB allowed, every failure (a warning plus a highlighted block), the rules
after each revision, the relative-utility table, learning curves and feedback events.

Why it looks the way it does:

* One explicit ``rr.RecordingStream`` per instance, never the global or thread-local
  one, so parallel runs in one process never mix.
* Reproducible: the caller passes a fixed recording id (see :func:`tabletop.recording.recording_id_for`),
  the wall-clock ``log_time`` timeline and the start-time property are switched off,
  and the only timelines are ours: ``episode``, ``step`` (sequences) and
  ``sim_time`` (a duration, seconds of simulated physics).
* Small: geometry is logged once as static data; only ``Transform3D`` poses are logged
  per frame, subsampled to :data:`POSE_RATE_HZ` of simulated time; camera images are
  JPEG-compressed.
* Opens on what it is for: a saved recording gets its blueprint on close, when its content is
  known: on ``episode`` when it has learning episodes (the learning curves, feedback, rules and
  utility table are read against them), else on ``sim_time``; the time cursor follows the
  timeline's end, so every panel shows the run's final content; the 3-D eye looks at the
  blocks; panels with nothing to show are left out (see :meth:`Telemetry.blueprint`). A live viewer gets the whole layout at once,
  following ``sim_time``.
* Nothing is static by accident: a log before any ``set_time`` is placed at the start of every
  timeline, since Rerun makes an untimed row static and a static row hides every later row of
  its entity.
* ``mode="off"`` creates no stream at all: every method returns at once.
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
import warnings
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Self

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from tabletop.rerun_modes import RERUN_MODES
from tabletop.sim.geometry import BlockGeometry

MODES = RERUN_MODES  # tabletop.rerun_modes names the modes once
# How long closing waits for a viewer (spawn, connect) to take what is left of the recording.
VIEWER_FLUSH_TIMEOUT_S = 10.0
# The viewer that spawn mode starts (looked up on PATH, then beside this Python, where rerun-sdk
# installs it), and the port it listens on (rerun's default; a viewer already there is reused).
VIEWER_EXECUTABLE = "rerun"
VIEWER_PORT = 9876

POSE_RATE_HZ = 30.0
"""Pose frames kept per second of simulated time within one (episode, step)."""

POSE_BATCH = 256
"""Kept pose frames buffered before they are sent as columns (cheaper than one log per body)."""

JPEG_QUALITY = 85

TABLE_RGBA = (0.62, 0.47, 0.33, 1.0)
GRIPPER_RGBA = (0.35, 0.35, 0.38, 1.0)
GRIPPER_HALF_EXTENTS = (0.012, 0.035, 0.01)
HIGHLIGHT_RGB = (255, 0, 255)
HIGHLIGHT_MARGIN = 0.006  # metres added around the failing block's bounding box

# Entity paths (the tree a person sees in the viewer).
WORLD = "world"
TABLE_PATH = "world/table"
BLOCKS_PATH = "world/blocks"
GRIPPER_PATH = "world/gripper"
HIGHLIGHT_PATH = "world/highlight"
CAMERA_PATH = "world/camera"
PLAN_PATH = "kb/plan"
LEGAL_PATH = "kb/legal_actions"
RULES_PATH = "kb/rules"
FAILURES_PATH = "failures"
UTILITY_PATH = "learning/utility_table"
CURVES_PATH = "learning/curves"
FEEDBACK_SIGNAL_PATH = "feedback/signal"
FEEDBACK_EVENTS_PATH = "feedback/events"

_SOLID = rr.components.FillMode.Solid
_WIREFRAME = rr.components.FillMode.MajorWireframe

# Text logs without the entity-path column: the panel's title says where a line comes from, and
# its body gets the width.
_TEXT_LOG_COLUMNS = rrb.TextLogColumns(text_log_columns=[
    rrb.encodings.TextLogColumn("EntityPath", visible=False),
    rrb.encodings.TextLogColumn("LogLevel"),
    rrb.encodings.TextLogColumn("Body"),
])

# Time series plotted over the whole timeline, not a window around the time cursor.
_WHOLE_TIMELINE = rrb.TimeAxis(view_range=rr.encodings.TimeRange(
    start=rr.encodings.TimeRangeBoundary.infinite(), end=rr.encodings.TimeRangeBoundary.infinite()))
_RULES_FORMAT = rrb.archetypes.TextDocumentFormat(monospace=True, word_wrap=True)  # ASP reads as code

_Cursor = tuple[int | None, int | None, float | None]
_PoseRow = tuple[_Cursor, list[float], list[float]]  # time, translation, quaternion xyzw


# The panels of the layout, each with the entity paths whose data it shows: a saved recording's
# layout leaves out the panels that have nothing to show (no trainer: no feedback; ``execute``: no
# KB or learning panels).
PANEL_SOURCES: dict[str, tuple[str, ...]] = {
    "scene": (WORLD,),
    "camera": (CAMERA_PATH,),
    "failures": (FAILURES_PATH,),
    "plans and legal actions": (PLAN_PATH, LEGAL_PATH),
    "rules": (RULES_PATH,),
    "utility table": (UTILITY_PATH,),
    "utility bars": (UTILITY_PATH,),
    "learning curves": (CURVES_PATH,),
    "feedback": (FEEDBACK_SIGNAL_PATH,),
    "feedback log": (FEEDBACK_EVENTS_PATH,),
}
PANELS: tuple[str, ...] = tuple(PANEL_SOURCES)
EYE_OFFSET = (0.3, -0.6, 0.35)
"""Where a saved recording's 3-D eye stands from the blocks' centre (metres: right, front, above)."""


def _under(path: str, prefix: str) -> bool:
    return path == prefix or path.startswith(prefix + "/")


def default_blueprint(camera_path: str = CAMERA_PATH, *, timeline: str | None = "sim_time",
                      panels: Collection[str] | None = None,
                      look_at: Sequence[float] | None = None) -> rrb.Blueprint:
    """The viewer layout: 3-D scene and camera left, text panels middle, learning right.

    The time panel starts on ``timeline`` (``None``: the viewer's choice) and follows it, so the
    time cursor stands at its end: a saved recording opens on the end of the run, a live viewer
    follows the data as it arrives. ``panels`` names the panels to include (default all of
    :data:`PANELS`); a container left without panels is dropped. ``look_at`` (metres, e.g. the
    blocks' centre) puts the 3-D eye :data:`EYE_OFFSET` from that point, looking at it; ``None``
    leaves the eye to the viewer (the whole scene, table included).
    """
    wanted = set(PANELS if panels is None else panels)
    unknown = wanted - set(PANELS)
    if unknown:
        raise ValueError(f"unknown panels {sorted(unknown)}; the panels are {', '.join(PANELS)}")
    eye = None
    if look_at is not None:
        target = [float(v) for v in look_at]
        eye = rrb.EyeControls3D(position=[t + o for t, o in zip(target, EYE_OFFSET)], look_target=target,
                                eye_up=[0.0, 0.0, 1.0])
    views: dict[str, rrb.View] = {
        "scene": rrb.Spatial3DView(name="scene", origin=WORLD,
                                   contents=["+ $origin/**", f"- {camera_path}/**"], eye_controls=eye),
        "camera": rrb.Spatial2DView(name="camera", origin=camera_path),
        "failures": rrb.TextLogView(name="failures", origin=FAILURES_PATH, columns=_TEXT_LOG_COLUMNS),
        "plans and legal actions": rrb.TextLogView(name="plans and legal actions", origin="kb",
                                                   contents=[PLAN_PATH, LEGAL_PATH],
                                                   columns=_TEXT_LOG_COLUMNS),
        "rules": rrb.TextDocumentView(name="rules", origin=RULES_PATH, format_options=_RULES_FORMAT),
        "utility table": rrb.TextDocumentView(name="utility table", origin=UTILITY_PATH),
        "utility bars": rrb.BarChartView(name="utility bars", origin=UTILITY_PATH),
        "learning curves": rrb.TimeSeriesView(name="learning curves", origin=CURVES_PATH,
                                              axis_x=_WHOLE_TIMELINE),
        "feedback": rrb.TimeSeriesView(name="feedback", origin="feedback", axis_x=_WHOLE_TIMELINE),
        "feedback log": rrb.TextLogView(name="feedback log", origin=FEEDBACK_EVENTS_PATH, columns=_TEXT_LOG_COLUMNS),
    }

    def view(name: str) -> rrb.View | None:
        return views[name] if name in wanted else None

    def split(container: type, shares_kw: str, *parts: tuple[rrb.Container | rrb.View | None, float]
              ) -> rrb.Container | rrb.View | None:
        kept = [(part, share) for part, share in parts if part is not None]
        if len(kept) <= 1:
            return kept[0][0] if kept else None
        return container(*(part for part, _ in kept), **{shares_kw: [share for _, share in kept]})

    def tabs(*names: str) -> rrb.Container | rrb.View | None:
        kept = [v for v in map(view, names) if v is not None]
        return rrb.Tabs(*kept) if len(kept) > 1 else kept[0] if kept else None

    scene = split(rrb.Vertical, "row_shares", (view("scene"), 2), (view("camera"), 1))
    text = split(rrb.Vertical, "row_shares", (view("failures"), 2), (view("plans and legal actions"), 3),
                 (view("rules"), 4))
    learning = split(rrb.Vertical, "row_shares",
                     (tabs("utility table", "utility bars"), 1), (view("learning curves"), 1),
                     (tabs("feedback", "feedback log"), 1))
    root = split(rrb.Horizontal, "column_shares", (scene, 2), (text, 1.5), (learning, 1))  # text needs the width
    root = root if root is not None else rrb.Horizontal()
    return rrb.Blueprint(
        root,
        rrb.TimePanel(timeline=timeline, play_state=rrb.components.PlayState.Following, state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),  # the views get the width; the toolbar's toggles open them
        rrb.SelectionPanel(state="collapsed"),
    )


def rules_first(text: str) -> str:
    """The rules panel's text: the rules alone first, then the KB's text with each rule's comments
    (where it came from, what it covers), which ran to 21 of 34 lines and hid every rule but the first.
    A text without both rules and comments stays as it is."""
    lines = [line for line in text.splitlines() if line.strip()]
    rules = [line for line in lines if not line.lstrip().startswith("%")]
    if not rules or len(rules) == len(lines):
        return text
    return "\n".join(rules) + "\n\n% --- each rule with where it came from ---\n" + text


def _rgba8(rgba: Sequence[float]) -> list[int]:
    return [round(255 * max(0.0, min(1.0, float(c)))) for c in rgba]


def _split_pose(pose: Sequence[float]) -> tuple[list[float], list[float]]:
    """``[x,y,z]`` or ``[x,y,z,qw,qx,qy,qz]`` (MuJoCo order) -> translation, xyzw quaternion."""
    values = [float(v) for v in pose]
    if len(values) == 3:
        return values, [0.0, 0.0, 0.0, 1.0]
    if len(values) == 7:
        qw, qx, qy, qz = values[3:]
        return values[:3], [qx, qy, qz, qw]
    raise ValueError(f"a pose is [x,y,z] or [x,y,z,qw,qx,qy,qz], got {len(values)} numbers")


def _set_timelines(cursor: _Cursor) -> tuple[bool, bool, bool]:
    return (cursor[0] is not None, cursor[1] is not None, cursor[2] is not None)


def _send_pose_rows(rec: rr.RecordingStream, path: str, rows: Sequence[_PoseRow]) -> None:
    """Pose rows that share the same set timelines, as one columnar chunk of ``Transform3D``."""
    episode, step, sim_time = zip(*(row[0] for row in rows))
    indexes: list[rr.TimeColumn] = []
    if episode[0] is not None:
        indexes.append(rr.TimeColumn("episode", sequence=np.asarray(episode, dtype=np.int64)))
    if step[0] is not None:
        indexes.append(rr.TimeColumn("step", sequence=np.asarray(step, dtype=np.int64)))
    if sim_time[0] is not None:  # nanoseconds rounded exactly as RecordingStream.set_time does
        nanos = np.asarray([round(1e9 * float(t)) for t in sim_time], dtype=np.int64)
        indexes.append(rr.TimeColumn("sim_time", duration=nanos.astype("timedelta64[ns]")))
    if not indexes:  # no time set at all: plain logs, like any other untimed call
        for _, translation, xyzw in rows:
            rec.log(path, rr.Transform3D(translation=translation, quaternion=rr.Quaternion(xyzw=xyzw)))
        return
    columns = rr.Transform3D.columns(
        translation=np.asarray([row[1] for row in rows], dtype=np.float32),
        quaternion=np.asarray([row[2] for row in rows], dtype=np.float32),
    )
    rec.send_columns(path, indexes=indexes, columns=columns)


def flat_mesh(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-face vertices and normals of a convex mesh, every face wound outward.

    Duplicating vertices per face gives flat shading (sharp prism edges); the
    winding is fixed against the centroid so the input's winding does not matter.
    """
    vertices = np.asarray(vertices, dtype=np.float32)
    centre = vertices.mean(axis=0)
    positions: list[np.ndarray] = []
    normals: list[np.ndarray] = []
    for face in np.asarray(faces, dtype=np.int64):
        a, b, c = vertices[face]
        normal = np.cross(b - a, c - a)
        if np.dot(normal, (a + b + c) / 3.0 - centre) < 0.0:
            b, c = c, b
            normal = -normal
        normal = normal / max(float(np.linalg.norm(normal)), 1e-12)
        positions.extend((a, b, c))
        normals.extend((normal, normal, normal))
    return np.asarray(positions, dtype=np.float32), np.asarray(normals, dtype=np.float32)


def block_archetype(geometry: BlockGeometry) -> rr.Boxes3D | rr.Mesh3D | rr.Cylinders3D | rr.Ellipsoids3D:
    """The archetype that draws one block in its own frame (origin at its bounding-box centre)."""
    colour = _rgba8(geometry.rgba)
    hx, hy, hz = geometry.half_extents
    if geometry.kind == "box":
        return rr.Boxes3D(half_sizes=[[hx, hy, hz]], colors=[colour], fill_mode=_SOLID)
    if geometry.kind == "mesh":
        if geometry.vertices is None or geometry.faces is None:
            raise ValueError(f"block {geometry.name}: a mesh needs vertices and faces")
        positions, normals = flat_mesh(geometry.vertices, geometry.faces)
        return rr.Mesh3D(vertex_positions=positions, vertex_normals=normals, albedo_factor=colour)
    if geometry.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2.0 * hz], radii=[hx], colors=[colour], fill_mode=_SOLID)
    if geometry.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[[hx, hy, hz]], colors=[colour], fill_mode=_SOLID)
    raise ValueError(f"block {geometry.name}: unknown geometry kind {geometry.kind!r}")


def _markdown_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _viewer_executable() -> str | None:
    """The ``rerun`` viewer: on PATH, else the one rerun-sdk installed beside this Python (a venv
    used without activating it)."""
    found = shutil.which(VIEWER_EXECUTABLE)
    if found is None:
        beside = os.path.join(os.path.dirname(sys.executable), VIEWER_EXECUTABLE)
        found = beside if os.access(beside, os.X_OK) else None
    return found


def _why_no_viewer_can_spawn(executable: str | None) -> str | None:
    """Why spawning would get no viewer, or None: a viewer already listening on the port is reused;
    else the executable must exist and (on Linux) have a display for its window, or it starts, dies,
    and the run goes on for nothing."""
    try:
        socket.create_connection(("127.0.0.1", VIEWER_PORT), timeout=0.5).close()
        return None
    except OSError:
        pass
    if executable is None:
        return "Failed to find Rerun Viewer executable in PATH."
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "no display for the viewer's window (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    return None


class Telemetry:
    """Writes one run to Rerun; see the module docstring.

    ``mode`` is ``off`` (nothing at all), ``save`` (to ``path``, e.g. ``DIR/run.rrd``),
    ``spawn`` (start a viewer) or ``connect`` (to a running viewer at ``address``,
    default rerun's own gRPC url). ``pose_rate_hz`` bounds the pose frames kept per
    second of ``sim_time`` (``0`` keeps every frame).
    """

    def __init__(
        self,
        mode: str = "save",
        path: Path | None = None,
        *,
        application_id: str = "tabletop",
        recording_id: str | None = None,
        address: str | None = None,
        pose_rate_hz: float = POSE_RATE_HZ,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"telemetry mode must be one of {', '.join(MODES)}; got {mode!r}")
        if mode == "save" and path is None:
            raise ValueError("telemetry mode 'save' needs a path, e.g. DIR/run.rrd")
        if pose_rate_hz < 0:
            raise ValueError(f"pose_rate_hz must be >= 0, got {pose_rate_hz}")
        self.mode = mode
        self.path = Path(path) if path is not None else None
        self.enabled = mode != "off"
        self._min_frame_dt = 1.0 / pose_rate_hz if pose_rate_hz > 0 else 0.0
        self._now: _Cursor = (None, None, None)  # (episode, step, sim_time) as the caller set them
        self._synced: _Cursor = (None, None, None)  # what the rerun stream has been told
        self._last_frame: _Cursor | None = None
        self._last_pose: dict[str, tuple[list[float], list[float]]] = {}  # translation, xyzw
        self._half_extents: dict[str, tuple[float, float, float]] = {}
        self._highlight_at: _Cursor | None = None
        self._gripper_drawn = False
        self._pending_poses: dict[str, list[_PoseRow]] = {}
        self._pending_frames = 0
        self._feedback_styled = False
        self._logged: set[str] = set()  # entity paths with data, for the panels of the saved layout
        self._timelines: set[str] = set()  # timelines some temporal log was on
        self._max_episode: int | None = None
        self._rec: rr.RecordingStream | None = None
        if not self.enabled:
            return
        rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        # a saved recording gets its layout on close, when what it holds is known (see blueprint());
        # a live viewer gets the whole layout now, on sim_time, following the blocks as they move
        blueprint = default_blueprint(timeline="sim_time")
        if mode == "save":
            assert self.path is not None
            self.path.parent.mkdir(parents=True, exist_ok=True)
            rec.save(self.path)
        else:
            try:
                if mode == "spawn":
                    executable = _viewer_executable()
                    reason = _why_no_viewer_can_spawn(executable)  # here: rerun would log warnings first,
                    if reason is not None:                         # or start a viewer that dies at once
                        raise RuntimeError(reason)
                    rr.spawn(port=VIEWER_PORT, executable_path=executable, default_blueprint=blueprint,
                             recording=rec)
                else:
                    rec.connect_grpc(address, default_blueprint=blueprint)
            except RuntimeError as exc:  # e.g. no viewer executable on PATH (rerun adds install advice)
                first = (str(exc).strip().splitlines() or ["the viewer could not be reached"])[0]
                raise ValueError(f"{first} (use --rerun save, and open the .rrd with .venv/bin/rerun "
                                 f"where there is a display)") from None
        self._rec = rec

    # ------------------------------------------------------------------ lifecycle

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Flush and finish the recording (writes the file's footer); safe to call twice."""
        if self._rec is None:
            return
        self._flush_poses()
        if self.mode == "save":  # the file's one blueprint, made active: it opens on this run's end
            self._rec.send_blueprint(self.blueprint(), make_active=True, make_default=True)
        rec, self._rec = self._rec, None
        try:
            # a file flushes in full; a viewer gets a bounded wait, since rerun's default waits forever
            # for a viewer that never answers (no viewer at the address, or a spawned one that has no
            # display to open)
            rec.flush() if self.mode == "save" else rec.flush(timeout_sec=VIEWER_FLUSH_TIMEOUT_S)
        except RuntimeError as exc:  # an unreachable viewer must not fail a finished run
            if self.mode == "save":
                raise
            warnings.warn(f"telemetry ({self.mode}): the viewer did not take the recording: "
                          f"{' '.join(str(exc).split())}", RuntimeWarning, stacklevel=2)
        rec.disconnect()

    # ------------------------------------------------------------------ layout

    def opening_timeline(self) -> str | None:
        """The timeline the saved recording opens on: ``episode`` when learning episodes were
        logged (the learning curves, feedback, rules and utility table are read against them),
        else ``sim_time`` (the blocks moving), else ``step``; ``None`` when nothing was timed."""
        if self._max_episode is not None and self._max_episode > 0:
            return "episode"
        return next((t for t in ("sim_time", "step", "episode") if t in self._timelines), None)

    def panels_with_data(self) -> list[str]:
        """The panels of :data:`PANELS` that something logged so far would show."""
        def shown(name: str) -> bool:
            hidden = (CAMERA_PATH,) if name == "scene" else ()
            return any(_under(path, source) and not any(_under(path, h) for h in hidden)
                       for path in self._logged for source in PANEL_SOURCES[name])
        return [name for name in PANELS if shown(name)]

    def blueprint(self) -> rrb.Blueprint:
        """The layout for what was logged: :func:`default_blueprint` with the panels that have data,
        on :meth:`opening_timeline`, its time cursor at the end."""
        return default_blueprint(timeline=self.opening_timeline(), panels=self.panels_with_data(),
                                 look_at=self.blocks_centre())

    def blocks_centre(self) -> list[float] | None:
        """The centre of the blocks' last logged positions (the gripper left out), or ``None``."""
        points = [translation for name, (translation, _) in self._last_pose.items() if name != "gripper"]
        return [float(v) for v in np.mean(points, axis=0)] if points else None

    def _note_time(self, cursor: _Cursor) -> None:
        for name, value in zip(("episode", "step", "sim_time"), cursor):
            if value is not None:
                self._timelines.add(name)
        if cursor[0] is not None and (self._max_episode is None or cursor[0] > self._max_episode):
            self._max_episode = cursor[0]

    def _start_clock(self) -> None:
        """A temporal log before any ``set_time`` is at the start of every timeline (episode 0,
        step 0, sim_time 0): Rerun would make an untimed log static, and a static row hides every
        later row of its entity (the first plan would hide all later plans)."""
        if self._now == (None, None, None):
            self._now = (0, 0, 0.0)

    # ------------------------------------------------------------------ time

    def set_time(self, *, episode: int | None = None, step: int | None = None,
                 sim_time: float | None = None) -> None:
        """Move the cursor of the given timelines (``None`` leaves one unchanged).

        Only remembered here; the stream is told lazily by the next log call, so
        the many cursor moves of a physics loop whose frames are dropped cost nothing.
        """
        if self._rec is None:
            return
        old_episode, old_step, old_sim = self._now
        self._now = (
            old_episode if episode is None else int(episode),
            old_step if step is None else int(step),
            old_sim if sim_time is None else float(sim_time),
        )

    def _stream(self, *, at_cursor: bool = True) -> rr.RecordingStream | None:
        """The stream, buffered poses sent and time cursor up to date; ``None`` when off or closed.

        ``at_cursor=False``: the caller's rows do not take the cursor's time (static data, or
        rows with their own time column)."""
        rec = self._rec
        if rec is None:
            return None
        if self._pending_frames:
            self._flush_poses()
        if at_cursor:
            self._start_clock()
            self._note_time(self._now)
        if self._now == self._synced:
            return rec
        (episode, step, sim_time), synced = self._now, self._synced
        if episode is not None and episode != synced[0]:
            rec.set_time("episode", sequence=episode)
        if step is not None and step != synced[1]:
            rec.set_time("step", sequence=step)
        if sim_time is not None and sim_time != synced[2]:
            rec.set_time("sim_time", duration=sim_time)
        self._synced = self._now
        return rec

    def _rec_now(self) -> rr.RecordingStream:
        rec = self._stream()
        assert rec is not None
        return rec

    # ------------------------------------------------------------------ the 3-D scene

    def log_scene(self, blocks: Sequence[BlockGeometry], table_half_extents: tuple[float, float, float],
                  table_top_z: float) -> None:
        """Static geometry, once: the table (its top at ``table_top_z``) and each block's true shape."""
        rec = self._stream(at_cursor=False)
        if rec is None:
            return
        self._logged.update((WORLD, TABLE_PATH))
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        tx, ty, tz = (float(v) for v in table_half_extents)
        rec.log(
            TABLE_PATH,
            rr.Boxes3D(half_sizes=[[tx, ty, tz]], centers=[[0.0, 0.0, float(table_top_z) - tz]],
                       colors=[_rgba8(TABLE_RGBA)], fill_mode=_SOLID),
            static=True,
        )
        for geometry in blocks:
            self._half_extents[geometry.name] = geometry.half_extents
            self._logged.add(f"{BLOCKS_PATH}/{geometry.name}")
            rec.log(f"{BLOCKS_PATH}/{geometry.name}", block_archetype(geometry), static=True)

    def log_poses(self, poses: Mapping[str, Sequence[float]], *, force: bool = False) -> None:
        """One frame of poses: block name (or ``gripper``) -> ``[x,y,z,qw,qx,qy,qz]``.

        Frames closer than ``1/pose_rate_hz`` of ``sim_time`` to the last kept frame of
        the same (episode, step) are dropped unless ``force``; pass ``force=True`` for a
        put's settled end pose. A failure highlight is cleared by the first frame
        logged at another time than the failure. Kept frames are buffered and sent as
        columns (one chunk per body) when the step or episode changes, before any
        other log call, every :data:`POSE_BATCH` frames and on close.
        """
        if self._rec is None:
            return
        self._start_clock()
        now = self._now
        if self._highlight_at is not None and now != self._highlight_at:
            self._rec_now().log(HIGHLIGHT_PATH, rr.Clear(recursive=False))
            self._highlight_at = None
        if not force and self._skip_frame(now):
            return
        if self._last_frame is not None and self._last_frame[:2] != now[:2]:
            self._flush_poses()
        frame = [(name, *_split_pose(pose)) for name, pose in poses.items()]  # copies; checks first
        self._last_frame = now
        self._note_time(now)
        for name, translation, xyzw in frame:
            self._last_pose[name] = (translation, xyzw)
            if name == "gripper" and not self._gripper_drawn:
                self._rec_now().log(GRIPPER_PATH, rr.Boxes3D(half_sizes=[GRIPPER_HALF_EXTENTS],
                                                             colors=[_rgba8(GRIPPER_RGBA)], fill_mode=_SOLID),
                                    static=True)
                self._gripper_drawn = True
            path = GRIPPER_PATH if name == "gripper" else f"{BLOCKS_PATH}/{name}"
            self._logged.add(path)
            self._pending_poses.setdefault(path, []).append((now, translation, xyzw))
        self._pending_frames += 1
        if self._pending_frames >= POSE_BATCH:
            self._flush_poses()

    def _flush_poses(self) -> None:
        """Send the buffered pose frames, one ``send_columns`` per body and run of equal timelines."""
        rec = self._rec
        pending, self._pending_poses, self._pending_frames = self._pending_poses, {}, 0
        if rec is None:
            return
        for path, rows in pending.items():
            start = 0
            for end in range(1, len(rows) + 1):
                if end == len(rows) or _set_timelines(rows[end][0]) != _set_timelines(rows[start][0]):
                    _send_pose_rows(rec, path, rows[start:end])
                    start = end

    def _skip_frame(self, now: _Cursor) -> bool:
        last = self._last_frame
        if last is None or self._min_frame_dt == 0.0 or now[2] is None or last[2] is None:
            return False
        if now[:2] != last[:2]:
            return False
        dt = now[2] - last[2]
        return 0.0 <= dt < self._min_frame_dt

    def log_image(self, path: str, rgb: np.ndarray) -> None:
        """A camera image (H x W x 3 uint8; an alpha channel is dropped), JPEG-compressed."""
        rec = self._stream()
        if rec is None:
            return
        image = np.asarray(rgb)
        if image.ndim != 3 or image.shape[2] not in (3, 4):
            raise ValueError(f"an RGB image is H x W x 3, got shape {image.shape}")
        if image.dtype != np.uint8:
            image = np.clip(image * (255.0 if np.issubdtype(image.dtype, np.floating) else 1.0), 0, 255)
            image = image.astype(np.uint8)
        image = np.ascontiguousarray(image[:, :, :3])
        self._logged.add(path)
        rec.log(path, rr.Image(image, color_model="RGB").compress(jpeg_quality=JPEG_QUALITY))

    # ------------------------------------------------------------------ the KB

    def log_plan(self, plan: Sequence[str], *, horizon: int, reachable: bool, label: str = "") -> None:
        """A plan as it was made, with its horizon; an empty, unreachable plan says so (WARN)."""
        rec = self._stream()
        if rec is None:
            return
        prefix = f"{label}: " if label else ""
        if reachable:
            steps = "; ".join(plan) if plan else "(goal already holds)"
            text = f"{prefix}plan of {len(plan)} within horizon {horizon}: {steps}"
            level = rr.TextLogLevel.INFO
        else:
            text = f"{prefix}goal unreachable: no plan within horizon {horizon}"
            level = rr.TextLogLevel.WARN
        self._logged.add(PLAN_PATH)
        rec.log(PLAN_PATH, rr.TextLog(text, level=level))

    def log_legal_actions(self, state: Sequence[str], actions: Sequence[str]) -> None:
        """The actions the KB allowed in an executed state."""
        rec = self._stream()
        if rec is None:
            return
        listed = "; ".join(actions) if actions else "(none)"
        stacked = [atom for atom in state if not atom.endswith(",table)")]  # the table's atoms took the row
        where = " ".join(stacked) + (", the rest on the table" if len(stacked) < len(state) else "") \
            if stacked else "every block on the table"
        text = f"in {where}: {len(actions)} legal: {listed}"
        self._logged.add(LEGAL_PATH)
        rec.log(LEGAL_PATH, rr.TextLog(text, level=rr.TextLogLevel.INFO))

    def log_rules(self, rules_text: str) -> None:
        """The KB's rules as ASP text, after a revision."""
        rec = self._stream()
        if rec is None:
            return
        self._logged.add(RULES_PATH)
        rec.log(RULES_PATH, rr.TextDocument(rules_first(rules_text), media_type=rr.MediaType.TEXT))

    def log_failure(self, action: str, expected: Sequence[str], observed: Sequence[str], block: str) -> None:
        """A failed action: a WARN text log of expected vs observed and ``block`` outlined in 3-D."""
        rec = self._stream()
        if rec is None:
            return
        missing = [a for a in expected if a not in set(observed)]
        extra = [a for a in observed if a not in set(expected)]
        text = (  # the first line says what went wrong: a text log's row shows it without a click
            f"{action} failed (block {block}): missing: {' '.join(missing) or '-'}; "
            f"unexpected: {' '.join(extra) or '-'}\n"
            f"expected: {' '.join(expected)}\n"
            f"observed: {' '.join(observed)}"
        )
        self._logged.update((FAILURES_PATH, HIGHLIGHT_PATH))
        rec.log(FAILURES_PATH, rr.TextLog(text, level=rr.TextLogLevel.WARN))
        hx, hy, hz = (h + HIGHLIGHT_MARGIN for h in self._half_extents.get(block, (0.03, 0.03, 0.03)))
        translation, xyzw = self._last_pose.get(block, ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]))
        rec.log(
            HIGHLIGHT_PATH,
            rr.Transform3D(translation=translation, quaternion=rr.Quaternion(xyzw=xyzw)),
            rr.Boxes3D(half_sizes=[[hx, hy, hz]], colors=[HIGHLIGHT_RGB], radii=[0.002],
                       fill_mode=_WIREFRAME, labels=[f"{action} failed"], show_labels=True),
        )
        self._highlight_at = self._now

    # ------------------------------------------------------------------ learning

    def log_utility_table(self, rows: Sequence[tuple[str, float]]) -> None:
        """The relative-utility table (the paper's Table 1): a bar chart and a markdown table."""
        rec = self._stream()
        if rec is None:
            return
        values = np.asarray([float(v) for _, v in rows], dtype=np.float64)
        lines = ["| # | relative utility | candidate |", "| ---: | ---: | --- |"]  # the value before the long text
        lines += [f"| {i} | {value:.4g} | {_markdown_cell(label)} |" for i, (label, value) in enumerate(rows)]
        self._logged.add(UTILITY_PATH)
        rec.log(
            UTILITY_PATH,
            rr.BarChart(values),
            rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
        )

    def log_scalar(self, path: str, value: float) -> None:
        """One point of a time series, e.g. ``learning/curves/reward``."""
        rec = self._stream()
        if rec is None:
            return
        self._logged.add(path)
        rec.log(path, rr.Scalars(float(value)))

    def log_series(self, path: str, episodes: Sequence[int], values: Sequence[float]) -> None:
        """Many points of a time series on the ``episode`` timeline at once (one columnar chunk)."""
        rec = self._stream(at_cursor=False)  # its own time column
        if rec is None or len(values) == 0:
            return
        self._logged.add(path)
        self._note_time((max(int(e) for e in episodes), None, None))
        rec.send_columns(path, indexes=[rr.TimeColumn("episode", sequence=np.asarray(episodes, dtype=np.int64))],
                         columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)))

    def log_feedback(self, value: float, action: str) -> None:
        """Trainer feedback on ``action``: a point in ``feedback/signal``, a line in ``feedback/events``."""
        rec = self._stream()
        if rec is None:
            return
        if not self._feedback_styled:
            style = rr.SeriesPoints(names=["feedback"], marker_sizes=[4.0])
            rec.log(FEEDBACK_SIGNAL_PATH, style, static=True)
            self._feedback_styled = True
        self._logged.update((FEEDBACK_SIGNAL_PATH, FEEDBACK_EVENTS_PATH))
        rec.log(FEEDBACK_SIGNAL_PATH, rr.Scalars(float(value)))
        level = rr.TextLogLevel.INFO if value >= 0 else rr.TextLogLevel.WARN
        rec.log(FEEDBACK_EVENTS_PATH, rr.TextLog(f"{float(value):+g} on {action}", level=level))
