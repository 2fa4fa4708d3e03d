"""Uncertain outcomes in the closed loop (issue 16): success rates learned instead of majority-vote
rules, trials where uncertainty matters for the goal, replanning after an expected failure. Symbolic
dynamics with a seeded coin (no MuJoCo); ``learner.posterior`` and ``learner.uncertainty`` by hand."""

from __future__ import annotations

import numpy as np
import pytest

from kb.knowledge_base import KnowledgeBase
from kb.rules import parse_rules
from kb.types import Action, Attributes, Block, Cell, Goal, State
from learner.config import LearningConfig
from learner.evidence import context_dependent
from learner.loop import ClosedLoop
from learner.posterior import beta_std, differ, sometimes_succeeds
from learner.success_rates import Trials, learn_success_rates
from learner.uncertainty import goal_plans, goal_puts, least_certain, put_cell, spend_trials
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_loop import Scene, Space

# noisy-towers without MuJoCo: nothing rests on the triangle; a large block onto the small cylinder
# stays half of the time; the scene's first plan takes that way
BLOCKS = (Block("b1", "red", "triangle"), Block("b2", "blue", "square", "large"),
          Block("b3", "green", "cylinder", "small"))
NOISY = Scene(BLOCKS, Space(["red", "blue", "green"], ["square", "triangle", "cylinder"], ["small", "large"]),
              first_plan=(Action("b2", "b3"), Action("b1", "b2")))
RELIABLE = ["put(b3,b2)", "put(b1,b3)"]


def coin(seed: int, p_fail: float = 0.5):
    rng = np.random.default_rng(seed)

    def fails(moved: Block, target: Block) -> bool:
        if target.shape == "triangle":
            return True
        if moved.size == "large" and target.shape == "cylinder" and target.size == "small":
            return bool(rng.random() < p_fail)
        return False

    return fails


def run(scene, fails, seed=0, known=(), **config):
    cfg = LearningConfig(**{"episodes": 120, "variations": 6, **config})
    loop = ClosedLoop(scene, make_env=lambda blocks: SymbolicEnv(blocks, scene.goal, fails), config=cfg,
                      known_rules=known, rng=np.random.default_rng(seed))
    return loop.run()


# --- the posterior ------------------------------------------------------------------------------


def test_beta_std_shrinks_with_trials():
    assert beta_std(0, 0) == pytest.approx((1 / 12) ** 0.5)
    assert beta_std(7, 0) < 0.1 < beta_std(6, 0)   # a put that always works: 7 trials
    assert beta_std(12, 12) < 0.1 < beta_std(10, 10)  # one that works half of the time: about 24


def test_sometimes_succeeds_rules_out_a_put_that_never_works():
    assert not sometimes_succeeds(0, 3) and not sometimes_succeeds(1, 9)
    assert sometimes_succeeds(4, 6) and sometimes_succeeds(1, 1)


def test_contexts_differ_only_beyond_noise_when_outcomes_are_noisy():
    one, other = Cell(Attributes("red", "square"), Attributes("blue", "square"), "table", 1), None
    other = Cell(one.moved, one.target, Attributes("red", "square"), 2)
    # a coin that fell once each way in two contexts: majority says they differ, noise says nothing
    assert context_dependent({one: 1}, {other: 1})
    assert not context_dependent({one: 1}, {other: 1}, noisy=True)
    assert context_dependent({one: 3}, {other: 3}, noisy=True)  # three against three: beyond noise
    assert differ((3, 0), (0, 3)) and not differ((2, 1), (1, 2))


# --- where the trials go ------------------------------------------------------------------------


def test_goal_puts_are_the_puts_of_the_plans_within_the_length():
    kb = KnowledgeBase(BLOCKS, parse_rules("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).",
                                           source="t"))
    initial = State.all_on_table(["b1", "b2", "b3"])
    puts = goal_puts(kb.legal_actions, initial, Goal("stack_all"), 2)
    assert {str(a) for s, a in puts if s == initial} == {"put(b2,b3)", "put(b3,b2)"}
    after = {(s.location("b3"), str(a)) for s, a in puts if s != initial}
    assert after == {("b2", "put(b1,b3)"), ("table", "put(b1,b2)")}
    assert goal_puts(kb.legal_actions, initial, Goal("stack_all"), 1) == []  # no plan of one put
    assert goal_puts(kb.legal_actions, initial, Goal("stack_all"), 3, max_expanded=1) == []  # capped


def test_goal_plans_are_the_plans_of_that_length():
    kb = KnowledgeBase(BLOCKS, parse_rules("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).",
                                           source="t"))
    initial = State.all_on_table(["b1", "b2", "b3"])
    plans = goal_plans(kb.legal_actions, initial, Goal("stack_all"), 2)
    assert sorted([str(a) for a in p] for p in plans) == [["put(b2,b3)", "put(b1,b2)"], ["put(b3,b2)", "put(b1,b3)"]]
    assert len(goal_plans(kb.legal_actions, initial, Goal("stack_all"), 2, max_plans=1)) == 1
    assert goal_plans(kb.legal_actions, initial, Goal("stack_all"), 1) == []


