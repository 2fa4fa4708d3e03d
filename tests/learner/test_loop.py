"""The closed loop against symbolic dynamics (no MuJoCo): learning, induction, replanning."""

from __future__ import annotations

import numpy as np
import pytest

from kb.types import Action, Block, Goal, State
from learner.config import LearningConfig
from learner.loop import ClosedLoop
from tests.learner.symbolic_env import SymbolicEnv

TRIANGLE_RULE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."


class Space:
    def __init__(self, colors, shapes, sizes=("medium",)):
        self.colors, self.shapes, self.sizes = tuple(colors), tuple(shapes), tuple(sizes)


class Scene:
    def __init__(self, blocks, space, first_plan=None, goal=None):
        self.name = "test"
        self.blocks = tuple(blocks)
        self.initial = State.all_on_table([b.name for b in blocks])
        self.goal = goal or Goal("stack_all")
        self.space = space
        self.first_plan = first_plan


SEED = Scene([Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle")],
             Space(["red", "blue"], ["square", "rectangle", "triangle"]),
             first_plan=(Action("b3", "b2"), Action("b1", "b3")))


def run(scene, fails, seed=0, **config):
    cfg = LearningConfig(**{"episodes": 120, "variations": 6, **config})
    loop = ClosedLoop(scene, make_env=lambda blocks: SymbolicEnv(blocks, scene.goal, fails), config=cfg,
                      rng=np.random.default_rng(seed))
    return loop.run()


def on_triangle(moved, target):
    return target.shape == "triangle"


def test_seed_scene_learns_the_triangle_rule_and_replans():
    result = run(SEED, on_triangle)
    assert not result.first_plan_succeeded
    assert result.failures[0]["action"] == "put(b3,b2)"
    assert "on(b3,table)" in result.failures[0]["observed"]
    assert [r.text for r in result.learned_rules if not r.is_law] == [TRIANGLE_RULE]
    assert result.final_plan_succeeded
    assert result.final_plan[-1].startswith("put(b2,")  # the triangle goes on top
    assert result.goal_reachable


def test_three_triangles_become_unreachable():
    scene = Scene([Block(f"b{i}", "red", "triangle") for i in (1, 2, 3)], Space(["red"], ["square", "triangle"]))
    result = run(scene, on_triangle)
    assert not result.first_plan_succeeded
    assert result.goal_reachable is False
    assert result.final_plan is None


def test_relational_rule_same_color():
    scene = Scene([Block("b1", "red", "square"), Block("b2", "red", "square"), Block("b3", "blue", "square"),
                   Block("b4", "blue", "rectangle")], Space(["red", "blue"], ["square", "rectangle"]))
    result = run(scene, lambda m, t: m.color == t.color, variations=8)
    assert len([r for r in result.learned_rules if not r.is_law]) == 1
    assert "C1 = C2" in result.learned_rules[0].text
    assert result.final_plan_succeeded


def test_nothing_fails_nothing_learned():
    result = run(SEED, lambda m, t: False)
    assert result.learned_rules == []
    assert result.first_plan_succeeded and result.final_plan_succeeded


def test_learn_only_after_failure_option():
    result = run(SEED, lambda m, t: False, learn="after-failure")
    assert result.episodes == 0 and result.rounds == 0


def test_cached_needs_far_fewer_physics_trials_than_every_step():
    cached = run(SEED, on_triangle, physics="cached")
    every = run(SEED, on_triangle, physics="every-step")
    assert [r.text for r in every.learned_rules if not r.is_law] == [r.text for r in cached.learned_rules if not r.is_law] == [TRIANGLE_RULE]
    assert cached.physics_trials * 10 <= every.physics_trials


def test_same_seed_same_result():
    a, b = run(SEED, on_triangle, seed=3), run(SEED, on_triangle, seed=3)
    assert a.episode_rewards == b.episode_rewards
    assert [r.text for r in a.learned_rules if not r.is_law] == [r.text for r in b.learned_rules if not r.is_law]
    assert a.physics_trials == b.physics_trials


def test_a_solver_timeout_is_recorded_not_raised(monkeypatch):
    from kb.errors import SolveTimeout
    from kb.knowledge_base import KnowledgeBase

    def timeout(self, state, goal, max_horizon=None):
        raise SolveTimeout("clingo did not finish within 0.01 s")

    monkeypatch.setattr(KnowledgeBase, "plan", timeout)
    result = run(SEED, on_triangle)  # the first plan comes from the scenario; replanning times out
    assert not result.first_plan_succeeded
    assert result.final_plan is None and result.goal_reachable is True
    assert any("did not finish" in f for f in result.faults)
    assert [r.text for r in result.learned_rules if not r.is_law] == [TRIANGLE_RULE]  # what was learned is kept


def test_verification_repeats_a_surprising_success_and_skips_unattempted_puts():
    from learner.memory import Observed, signature
    from learner.utility import Cell

    loop = ClosedLoop(SEED, make_env=lambda b: SymbolicEnv(b, SEED.goal, on_triangle),
                      config=LearningConfig(verify_trials=3, learner="tabular"))  # the concrete memory
    s0 = SEED.initial
    # two confirmed failures onto the red triangle, strongly negative in the utility table
    by = {b.name: b for b in SEED.blocks}
    for a in (Action("b1", "b2"), Action("b3", "b2")):
        loop.memory.store(signature(SEED.blocks), s0, a, Observed(s0, -100.0, False, False))
        loop.utility.utility[Cell.of(a, by)] -= 5
    # a variation where one put onto a blue triangle "succeeded" once (a lucky balance) ...
    var = (Block("b1", "blue", "square"), Block("b2", "blue", "triangle"), Block("b3", "red", "rectangle"))
    lucky = Action("b1", "b2")
    loop.memory.store(signature(var), s0, lucky, Observed(s0.apply(lucky), -1.0, True, False))
    # ... and the same cell once recorded as not even attempted (its layout did not hold)
    covered = State.from_mapping({"b1": "table", "b2": "table", "b3": "b2"})
    loop.memory.store(signature(var), covered, lucky, Observed(covered, -100.0, False, False, physical=False))

    loop._verify_surprises()  # must not try to re-run the unattempted put

    record = loop.memory.get(signature(var), s0, lucky)
    assert record.count == 3 and record.failures == 2  # physics (here: symbolic) decided by majority
    assert loop.memory.get(signature(var), covered, lucky).count == 0


def test_a_physics_fault_is_no_evidence():
    from learner.memory import Observed, TransitionMemory

    class Faulty:
        state_after, reward, succeeded, goal_reached, fault = SEED.initial, -100.0, False, False, "mjWARN_BADQACC"

    memory = TransitionMemory()
    record = memory.store((), SEED.initial, Action("b3", "b2"), Observed.from_outcome(Faulty()))
    assert record.count == 0 and record.observed.fault == "mjWARN_BADQACC"


def test_a_rule_about_the_scenes_own_values_is_kept_when_space_leaves_them_out():
    """[space] without red: "nothing on red" still forbids something new, among the scene's own blocks."""
    scene = Scene(SEED.blocks, Space(["green", "blue"], ["square", "rectangle", "triangle"]),
                  first_plan=SEED.first_plan)
    result = run(scene, lambda moved, target: target.color == "red")
    assert [r.text for r in result.learned_rules if not r.is_law] == ["-occurs(put(X,Y),I) :- block(X), block_color(Y,red), step(I)."]
    assert not result.goal_reachable  # two red blocks and one blue: a tower of three needs a block on red


class CountingTrainer:
    """A trainer that presses nothing and counts the puts it is shown."""

    def __init__(self):
        self.seen = 0
        self.signals_given = 0

    def observe(self, transition):
        self.seen += 1
        return []

    def end_episode(self):
        return []


def test_a_trainer_watches_only_when_the_combiner_uses_feedback():
    from feedback import HumanModel, Transition, make_combiner
    from learner.transitions import FeedbackHooks

    trainers: list[CountingTrainer] = []

    def make_feedback(blocks):
        trainers.append(CountingTrainer())
        return FeedbackHooks(trainer=trainers[-1], human=HumanModel(), transition_type=Transition)

    seen = {}
    for name in ("env-only", "reward-shaping"):
        trainers.clear()
        ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle),
                   config=LearningConfig(episodes=40, variations=1), make_feedback=make_feedback,
                   combiner=make_combiner(name, {})).run()
        seen[name] = sum(t.seen for t in trainers)
    assert seen["env-only"] == 0 and seen["reward-shaping"] > 0


