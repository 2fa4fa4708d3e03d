"""The physics tabletop: puts decided by MuJoCo, hidden rules, faults, determinism, layouts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kb.types import TABLE, Action, Block, Goal, State
from tabletop.scenario import Scene, load_scene, resolve_scene_path
from tabletop.sim.outcome import FAILURE_REWARD, GOAL_REWARD, STEP_REWARD, reward_for
from tabletop.sim.simulator import Simulator

pytestmark = pytest.mark.physics

DATA = Path(__file__).parents[1] / "data"


def put(text: str) -> Action:
    return Action.parse(text)


def pair_scene(moved: tuple[str, str], target: tuple[str, str]) -> Scene:
    """Two blocks on the table: x (shape, size) and y (shape, size); goal on(x, y)."""
    blocks = (Block("x", "red", *moved), Block("y", "blue", *target))
    return Scene(name="pair", blocks=blocks, initial=State.all_on_table(["x", "y"]),
                 goal=Goal("on", relations=(("x", "y"),)))


@pytest.fixture(scope="module")
def seed_scene() -> Scene:
    return load_scene(resolve_scene_path("seed-triangle"))


@pytest.fixture(scope="module")
def seed_sim(seed_scene) -> Simulator:
    return Simulator(seed_scene)


def test_rectangle_slides_off_the_triangle_onto_the_table(seed_sim):
    seed_sim.reset()
    outcome = seed_sim.execute(put("put(b3,b2)"))
    assert outcome.expected.location("b3") == "b2"
    assert not outcome.succeeded
    assert outcome.state_after.location("b3") == TABLE
    assert outcome.reward == FAILURE_REWARD
    assert outcome.fault is None
    # physically below the triangle's ridge: it lies on the table
    assert outcome.poses["b3"][2] < 0.03
    assert outcome.physics_steps > 0


def test_paper_plan_stacks_b1_b3_b2(seed_sim):
    seed_sim.reset()
    first = seed_sim.execute(put("put(b3,b1)"))
    assert first.succeeded and first.reward == STEP_REWARD and not first.goal_reached
    second = seed_sim.execute(put("put(b2,b3)"))
    assert second.succeeded and second.goal_reached and second.reward == GOAL_REWARD
    assert second.state_after == State.from_mapping({"b1": TABLE, "b3": "b1", "b2": "b3"})
    poses = second.poses
    z = [poses[b][2] for b in ("b1", "b3", "b2")]
    assert z[0] < z[1] < z[2]
    for b in ("b3", "b2"):
        assert np.hypot(poses[b][0] - poses["b1"][0], poses[b][1] - poses["b1"][1]) < 0.01
    # each rests on the one below: centre heights match the stacked half heights (5 cm cube, 2.5 cm plank)
    assert z[1] == pytest.approx(0.05 + 0.0125, abs=0.002)
    assert z[2] == pytest.approx(0.075 + 0.0217, abs=0.002)


def test_triangle_stands_on_a_square(seed_sim):
    seed_sim.reset()
    outcome = seed_sim.execute(put("put(b2,b1)"))
    assert outcome.succeeded
    qw = outcome.poses["b2"][3]
    assert abs(qw) > 0.999  # still upright


def test_hidden_colour_rule_is_enforced_physically_and_reverse_succeeds():
    scene = load_scene(DATA / "hidden-blue.toml")
    sim = Simulator(scene)
    forbidden = sim.execute(put("put(r1,u1)"))
    assert not forbidden.succeeded
    assert forbidden.state_after.location("r1") == TABLE
    assert forbidden.fault is None  # nothing on the robot-facing side names the hidden rule
    # the gripper carried it over and let go off-centre: it fell next to the blue block
    r1, u1 = np.array(forbidden.poses["r1"]), np.array(forbidden.poses["u1"])
    assert np.linalg.norm(r1[:2] - u1[:2]) < 0.12
    sim.reset()
    allowed = sim.execute(put("put(u1,r1)"))
    assert allowed.succeeded and allowed.state_after.location("u1") == "r1"


def test_a_block_that_falls_beside_its_target_onto_the_block_below_did_not_succeed():
    # A triangle stands on a large rectangle; a square let go off-centre over the triangle (a hidden
    # rule forbids the put) slides off onto the rectangle, beside the triangle. The state reads it on
    # the triangle (one block per support: the top of that tower), yet the put failed.
    blocks = (Block("x", "red", "square", "medium"), Block("y", "blue", "triangle", "medium"),
              Block("z", "blue", "rectangle", "large"))
    base = load_scene(resolve_scene_path("scale-8"))  # its hidden rule: no red block on a blue one
    scene = Scene(name="beside", blocks=blocks, initial=State.all_on_table(["x", "y", "z"]), goal=base.goal,
                  hidden_rules=base.hidden_rules[:1])
    for seed in (0, 1):
        sim = Simulator(scene, seed=seed)
        sim.reset(State((("x", TABLE), ("y", "z"), ("z", TABLE))))
        out = sim.execute(put("put(x,y)"))
        x, z = np.array(out.poses["x"]), np.array(out.poses["z"])
        assert x[2] < np.array(out.poses["y"])[2] + 0.01  # it lies level with the triangle, on z
        assert np.linalg.norm(x[:2] - z[:2]) < 0.07
        assert out.state_after.location("x") == "y"  # the vocabulary's stand-in ...
        assert out.stand_in and not out.succeeded and out.reward == FAILURE_REWARD  # ... is no success


@pytest.mark.parametrize("moved, target, stays", [
    (("square", "large"), ("square", "small"), True),      # big on small, centred: stable
    (("rectangle", "large"), ("cylinder", "small"), True),  # a plank balanced on a can
    (("square", "medium"), ("cylinder", "medium"), True),
    (("ball", "medium"), ("square", "large"), True),        # a ball on a flat top stays
    (("square", "medium"), ("ball", "medium"), False),      # nothing rests on a ball of its size
    (("ball", "medium"), ("ball", "medium"), False),
    (("cylinder", "medium"), ("triangle", "large"), False),
    (("triangle", "small"), ("rectangle", "medium"), True),
])
def test_other_shapes_follow_physics(moved, target, stays):
    outcome = Simulator(pair_scene(moved, target)).execute(put("put(x,y)"))
    assert outcome.succeeded is stays
    assert outcome.state_after.location("y") == TABLE
    assert outcome.state_after.location("x") == ("y" if stays else TABLE)


def test_impossible_puts_are_refused_before_physics(seed_sim):
    seed_sim.reset(State.from_mapping({"b1": TABLE, "b3": "b1", "b2": TABLE}))
    trials, poses = seed_sim.physics_trials, seed_sim.poses()
    cases = {
        "put(b1,b2)": "carries b3",     # moving a block with another on top
        "put(b2,b1)": "already carries",  # onto an occupied block
        "put(b9,b1)": "unknown block",
        "put(b2,b7)": "unknown location",
        "put(b2,b2)": "itself",
    }
    for text, message in cases.items():
        with pytest.raises(ValueError, match=message):
            seed_sim.execute(put(text))
        assert not seed_sim.possible(put(text))
    assert seed_sim.physics_trials == trials
    assert seed_sim.poses() == poses
    # re-putting a block where it already is remains a legal (if pointless) put
    assert seed_sim.possible(put("put(b3,b1)"))


def test_reset_lays_out_any_valid_state_then_settles(seed_scene):
    sim = Simulator(seed_scene)
    tower = State.from_mapping({"b1": TABLE, "b3": "b1", "b2": "b3"})
    assert sim.reset(tower) == tower
    poses = sim.poses()
    assert poses["b1"][2] < poses["b3"][2] < poses["b2"][2]
    # a layout physics cannot hold resolves as it would in the world
    unstable = State.from_mapping({"b1": TABLE, "b2": TABLE, "b3": "b2"})
    assert sim.reset(unstable).location("b3") == TABLE
    with pytest.raises(ValueError):
        sim.reset(State.from_mapping({"b1": "b2", "b2": "b1", "b3": TABLE}))
    assert sim.reset() == seed_scene.initial


def test_a_cube_balanced_on_a_ball_stands_only_when_laid_exactly_centred():
    """A layout with jitter lays each block off the centre of the one below, as a put's release would:
    a medium cube on a large ball holds when exactly centred (an equilibrium MuJoCo keeps) and rolls
    off within the probe's 4 mm (docs/physics.md, "Balls")."""
    blocks = (Block("ball", "blue", "ball", "large"), Block("cube", "red", "square", "medium"),
              Block("base", "red", "square", "large"))
    scene = Scene(name="ball", blocks=blocks, initial=State.all_on_table(["ball", "cube", "base"]),
                  goal=Goal("stack_all"))
    sim = Simulator(scene)
    balanced = State.from_mapping({"ball": TABLE, "cube": "ball", "base": TABLE})
    on_a_cube = State.from_mapping({"ball": TABLE, "base": TABLE, "cube": "base"})
    assert sim.reset(balanced) == balanced
    for seed in range(3):
        assert sim.reset(balanced, seed=seed, layout_jitter=0.004).location("cube") == TABLE
        assert sim.reset(on_a_cube, seed=seed, layout_jitter=0.004) == on_a_cube  # a flat top holds it