def test_the_next_trial_goes_to_the_widest_posterior():
    initial = State.all_on_table(["b1", "b2", "b3"])
    puts = [(initial, Action("b3", "b2")), (initial, Action("b2", "b3"))]
    cell = put_cell(BLOCKS, False)
    counts = {cell(puts[0]): (9, 0), cell(puts[1]): (3, 3)}
    (put, std) = least_certain(puts, cell, counts)
    assert put == puts[1] and std == pytest.approx(beta_std(3, 3))


def test_trials_go_to_the_widest_posterior_until_every_put_is_certain():
    initial = State.all_on_table(["b1", "b2", "b3"])
    sure, coin_put, broken = ((initial, Action("b3", "b2")), (initial, Action("b2", "b3")),
                              (initial, Action("b1", "b3")))
    cell = put_cell(BLOCKS, False)
    made = []

    def attempt(put):
        if put == broken:
            return None  # its layout does not hold: dropped, no trial
        made.append(put)
        return True, put == sure or len(made) % 2 == 0

    n = spend_trials([sure, coin_put, broken], cell, {cell(sure): (5, 0)}, 100, attempt)
    assert n == len(made) and broken not in made
    assert made.count(sure) == 2  # 5 earlier successes: 7 make its std fall below 0.1
    assert 20 <= made.count(coin_put) <= 26  # half of the time: about 24
    assert spend_trials([coin_put], cell, {}, 3, attempt) == 3  # the limit
    assert spend_trials([coin_put], cell, {}, 3, attempt, more=lambda: False) == 0  # the budget
    made.clear()  # a tighter target (``LearningConfig.rate_std``): half-reliable, 98 to fall below 0.05
    assert 90 <= spend_trials([coin_put], cell, {}, 500, attempt, target_std=0.05) <= 106


def test_rate_rules_are_consistent_with_the_pooled_cells_they_cover():
    """One uncertain cell, and many cells of the same moved colour that always worked (3 trials each,
    too few to block alone): "the moved block is blue" would cover them all; pooled, they refuse it."""
    blue = Attributes("blue", "square", "large")
    cyl = Attributes("green", "cylinder", "small")
    trials = [Trials(Cell(blue, cyl), 10, 10)]
    trials += [Trials(Cell(Attributes("blue", s, z), t), 3, 0) for s in ("square", "cylinder")
               for z in ("small", "large") for t in (Attributes("red", "square", "small"),
                                                     Attributes("red", "square", "large"))]
    trials += [Trials(Cell(Attributes("red", "square", "small"), cyl), 20, 0)]  # blocks every literal of Y alone
    blue_only = "p_success(put(X,Y),{},I) :- block(X), block(Y), block_color(X,blue), step(I)."
    rules = learn_success_rates(trials, state=False)
    assert rules and not any(r.text == blue_only.format(r.text.split(",")[2]) for r in rules)
    for rule in rules:  # pooled over every observed cell it covers, its rate is the uncertain cell's
        assert 40 <= int(rule.text.split(",")[2]) <= 60


# --- the loop -----------------------------------------------------------------------------------


def test_success_rates_learn_the_uncertain_put_and_take_the_reliable_way():
    result = run(NOISY, coin(1), success_rates="on")
    assert result.success_rates and result.rate_trials > 0
    assert result.final_plan == RELIABLE and result.final_plan_succeeded
    kb = KnowledgeBase(BLOCKS, result.learned_rules)
    initial = State.all_on_table(["b1", "b2", "b3"])
    assert Action("b2", "b3") in kb.legal_actions(initial)  # no rule forbids a put that works half the time
    assert 20 <= kb.success_rate(initial, Action("b2", "b3")) <= 80
    assert kb.success_rate(initial, Action("b3", "b2")) == 100


def test_majority_vote_reads_the_same_coin_as_allowed_or_forbidden():
    result = run(NOISY, coin(1), success_rates="off")
    assert not result.success_rates and result.rate_trials == 0 and result.replans == 0
    assert not any(r.text.startswith("p_success") for r in result.learned_rules)


def test_an_expected_failure_is_met_by_replanning_from_the_observed_state():
    """The KB knows the put works half of the time; the first attempt falls, the robot replans from
    where the block landed and puts it again, within the same execution."""
    blocks = (Block("b1", "red", "square", "large"), Block("b2", "green", "cylinder", "small"))
    scene = Scene(blocks, Space(["red", "green"], ["square", "cylinder"], ["small", "large"]),
                  goal=Goal("on", relations=(("b1", "b2"),)))

    def fails_first():
        attempts = []

        def fails(moved, target):
            attempts.append(moved.name)
            return len(attempts) == 1

        return fails

    known = parse_rules("p_success(put(X,Y),50,I) :- block(X), block_shape(Y,cylinder), step(I).", source="t")
    result = run(scene, fails_first(), known=known, success_rates="on", learn="after-failure")
    assert result.first_plan_succeeded and result.replans == 1
    assert [f["action"] for f in result.failures] == ["put(b1,b2)"]
    off = run(scene, fails_first(), known=known, success_rates="off", learn="after-failure")
    assert not off.first_plan_succeeded and off.replans == 0