def test_a_learner_of_ones_own_replaces_q_learning():
    from learner.qlearning import learn_policy

    calls = []

    def my_learner(*args, **kwargs):
        calls.append(kwargs["n_blocks"])
        return learn_policy(*args, **kwargs)

    cfg = LearningConfig(episodes=120, variations=6)
    result = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle), config=cfg,
                        learn=my_learner).run()
    assert calls == [3] * 7  # the scene and its six variations
    assert [r.text for r in result.learned_rules if not r.is_law] == [TRIANGLE_RULE]


class VetoingTrainer(CountingTrainer):
    """Says "no" before every put onto a triangle (what the symbolic physics makes fail)."""

    def __init__(self, blocks):
        super().__init__()
        self.shapes = {b.name: b.shape for b in blocks}
        self.vetoed: list[Action] = []

    def advise(self, step, state, action):
        from feedback import FeedbackEvent

        if action.target != "table" and self.shapes[action.target] == "triangle":
            self.vetoed.append(action)
            self.signals_given += 1
            return FeedbackEvent(delivered_step=step, step=step, state=state, action=action, value=-1.0)
        return None


def on_triangle_by_name(blocks):
    shapes = {b.name: b.shape for b in blocks}
    return lambda moved, target: shapes[target.name] == "triangle"


