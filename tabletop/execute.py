"""``tabletop execute``: run a list of puts in physics and write ``trace.json`` (CONTRACT section 4).

``execute`` returns the trace as a dict; ``execute_to_dir`` also writes
``out/trace.json`` atomically (temporary file, then rename). Nothing is written
when an action is bad: an unknown block, or a put that is impossible when its
turn comes (the block carries another, the target is occupied), raises
``InputError("--actions", "action N", ...)`` (exit 2 in the CLI).

Each step holds the contract's fields (``action``, ``expected``, ``succeeded``,
``state_after``, ``poses``, ``physics_steps``) plus ``reward``, ``goal_reached``
and ``fault`` (null unless MuJoCo became unstable).
"""

from __future__ import annotations

import json
from pathlib import Path

from kb.errors import InputError
from kb.files import atomic_path, write_synced
from kb.types import Action, State, put_error
from tabletop.recording import Recording
from tabletop.scenario import Scene
from tabletop.sim.params import MAX_JITTER, physics_params

TRACE_FILE = "trace.json"


def execute(scene: Scene, actions: list[Action], *, seed: int = 0, jitter: float | None = None,
            telemetry=None) -> dict:
    """Execute ``actions`` from the scene's initial state; return the trace dict.

    ``jitter`` (metres) overrides the scenario's ``[physics] jitter`` (default 0).
    ``telemetry`` (a ``tabletop.telemetry.Telemetry``) records the scene, the
    gripper's motion and every failure.
    """
    from tabletop.sim.simulator import Simulator

    params = physics_params(scene.params.get("physics"), scene.source)
    if jitter is not None and not 0 <= jitter <= MAX_JITTER:
        raise InputError("--jitter", "", f"must lie in [0, {MAX_JITTER}] metres, got {jitter}")
    everything_clear = State.all_on_table(scene.block_names)
    for i, action in enumerate(actions):  # names and self-puts, before any physics runs
        reason = put_error(everything_clear, action)
        if reason is not None:
            raise InputError("--actions", f"action {i + 1}", reason)
    recording = telemetry is not None and telemetry.enabled
    frame = None
    if recording:
        from tabletop.sim.geometry import TABLE_HALF_EXTENTS, TABLE_TOP_Z, block_geometry

        telemetry.log_scene([block_geometry(b) for b in scene.blocks], TABLE_HALF_EXTENTS, TABLE_TOP_Z)
        def frame(sim_time: float, poses: dict) -> None:  # one simulator, never reset: time is monotonic
            telemetry.set_time(sim_time=sim_time)
            telemetry.log_poses(poses)
    sim = Simulator(scene, seed=seed, jitter=params.jitter if jitter is None else float(jitter),
                    settle_cap_s=params.settle_cap_s, early_settle=params.early_settle, frame_callback=frame)
    steps = []
    for i, action in enumerate(actions):
        if recording:
            telemetry.set_time(step=i)
        reason = put_error(sim.state, action)  # blocked where physics left the blocks
        if reason is not None:
            raise InputError("--actions", f"action {i + 1}", f"{reason} (state: {sim.state})")
        outcome = sim.execute(action)
        if recording:
            telemetry.log_poses({**outcome.poses, "gripper": sim.gripper_pose()}, force=True)
            if not outcome.succeeded:
                telemetry.log_failure(str(action), outcome.expected.atoms(), outcome.state_after.atoms(),
                                      action.block)
                rgb = sim.render()
                if rgb is not None:
                    telemetry.log_image("world/camera", rgb)
        steps.append({
            "action": str(action),
            "expected": outcome.expected.atoms(),
            "succeeded": outcome.succeeded,
            "state_after": outcome.state_after.atoms(),
            "poses": {name: [round(v, 6) for v in pose] for name, pose in outcome.poses.items()},
            "physics_steps": outcome.physics_steps,
            "reward": outcome.reward,
            "goal_reached": outcome.goal_reached,
            "fault": outcome.fault,
        })
    return {"scenario": scene.name, "seed": seed, "jitter": sim.jitter, "initial_state": scene.initial.atoms(),
            "steps": steps, "final_state": sim.state.atoms()}


def execute_to_dir(scene: Scene, actions: list[Action], out: Path, *, seed: int = 0,
                   jitter: float | None = None, rerun: str = "off") -> dict:
    """``execute`` and write ``out/trace.json`` (and ``out/run.rrd`` with ``rerun="save"``) atomically;
    nothing is written on bad input, a failed write or an interrupt, and the folder is removed again
    when this call made it (``kb.files.output_folder``, which also locks it and clears a killed
    writer's temporary files)."""
    from tabletop.recording import recording_id_for

    out = Path(out)
    with Recording(rerun, out, recording_id_for(f"{scene.name}-execute", seed)).writing((TRACE_FILE,)) as rec:
        trace = execute(scene, actions, seed=seed, jitter=jitter, telemetry=rec.open())
        rec.close()
        with atomic_path(out / TRACE_FILE, first=rec.commit) as tmp:
            write_synced(tmp, json.dumps(trace, indent=2) + "\n")
    return trace