def test_scene_with_every_shape_and_an_initial_tower():
    scene = load_scene(DATA / "shapes-zoo.toml")
    sim = Simulator(scene)
    assert sim.state == scene.initial
    outcome = sim.execute(put("put(wedge,pebble)"))
    assert outcome.succeeded and outcome.goal_reached
    # moving to the table finds a free spot away from every other block
    moved = sim.execute(put("put(ball,table)"))
    assert moved.succeeded
    ball = np.array(moved.poses["ball"][:2])
    for name, pose in moved.poses.items():
        if name != "ball":
            assert np.linalg.norm(np.array(pose[:2]) - ball) > 0.05


def test_same_seed_same_poses_and_jitter_is_seeded(seed_scene):
    plan = [put("put(b3,b2)"), put("put(b3,b1)"), put("put(b2,b3)")]

    def run(seed: int, jitter: float) -> list[dict[str, list[float]]]:
        sim = Simulator(seed_scene, seed=seed, jitter=jitter)
        return [sim.execute(a).poses for a in plan]

    assert run(3, 0.004) == run(3, 0.004)
    assert run(3, 0.004) != run(4, 0.004)
    with pytest.raises(ValueError):
        Simulator(seed_scene, jitter=-0.01)


@pytest.mark.parametrize("kind, warning", [("force", "mjWARN_BADQACC"), ("nan", "mjWARN_BADQVEL")])
def test_injected_instability_is_caught_and_the_next_reset_works(seed_scene, kind, warning):
    sim = Simulator(seed_scene)
    before_state, before_poses = sim.state, sim.poses()
    sim.inject_instability(kind)
    outcome = sim.execute(put("put(b3,b1)"))
    assert outcome.fault is not None and warning in outcome.fault
    assert not outcome.succeeded and outcome.reward == FAILURE_REWARD
    assert outcome.state_after == before_state
    assert sim.poses() == before_poses  # the state from before the put was restored
    assert all(np.isfinite(v).all() for v in sim.poses().values())
    assert sim.reset() == seed_scene.initial
    again = sim.execute(put("put(b3,b1)"))
    assert again.fault is None and again.succeeded
    with pytest.raises(ValueError):
        sim.inject_instability("meteor")


