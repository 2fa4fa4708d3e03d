"""The relational learner against symbolic dynamics (no MuJoCo): features, outcome model, budget, exploration."""

from __future__ import annotations

import numpy as np
import pytest

from kb.cells import forbidden_pairs
from kb.features import Context, put_features
from kb.types import TABLE, Action, Block, Goal, Rule, State
from learner.config import LearningConfig, learning_config
from learner.loop import ClosedLoop
from learner.outcomes import OutcomeModel, Prediction, apply_role, failure_role
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_loop import SEED, TRIANGLE_RULE, Scene, Space, on_triangle

COLORS, SHAPES, SIZES = ("red", "blue", "green", "yellow"), ("square", "rectangle", "triangle"), ("small", "medium", "large")
HIDDEN = [Rule(TRIANGLE_RULE), Rule("-occurs(put(X,Y),I) :- block(X), block_color(X,red), block_color(Y,blue), step(I).")]


def red_on_blue_or_triangle(moved, target):
    return target.shape == "triangle" or (moved.color, target.color) == ("red", "blue")


def wide_scene(n: int) -> Scene:
    """n blocks over a 4 x 3 x 3 space: a red, a blue and a triangle first, then seeded draws."""
    blocks = [Block("b1", "red", "square", "medium"), Block("b2", "blue", "rectangle", "large"),
              Block("b3", "green", "triangle", "small")]
    rng = np.random.default_rng(1)
    while len(blocks) < n:
        blocks.append(Block(f"b{len(blocks) + 1}", COLORS[rng.integers(4)], ("square", "rectangle")[rng.integers(2)],
                            SIZES[rng.integers(3)]))
    return Scene(blocks[:n], Space(COLORS, SHAPES, SIZES), first_plan=(Action("b1", "b2"),))


def run(scene, fails, seed=0, **config):
    loop = ClosedLoop(scene, make_env=lambda blocks: SymbolicEnv(blocks, scene.goal, fails),
                      config=LearningConfig(**config), rng=np.random.default_rng(seed))
    return loop.run()


def combos_of(space=None) -> list[dict[str, str]]:
    """Every attribute combination of a ``[space]`` (by default the wide scene's 4 x 3 x 3)."""
    colors, shapes, sizes = (space.colors, space.shapes, space.sizes) if space is not None else (COLORS, SHAPES, SIZES)
    return [{"color": c, "shape": s, "size": z} for c in colors for s in shapes for z in sizes]


def f1(rules, truth=HIDDEN, space=None) -> float:
    """Rule F1 of ``rules`` against ``truth`` over the cells of ``space`` (CONTRACT section 6)."""
    combos = combos_of(space)
    forbidden, got = forbidden_pairs(truth, combos), forbidden_pairs(rules, combos) if rules else set()
    return 2 * len(forbidden & got) / (len(forbidden) + len(got))


def test_features_describe_the_target_context():
    blocks = {b.name: b for b in SEED.blocks}
    state = State.from_mapping({"b1": "table", "b2": "b1", "b3": "table"})
    onto = put_features(blocks, state, Action("b3", "b2"), Goal("stack_all"))
    assert onto.moved == ("blue", "rectangle", "medium") and onto.target == ("red", "triangle", "medium")
    assert onto.context == Context(("red", "square", "medium"), 2) and onto.goal_support
    table = put_features(blocks, state, Action("b2", TABLE), Goal("stack_all"))
    assert table.target is None and table.context == Context(None, 0) and not table.goal_support


def test_a_failure_is_carried_to_another_state_by_its_role():
    before = State.from_mapping({"b1": "table", "b2": "table", "b3": "b1"})
    put = Action("b3", "b2")
    assert failure_role(before, put, before) == "origin"  # it stayed on b1
    assert failure_role(before, put, before.apply(Action("b3", TABLE))) == "table"
    assert failure_role(before, put, before.apply(Action("b1", "b2"))) is None  # another block moved
    elsewhere = State.from_mapping({"b1": "b3", "b2": "table", "b3": "table"})  # another state, same put
    assert apply_role(elsewhere, Action("b2", "b1"), "support") == elsewhere.apply(Action("b2", "b3"))