def test_a_vetoed_put_runs_no_physics_and_is_never_evidence(monkeypatch):
    from feedback import HumanModel, Transition, make_combiner
    from learner import refutation
    from learner.transitions import FeedbackHooks

    # trying a learned rule before adoption runs a put it forbids on purpose, with no advice (as a known
    # rule's test does; tests/learner/test_refutation.py): off here, where only learning's puts count
    monkeypatch.setattr(refutation, "MAX_PUTS", 0)

    trainers: list[VetoingTrainer] = []
    executed: list[Action] = []

    class Watched(SymbolicEnv):
        def execute(self, action):
            if action.target != "table" and self.blocks[action.target].shape == "triangle":
                executed.append(action)
            return super().execute(action)

    def make_feedback(blocks):
        trainers.append(VetoingTrainer(blocks))
        return FeedbackHooks(trainer=trainers[-1], human=HumanModel(), transition_type=Transition)

    loop = ClosedLoop(SEED, make_env=lambda blocks: Watched(blocks, SEED.goal, on_triangle),
                      config=LearningConfig(episodes=40, variations=1, heed_advice="always"),
                      make_feedback=make_feedback, combiner=make_combiner("policy-shaping", {}))
    result = loop.run()
    vetoed = [a for t in trainers for a in t.vetoed]
    assert vetoed and result.advice_vetoes == len(vetoed)
    # every put onto a triangle that physics saw was a plan's (plans get no advice); learning made none
    plan_steps = {step for plan in result.plans for step in plan}
    assert executed and all(str(a) in plan_steps for a in executed)
    _successes, failures = loop._evidence()
    assert sum(failures.values()) == len(result.failures)  # the plans' failures are the only failing evidence