def test_early_settle_ends_sooner_than_the_cap(seed_scene):
    early = Simulator(seed_scene).execute(put("put(b3,b1)"))
    fixed = Simulator(seed_scene, early_settle=False, settle_cap_s=1.0).execute(put("put(b3,b1)"))
    assert early.succeeded and fixed.succeeded
    assert early.physics_steps < fixed.physics_steps
    assert fixed.physics_steps >= 500  # the whole 1 s cap at 2 ms per step


def test_frame_callback_sees_the_gripper_move(seed_scene):
    frames: list[tuple[float, dict[str, list[float]]]] = []
    sim = Simulator(seed_scene, frame_callback=lambda t, poses: frames.append((t, poses)), frame_every=20)
    outcome = sim.execute(put("put(b3,b1)"))
    assert len(frames) == pytest.approx(outcome.physics_steps / 20, abs=1)
    times = [t for t, _ in frames]
    assert times == sorted(times)
    assert set(frames[0][1]) == {"b1", "b2", "b3", "gripper"}
    heights = [poses["gripper"][2] for _, poses in frames]
    assert min(heights) < 0.1 < max(heights)
    assert sim.gripper_pose()[3:] == [1.0, 0.0, 0.0, 0.0]


def test_render_gives_an_image_where_gl_works(seed_sim):
    image = seed_sim.render(64, 48)
    if image is None:  # no GL on this machine: render fails soft (returns None), checked here by not raising
        pytest.skip("no offscreen GL (MUJOCO_GL)")
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8 and image.std() > 0