def test_the_model_certifies_a_put_from_several_successes_that_together_cover_its_literals():
    blocks = {b.name: b for b in wide_scene(6).blocks}
    model, state, goal = OutcomeModel(max_literals=1), State.all_on_table(blocks), Goal("stack_all")
    target = put_features(blocks, state, Action("b4", "b1"), goal)  # blue large rectangle onto red medium square

    def succeed(action):
        model.record(put_features(blocks, state, action, goal), succeeded=True, role=None, physical=True,
                     reward=-1.0, goal_reached=False)

    succeed(Action("b4", "b5"))  # the same block onto a small yellow square: no success onto red yet
    assert model.predict(target) is None
    succeed(Action("b5", "b1"))  # something onto the red medium square
    assert model.predict(target) == Prediction(True, None, "certified")
    assert model.evidence(target) is None  # never tried: a prediction, not evidence


def test_a_put_with_a_literal_no_success_showed_is_not_certified():
    blocks = {b.name: b for b in wide_scene(6).blocks}
    model, state, goal = OutcomeModel(max_literals=1), State.all_on_table(blocks), Goal("stack_all")
    model.record(put_features(blocks, state, Action("b2", "b1"), goal), succeeded=True, role=None, physical=True,
                 reward=-1.0, goal_reached=False)
    assert model.predict(put_features(blocks, state, Action("b1", "b2"), goal)) is None  # red moved: never seen


def test_relational_learns_both_rules_with_far_fewer_trials_than_tabular():
    scene = wide_scene(6)
    relational = run(scene, red_on_blue_or_triangle, learner="relational")
    tabular = run(scene, red_on_blue_or_triangle, learner="tabular")
    assert tabular.learner == "tabular" and relational.learner == "relational"
    assert f1(tabular.learned_rules) == 1.0
    assert f1(relational.learned_rules) == 1.0
    assert relational.final_plan_succeeded
    assert relational.physics_trials * 50 <= tabular.physics_trials  # 194 against 33,353 when written
    assert relational.predicted_puts > relational.physics_trials  # most puts answered without physics
    assert 0 < relational.physics_failures < relational.physics_trials


def test_the_seed_scene_reproduces_the_paper_under_the_relational_learner():
    result = run(SEED, on_triangle)
    assert result.learner == "relational"
    assert not result.first_plan_succeeded and result.failures[0]["action"] == "put(b3,b2)"
    assert [r.text for r in result.learned_rules if not r.is_law] == [TRIANGLE_RULE]
    assert result.final_plan_succeeded and result.final_plan[-1].startswith("put(b2,")


def test_same_seed_same_result():
    a, b = run(wide_scene(4), red_on_blue_or_triangle, seed=5), run(wide_scene(4), red_on_blue_or_triangle, seed=5)
    assert a.episode_rewards == b.episode_rewards and a.physics_trials == b.physics_trials
    assert [r.text for r in a.learned_rules if not r.is_law] == [r.text for r in b.learned_rules if not r.is_law]
    assert a.rule_history == b.rule_history


@pytest.mark.parametrize("learner", ["relational", "tabular"])
@pytest.mark.parametrize("budget", [1, 7, 25])
def test_the_physics_budget_is_honoured_to_the_put(learner, budget):
    result = run(wide_scene(5), red_on_blue_or_triangle, learner=learner, physics_budget=budget)
    assert result.physics_budget_reached and result.learning_trials == budget
    plan_puts = result.physics_trials - result.learning_trials
    assert 0 < plan_puts <= sum(len(p) for p in result.plans)  # plan executions still ran, outside it


def test_an_unreached_budget_is_reported_so():
    result = run(SEED, on_triangle, physics_budget=10_000)
    assert not result.physics_budget_reached and 0 < result.learning_trials < 10_000


def scenario_dynamics(scene):
    """A bundled scene's dynamics without MuJoCo: a put onto a block fails when the scene's hidden rules or
    physics' nothing-on-a-triangle forbid its cell (over the scene's ``[space]``)."""
    combos = combos_of(scene.space)
    forbidden = forbidden_pairs([Rule(TRIANGLE_RULE), *scene.hidden_rules], combos)
    index = {(c["color"], c["shape"], c["size"]): i for i, c in enumerate(combos)}
    return lambda moved, target: (index[moved.color, moved.shape, moved.size],
                                  index[target.color, target.shape, target.size]) in forbidden