@pytest.mark.parametrize("heed", ["where-failed", "always"])
def test_a_no_stops_a_put_only_where_physics_saw_its_attributes_fail(heed):
    from feedback import HumanModel, Transition
    from learner.memory import TransitionMemory
    from learner.outcomes import OutcomeModel
    from learner.relational import RelationalSource
    from learner.transitions import FeedbackHooks, PhysicsBudget

    trainer = VetoingTrainer(SEED.blocks)
    model = OutcomeModel()
    source = RelationalSource(SymbolicEnv(SEED.blocks, SEED.goal, on_triangle), SEED.blocks, SEED.goal,
                              TransitionMemory(), model, PhysicsBudget(),
                              feedback=FeedbackHooks(trainer=trainer, human=HumanModel(), transition_type=Transition),
                              heed_advice=heed)
    heard = []
    source._deliver = lambda events, _method: heard.extend(events)  # what reaches the human model
    onto_triangle, other = Action("b3", "b2"), Action("b1", "b2")  # a blue rectangle, a red square onto it
    source.start_episode(SEED.initial)
    first = source._advice(SEED.initial, onto_triangle)
    # never seen to fail: the "no" is heard, and (where-failed) physics may try the put
    assert len(heard) == 1 and heard[0].value == -1.0
    assert (first is None) == (heed == "where-failed") and source.vetoes == (heed == "always")
    model.record(source.features(SEED.initial, onto_triangle), succeeded=False, role="table", physical=True,
                 reward=-100.0, goal_reached=False)
    source.start_episode(SEED.initial)
    again = source._advice(SEED.initial, onto_triangle)
    assert again is not None and again.vetoed and not again.physical  # seen to fail: the "no" stops it
    assert (source._advice(SEED.initial, other) is None) == (heed == "where-failed")  # other attributes


def test_the_put_a_plan_failed_at_is_a_candidate_whatever_its_utility_under_the_gated_source():
    from learner.loop import LoopResult
    from learner.utility import Cell

    def loop_for(rule_source):
        loop = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle),
                          config=LearningConfig(rule_source=rule_source), rng=np.random.default_rng(0))
        assert not loop._execute(list(SEED.first_plan), loop._kb(SEED.blocks),
                                 LoopResult(first_plan=[], first_plan_succeeded=False))
        return loop

    onto_triangle = Cell(("blue", "rectangle", "medium"), ("red", "triangle", "medium"))
    assert loop_for("gated")._plan_failure_cells() == {onto_triangle}  # the first plan's put(b3,b2)
    assert loop_for("utility")._plan_failure_cells() == set()  # Algorithm 1 as the paper writes it: its table alone


def _learning_puts_onto_triangles(adopt_rules):
    """(puts onto a triangle physics ran while the loop held the triangle rule provisionally, failed puts onto
    a triangle in all, whether it ever held the rule) of a run on a six-block scene."""
    scene = Scene([Block(f"b{i}", color, shape) for i, (color, shape) in enumerate(
                      [("red", "square"), ("red", "triangle"), ("blue", "rectangle"), ("blue", "square"),
                       ("red", "rectangle"), ("blue", "triangle")], 1)],
                  Space(["red", "blue"], ["square", "rectangle", "triangle"]))
    holder: list[ClosedLoop] = []
    seen = {"held": 0, "while_held": 0, "onto": 0}

    class Watched(SymbolicEnv):
        def execute(self, action):
            held = any(r.text == TRIANGLE_RULE for r in holder[0]._provisional)
            seen["held"] += held
            if action.target != "table" and self.blocks[action.target].shape == "triangle":
                seen["onto"] += 1
                seen["while_held"] += held
            return super().execute(action)

    loop = ClosedLoop(scene, make_env=lambda blocks: Watched(blocks, scene.goal, on_triangle),
                      config=LearningConfig(episodes=60, variations=3, adopt_rules=adopt_rules),
                      rng=np.random.default_rng(3))
    holder.append(loop)
    result = loop.run()
    assert [r.text for r in result.learned_rules if not r.is_law] == [TRIANGLE_RULE]  # learned either way
    return seen