def test_mjcf_agrees_with_geometry(seed_scene):
    """The telemetry draws from geometry.py without MuJoCo: the compiled model must match it."""
    from tabletop.sim.geometry import TABLE_HALF_EXTENTS, TABLE_TOP_Z, block_geometry

    blocks = tuple(Block(f"{shape}_{size}", "red", shape, size)
                   for shape in ("square", "rectangle", "triangle", "cylinder", "ball")
                   for size in ("small", "large"))
    scene = Scene(name="all", blocks=blocks, initial=State.all_on_table([b.name for b in blocks]),
                  goal=Goal("stack_all"))
    sim = Simulator(scene)
    model = sim.physics.model.ptr
    table = model.geom("table")
    assert tuple(table.size) == pytest.approx(TABLE_HALF_EXTENTS)
    assert table.pos[2] + table.size[2] == pytest.approx(TABLE_TOP_Z)
    poses = sim.poses()
    for block in blocks:
        geo = block_geometry(block)
        geom = model.geom(f"{block.name}/geom")
        expected = {"box": geo.half_extents, "cylinder": (geo.half_extents[0], geo.half_extents[2]),
                    "sphere": (geo.half_extents[0],)}.get(geo.kind)
        if expected is not None:
            assert tuple(geom.size[:len(expected)]) == pytest.approx(expected)
        assert poses[block.name][2] == pytest.approx(geo.half_extents[2], abs=0.001)  # base on z = 0
        assert sim.state.location(block.name) == TABLE
    walls = [model.geom(f"wall_{side}") for side in ("east", "west", "north", "south")]
    assert all(w.contype[0] and w.pos[2] + w.size[2] >= 1.0 for w in walls)


def test_nothing_leaves_the_table():
    """A cube dropped from a ball on top of a tall tower in the corner slot stays inside the rim."""
    cubes = tuple(Block(f"c{i}", "red", "square", "large") for i in range(7))
    blocks = (*cubes, Block("ball", "blue", "ball", "large"), Block("k", "green", "square", "large"))
    mapping = {b.name: TABLE for b in blocks} | {f"c{i}": f"c{i - 1}" for i in range(1, 7)}
    scene = Scene(name="tall", blocks=blocks, initial=State.from_mapping(mapping), goal=Goal("stack_all"))
    sim = Simulator(scene)
    assert sim.state.location("c6") == "c5"
    for action in (put("put(ball,c6)"), put("put(k,ball)")):
        sim.execute(action)
        for pose in sim.poses().values():
            x, y, z = pose[:3]
            assert abs(x) < 0.38 and abs(y) < 0.30 and z > 0.0