def test_focused_exploration_reaches_the_rules_in_fewer_trials_than_epsilon_on_scale_8():
    """On the bundled 8-block scene, over seeds 0-2, focused exploration reaches the final rules' F1 after
    fewer physics trials than epsilon (2026-12-22: 19.7 against 44.3; seeds 0-5 18-38 against 27-72; with
    MuJoCo see ``benchmarks/bench_exploration.py``). Its first plan fails on red onto blue, which "nothing
    red can be moved" explains as well until a red block is put on a block that is neither blue, smaller
    nor a triangle: focused tries such a put at once, epsilon meets one by chance."""
    from tabletop.scenario import load_scene, resolve_scene_path

    scene = load_scene(resolve_scene_path("scale-8"))
    fails = scenario_dynamics(scene)
    truth = [Rule(TRIANGLE_RULE), *scene.hidden_rules]
    reached = {}
    for mode in ("focused", "epsilon"):
        trials = []
        for seed in range(3):
            result = run(scene, fails, seed=seed, exploration=mode)
            final = f1([r for r in result.learned_rules if not r.is_law], truth, scene.space)
            assert final == 1.0 and result.final_plan_succeeded, (mode, seed)
            trials.append(next(t for t, texts in result.rule_history
                               if f1([Rule(x) for x in texts], truth, scene.space) >= final))
        reached[mode] = trials
    assert np.mean(reached["focused"]) < np.mean(reached["epsilon"]), reached


@pytest.mark.parametrize("key, value", [("learner", "deep"), ("exploration", "greedy"), ("physics_budget", -1),
                                        ("physics_budget", 2.5), ("physics_budget", "10"), ("learner", 1)])
def test_bad_new_learning_values_are_refused_naming_the_key(key, value):
    from kb.errors import InputError

    with pytest.raises(InputError) as info:
        learning_config({key: value}, source="s.toml: learning")
    assert info.value.where == key and info.value.source == "s.toml: learning"


def test_every_step_physics_runs_the_tabular_learner_unless_relational_is_asked_for():
    from kb.errors import InputError

    assert learning_config({"physics": "every-step"}).learner_kind == "tabular"
    assert learning_config({}).learner_kind == "relational"
    with pytest.raises(InputError):
        learning_config({"physics": "every-step", "learner": "relational"})


RED_LARGE_ON_BLUE = Rule("-occurs(put(X,Y),I) :- block(X), block_color(X,red), block_size(X,large), "
                         "block_color(Y,blue), step(I).")


def test_the_outcome_model_reads_three_literals_only_once_a_failure_needs_them():
    # red onto blue fails only for a large red block: no pair of literals explains that failure (a small
    # red block holds on blue, a large one on green, a large green one on blue), so the model lengthens
    # its conjunctions to three and the three-literal rule is learned
    blocks = [Block("b1", "red", "square", "large"), Block("b2", "blue", "square", "large"),
              Block("b3", "red", "square", "small"), Block("b4", "green", "square", "large"),
              Block("b5", "green", "rectangle", "medium")]
    scene = Scene(blocks, Space(COLORS[:3], ("square", "rectangle"), SIZES), first_plan=(Action("b1", "b2"),))
    fails = lambda moved, target: (moved.color, moved.size, target.color) == ("red", "large", "blue")
    loop = ClosedLoop(scene, make_env=lambda bs: SymbolicEnv(bs, scene.goal, fails), config=LearningConfig(),
                      rng=np.random.default_rng(0))
    result = loop.run()
    assert loop.model.literal_bound == 3 == loop.model.max_literals
    combos = [{"color": c, "shape": s, "size": z} for c in COLORS[:3] for s in ("square", "rectangle") for z in SIZES]
    learned = [r for r in result.learned_rules if not r.is_law]
    assert forbidden_pairs(learned, combos) == forbidden_pairs([RED_LARGE_ON_BLUE], combos)
    assert result.final_plan_succeeded


def test_two_literal_rules_leave_the_model_at_two():
    loop = ClosedLoop(wide_scene(6), make_env=lambda bs: SymbolicEnv(bs, Goal("stack_all"), red_on_blue_or_triangle),
                      config=LearningConfig(), rng=np.random.default_rng(0))
    assert f1(loop.run().learned_rules) == 1.0
    assert loop.model.literal_bound == 2


def test_the_rule_history_ends_with_the_rules_adopted_after_their_trials():
    # without variations the scene cannot tell "onto green" from "onto a triangle" (its one green block is
    # the triangle): induction's reading never gets the rules right, the trials before adoption do
    result = run(wide_scene(6), red_on_blue_or_triangle, seed=0, episodes=150, variations=0)
    assert all(f1([Rule(t) for t in texts]) < f1(result.learned_rules) for _, texts in result.rule_history[:-1])
    trials, texts = result.rule_history[-1]
    executability = tuple(sorted(r.text for r in result.learned_rules if not r.is_law and r.text.startswith("-occurs")))
    assert texts == executability and f1([Rule(t) for t in texts]) == f1(result.learned_rules)
    assert result.refutation_trials > 0 and trials <= result.physics_trials