def test_rules_induced_at_a_checkpoint_stop_the_puts_they_forbid_for_the_rest_of_the_phase():
    at_checkpoints, after_phase = (_learning_puts_onto_triangles(m) for m in ("at-checkpoints", "after-phase"))
    assert at_checkpoints["held"] > 0 and at_checkpoints["while_held"] == 0
    assert after_phase["held"] == 0  # Algorithm 1's order: nothing restricts the phase before its induction
    assert at_checkpoints["onto"] < after_phase["onto"]  # physics tried fewer doomed puts


def test_a_late_signal_about_a_put_no_longer_legal_still_finds_its_key():
    from learner.exploration import Explorer
    from learner.memory import TransitionMemory
    from learner.outcomes import OutcomeModel
    from learner.relational import RelationalSource, RelationalValues
    from learner.transitions import PhysicsBudget

    model = OutcomeModel()
    source = RelationalSource(SymbolicEnv(SEED.blocks, SEED.goal, on_triangle), SEED.blocks, SEED.goal,
                              TransitionMemory(), model, PhysicsBudget())
    legal = {"now": [Action("b3", "b2"), Action("b1", "b2"), Action("b1", "b3")]}
    values = RelationalValues(source, SEED.goal, lambda state: legal["now"], Explorer("epsilon", model), 0.5)
    before = values.feedback_key(SEED.initial, Action("b3", "b2"))
    values.update(SEED.initial, Action("b3", "b2"), -100.0)
    legal["now"] = [Action("b1", "b3")]  # a rule induced since forbids the puts onto the triangle
    assert values.feedback_key(SEED.initial, Action("b3", "b2")) == before
    assert len(values.row(SEED.initial, legal["now"])) == 1  # rows follow the legal puts of now
    values.update(SEED.initial, Action("b3", "b2"), -100.0)  # no KeyError


def test_algorithm_1_reads_the_values_of_puts_that_held_rules_forbid():
    from learner.exploration import Explorer
    from learner.memory import TransitionMemory
    from learner.outcomes import OutcomeModel
    from learner.relational import RelationalSource, RelationalValues
    from learner.transitions import PhysicsBudget

    model = OutcomeModel()
    source = RelationalSource(SymbolicEnv(SEED.blocks, SEED.goal, on_triangle), SEED.blocks, SEED.goal,
                              TransitionMemory(), model, PhysicsBudget())
    onto, other = Action("b3", "b2"), Action("b1", "b3")
    every = [onto, other]
    legal = {"now": every}

    def tables(readout):
        values = RelationalValues(source, SEED.goal, lambda state: legal["now"], Explorer("epsilon", model), 0.5,
                                  readout=readout)
        legal["now"] = every
        values.visited[SEED.initial] = None
        values.update(SEED.initial, onto, -100.0)
        values.update(SEED.initial, other, -1.0)
        legal["now"] = [other]  # a rule held since forbids the put onto the triangle
        return values.table()[SEED.initial]

    assert tables(lambda state: every) == {onto: -100.0, other: -1.0}  # the held rule keeps its evidence
    assert tables(None) == {other: -1.0}  # without a readout, the legal puts of now


def test_an_environment_that_miscounts_its_trials_is_named():
    """Its ``physics_trials`` reach summary.json: a count, or a TypeError naming the environment."""

    class Miscounting(SymbolicEnv):
        def execute(self, action):
            outcome = super().execute(action)
            self.physics_trials = -1
            return outcome

    cfg = LearningConfig(episodes=20, variations=0)
    loop = ClosedLoop(SEED, make_env=lambda blocks: Miscounting(blocks, SEED.goal, on_triangle), config=cfg,
                      rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match=r"^environment Miscounting: physics_trials must be a count .*got -1"):
        loop.run()