def test_scenes_differing_only_in_colour_share_a_compiled_model(seed_scene):
    """The compile cache hands out copies repainted in each scene's colours; physics is unchanged."""
    from tabletop.sim.geometry import RGBA

    recoloured = seed_scene.with_blocks(tuple(Block(b.name, "green", b.shape, b.size) for b in seed_scene.blocks))
    first, second = Simulator(seed_scene, seed=5), Simulator(recoloured, seed=5)
    assert first.physics.model.ptr is not second.physics.model.ptr
    for sim, scene in ((first, seed_scene), (second, recoloured)):
        model = sim.physics.model.ptr
        for block in scene.blocks:
            assert tuple(model.geom(f"{block.name}/geom").rgba) == pytest.approx(RGBA[block.color])
    plan = [put("put(b3,b2)"), put("put(b3,b1)")]
    assert [first.execute(a).poses for a in plan] == [second.execute(a).poses for a in plan]


def test_a_recoloured_simulator_is_repainted_and_judged_by_its_new_colours():
    """One simulator serves every colouring of its shapes and sizes (the learner's survey): after
    ``recolour`` the hidden rules judge the new colours, and only colour may change."""
    from tabletop.sim.geometry import RGBA

    scene = load_scene(DATA / "hidden-blue.toml")
    sim = Simulator(scene)
    assert not sim.execute(put("put(r1,u1)")).succeeded  # the hidden rule: nothing on a blue block
    recoloured = tuple(Block(b.name, "red", b.shape, b.size) for b in scene.blocks)
    sim.recolour(recoloured)
    assert sim.scene.blocks == recoloured
    for block in recoloured:
        assert tuple(sim.physics.model.ptr.geom(f"{block.name}/geom").rgba) == pytest.approx(RGBA["red"])
    sim.reset()
    assert sim.execute(put("put(r1,u1)")).succeeded  # u1 is red now: physics alone decides
    sim.recolour(scene.blocks)
    sim.reset()
    assert not sim.execute(put("put(r1,u1)")).succeeded
    assert sim.physics_trials == 3
    other = (Block(scene.blocks[0].name, "red", "triangle", scene.blocks[0].size), *scene.blocks[1:])
    with pytest.raises(ValueError, match="only colours"):
        sim.recolour(other)


def test_a_task_shares_a_model_only_with_blocks_of_its_names_shapes_and_sizes(seed_scene):
    from tabletop.sim.model import TableModel
    from tabletop.sim.task import make_task

    model = TableModel(seed_scene.blocks)
    task = make_task(seed_scene, rng=np.random.default_rng(0), model=model)
    assert task.model is model and task.root_entity is model.arena
    with pytest.raises(ValueError, match="other blocks"):
        make_task(pair_scene(("square", "medium"), ("square", "medium")), rng=np.random.default_rng(0), model=model)


def test_parked_blocks_stand_apart_on_the_floor():
    blocks = (Block("x", "red", "square"), Block("y", "blue", "square"), Block("z", "green", "ball"))
    scene = Scene(name="park", blocks=blocks, initial=State.all_on_table(["x", "y", "z"]),
                  goal=Goal("on", relations=(("x", "y"),)))
    sim = Simulator(scene)
    state = sim.reset(home=["y", "x"], parked=["z"])
    assert state == scene.initial  # the floor counts as the table
    poses = sim.poses()
    assert poses["z"][2] < -0.5 and np.hypot(*poses["z"][:2]) > 1.0
    assert poses["y"][:2] == pytest.approx([-0.24, 0.195], abs=1e-3)  # y got the first home slot
    assert sim.execute(put("put(x,y)")).succeeded
    with pytest.raises(ValueError):
        sim.reset(State.from_mapping({"x": "z", "y": TABLE, "z": TABLE}), parked=["z"])


def test_a_failed_put_is_a_failure_even_when_the_blocks_fall_into_the_goal():
    assert reward_for(succeeded=False, goal_reached=True) == FAILURE_REWARD
    assert reward_for(succeeded=True, goal_reached=True) == GOAL_REWARD
    assert reward_for(succeeded=True, goal_reached=False) == STEP_REWARD