def test_each_scenes_episodes_are_counted_as_the_learner_ran_them():
    """A learning function of one's own may run other than ``config.episodes``: the result says where
    each scene's episodes begin (the summary's learning curve is the scenario's own scene's)."""
    from dataclasses import replace

    from learner.qlearning import learn_policy

    def short(*args, **kwargs):
        config = replace(args[4], episodes=7)
        return learn_policy(*args[:4], config, *args[5:], **kwargs)

    cfg = LearningConfig(episodes=30, variations=2)
    result = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle), config=cfg,
                        learn=short).run()
    assert result.scene_episodes == [7, 7, 7] * result.rounds
    assert len(result.episode_rewards) == len(result.episode_goals) == 7 * 3 * result.rounds
    built_in = run(SEED, on_triangle, episodes=30, variations=2)
    assert built_in.scene_episodes == [30, 30, 30] * built_in.rounds


def _q_rewritten(rewrite):
    """A learning function returning learn_policy's policy with its q rewritten."""
    from learner.qlearning import learn_policy

    def learn(*args, **kwargs):
        policy = learn_policy(*args, **kwargs)
        policy.q = rewrite(policy.q)
        return policy

    learn.__name__ = rewrite.__name__
    return learn


def text_values(q):
    return {s: {a: "x" for a in row} for s, row in q.items()}


def list_rows(q):
    return {s: [1.0] for s in q}


def tuple_keys(q):
    return {("s",): {("a",): -50.0}}


def text_actions(q):
    return {s: {str(a): v for a, v in row.items()} for s, row in q.items()}


def text_states(q):
    return {str(s): row for s, row in q.items()}


def other_blocks(q):
    return {State.all_on_table(["x", "y"]): {Action("x", "y"): 1.0, Action("y", "x"): 0.0}}


@pytest.mark.parametrize(("rewrite", "match"), [
    (text_values, r"^learner text_values returned q with the value 'x' for put\(.*\) in the state on\("),
    (list_rows, r"^learner list_rows returned q with the row \[1\.0\] \(a list, not a dict\) for the state on\("),
    (tuple_keys, (r"^learner tuple_keys returned q with the state \('s',\) \(a tuple\): expected a dict "
                  r"kb\.types\.State -> dict kb\.types\.Action -> number")),
    (text_actions, r"^learner text_actions returned q with the action 'put\(.*\)' \(a str\) in the state on\("),
    (text_states, r"^learner text_states returned q with the state 'on\(b1,table\) .*' \(a str\)"),
    (other_blocks, (r"^learner other_blocks returned q with the state on\(x,table\) on\(y,table\) \(not of the "
                    r"scene's blocks b1, b2, b3\)")),
])
def test_a_learners_q_that_algorithm_1_cannot_read_is_named(rewrite, match):
    """q (state -> put -> value) builds the utility table: entries of other types are refused, not dropped."""
    cfg = LearningConfig(episodes=10, variations=0)
    loop = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle), config=cfg,
                      learn=_q_rewritten(rewrite))
    with pytest.raises(TypeError, match=match):
        loop.run()


def _returning(episodes, rewards, calls=0):
    """A learning function returning ``episodes`` and ``rewards``, having called on_episode ``calls`` times."""
    from types import SimpleNamespace

    def learn(initial, goal, legal, source, config, rng, *, n_blocks, combiner, human, on_episode):
        for i in range(calls):
            on_episode(i, -1.0)
        return SimpleNamespace(q={}, episodes=episodes, episode_rewards=rewards)

    return learn


@pytest.mark.parametrize(("learn", "match"), [
    (_returning(3, [1.0]), (r"^learner learn returned episodes 3 and 1 episode_rewards: expected one reward per "
                           r"episode \(episodes counts the episodes it ran\)$")),
    (_returning(5, [1.0] * 300), r"^learner learn returned episodes 5 and 300 episode_rewards: expected one"),
    (_returning(2, [1.0, 2.0], calls=3), (r"^learner learn returned episodes 2 but called on_episode 3 times: "
                                         r"expected one call per episode, or none")),
])
def test_a_learners_episodes_that_disagree_are_named(learn, match):
    """episodes, episode_rewards and the calls of on_episode count the same episodes, or the learner is named."""
    loop = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle),
                      config=LearningConfig(episodes=10, variations=0), learn=learn)
    with pytest.raises(TypeError, match=match):
        loop.run()


def test_a_learner_that_cannot_take_the_loops_call_is_named_when_the_loop_is_made():
    def positional(initial, goal, legal, source, config, rng):
        raise AssertionError("never called")

    with pytest.raises(TypeError, match=r"^learner positional cannot take the loop's call learn\(initial, .*\): "
                                        r"got an unexpected keyword argument 'n_blocks'$"):
        ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle), learn=positional)
    ok = _returning(0, [])  # keywords only by name, and **kwargs, take it
    ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle), learn=ok)
    ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle),
               learn=lambda *args, **kwargs: None)


class _DictOutcome(SymbolicEnv):
    def execute(self, action):
        return dict(vars(super().execute(action)))


class _BoolOutcome(SymbolicEnv):
    def execute(self, action):
        return super().execute(action).succeeded


class _TextReward(SymbolicEnv):
    def execute(self, action):
        from dataclasses import replace

        return replace(super().execute(action), reward="bad")


class _NoState(SymbolicEnv):
    def execute(self, action):
        from dataclasses import replace

        return replace(super().execute(action), state_after=None)


class _NoReset:
    physics_trials = 0

    def __init__(self, blocks, goal, fails):
        pass

    def execute(self, action):
        raise AssertionError("never called")


class _NoTrials(SymbolicEnv):
    def __getattribute__(self, name):
        if name == "physics_trials":
            raise AttributeError(name)
        return super().__getattribute__(name)


class _ResetsToNothing(SymbolicEnv):
    def reset(self, state=None):
        super().reset(state)


@pytest.mark.parametrize(("env", "match"), [
    (_DictOutcome, (r"^environment _DictOutcome: execute\(put\(b3,b2\)\) returned a dict, \{.*, with no expected, "
                    r"state_after, succeeded, goal_reached, reward, fault: expected an outcome \(learner\.protocol")),
    (_BoolOutcome, r"^environment _BoolOutcome: execute\(put\(b3,b2\)\) returned a bool, False, with no expected"),
    (_TextReward, (r"^environment _TextReward: execute\(put\(b3,b2\)\) returned an outcome whose reward is 'bad': "
                   r"expected a finite number")),
    (_NoState, (r"^environment _NoState: execute\(put\(b3,b2\)\) returned an outcome whose state_after is None: "
                r"expected a kb\.types\.State")),
    (_NoReset, r"^environment _NoReset: has no reset \(an environment \(what make_env\(blocks\) returns\) has reset"),
    (_NoTrials, r"^environment _NoTrials: has no physics_trials \("),
    (_ResetsToNothing, (r"^environment _ResetsToNothing: reset\(on\(b1,table\) on\(b2,table\) on\(b3,table\)\) "
                        r"returned None: expected the kb\.types\.State")),
])
def test_an_environment_that_breaks_the_protocol_is_named(env, match):
    """What make_env returns and what its reset and execute return are checked where the loop takes them."""
    loop = ClosedLoop(SEED, make_env=lambda blocks: env(blocks, SEED.goal, on_triangle),
                      config=LearningConfig(episodes=5, variations=0), rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match=match):
        loop.run()


def test_a_make_env_that_cannot_take_the_blocks_is_named_when_the_loop_is_made():
    with pytest.raises(TypeError, match=r"^make_env SymbolicEnv cannot take the loop's call make_env\(blocks\) .*: "
                                        r"missing a required argument: 'goal'$"):
        ClosedLoop(SEED, make_env=SymbolicEnv)
