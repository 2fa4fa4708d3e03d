"""Revising known rules (issue 15 item 5; ``learner.revision``), against symbolic dynamics (no MuJoCo).

A known rule physics contradicts leaves the KB and the learned rules take its place
(``revise_known = "physics"``, the default); a right one stays; ``never`` keeps the paper's
behaviour (known rules are facts); the physics budget bounds the tests."""

from __future__ import annotations

import numpy as np
import pytest

from kb.errors import InputError
from kb.types import Action, Attributes, Block, Cell, Goal, Rule, State
from learner import revision
from learner.config import LearningConfig, learning_config
from learner.loop import ClosedLoop
from learner.revision import Revision, Tally
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_loop import SEED, TRIANGLE_RULE, Scene, Space, on_triangle

NOTHING_ON_RED = "-occurs(put(X,Y),I) :- block(X), block_color(Y,red), step(I)."
TWO_HIGH = "-occurs(put(X,Y),I) :- block(X), holds(on(Y,Z),I), block(Z), step(I)."
SQUARE_LAW = "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,square), step(I)."
TRIANGLE_LAW = "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangle), step(I)."

# the seed scene without a first plan: under "nothing on a red block" its tower (two red blocks, one
# blue) is unreachable, so the KB proves the goal unreachable before anything runs
NO_PLAN = Scene(SEED.blocks, SEED.space)


def run(scene, fails, known=(), seed=0, **config):
    cfg = LearningConfig(**{"episodes": 120, "variations": 6, **config})
    envs = []

    def make_env(blocks):
        envs.append(SymbolicEnv(blocks, scene.goal, fails))
        return envs[-1]

    loop = ClosedLoop(scene, make_env=make_env, known_rules=[Rule(k) for k in known], config=cfg,
                      rng=np.random.default_rng(seed))
    return loop.run()


def texts(rules):
    return [r.text for r in rules]


def executability(rules):
    """The executability rules among learned rules (learned.lp has their causal laws too)."""
    return [r.text for r in rules if not r.is_law]


# --- the loop ---------------------------------------------------------------------------------


@pytest.mark.parametrize("learner", ["relational", "tabular"])
def test_a_wrong_known_rule_is_revised_and_replaced(learner):
    result = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], learner=learner)
    assert [r["rule"] for r in result.revised_rules] == [NOTHING_ON_RED]
    (revised,) = result.revised_rules
    assert revised["reason"] == revision.FORBIDDEN_SUCCEEDED
    assert "succeeded when tested in physics" in revised["evidence"]
    assert result.final_known == []
    assert executability(result.learned_rules) == [TRIANGLE_RULE]
    # learned.lp says which known rule the replacement takes the place of
    assert any(c.startswith(f"replaces the known rule {NOTHING_ON_RED}") for c in result.learned_rules[0].comments)
    assert result.goal_reachable and result.final_plan_succeeded
    assert result.final_plan[-1].startswith("put(b2,")  # the triangle on top
    assert result.first_plan == [] and not result.first_plan_succeeded  # no plan existed under the old KB


def test_a_right_known_rule_stays():
    result = run(SEED, on_triangle, known=[TRIANGLE_RULE])
    assert result.revised_rules == []
    assert texts(result.final_known) == [TRIANGLE_RULE]
    assert result.learned_rules == []  # nothing new beyond the known rule
    assert result.final_plan_succeeded
    # what testing cost: one trial per cell the rule forbids in the learning phase's scenes
    assert 0 < result.revision_trials <= result.learning_trials


def test_testing_a_right_rule_costs_one_trial_per_cell():
    """fig3-like: three red triangles, the triangle rule known. The KB proves the tower unreachable;
    the tests (one cell: red triangle onto red triangle) fail in physics, and the run ends as before."""
    scene = Scene([Block(f"b{i}", "red", "triangle") for i in (1, 2, 3)], Space(["red"], ["square", "triangle"]))
    tested = run(scene, on_triangle, known=[TRIANGLE_RULE])
    paper = run(scene, on_triangle, known=[TRIANGLE_RULE], revise_known="never")
    assert tested.revised_rules == [] and tested.goal_reachable is False and tested.final_plan is None
    assert paper.goal_reachable is False and paper.physics_trials == 0
    assert tested.physics_trials == tested.learning_trials == 1


def test_never_keeps_the_papers_behaviour():
    result = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], revise_known="never")
    assert result.revised_rules == [] and texts(result.final_known) == [NOTHING_ON_RED]
    assert result.goal_reachable is False and result.final_plan is None
    assert result.physics_trials == 0  # the KB proved the goal unreachable: nothing ran


def test_never_is_the_old_loop_trial_for_trial_when_a_right_rule_is_known():
    """With the right rule known, "never" runs as before; "physics" adds the tests and learns the same."""
    never = run(SEED, on_triangle, known=[TRIANGLE_RULE], revise_known="never")
    tested = run(SEED, on_triangle, known=[TRIANGLE_RULE])
    assert texts(never.learned_rules) == texts(tested.learned_rules) == []
    assert never.final_plan == tested.final_plan
    assert tested.physics_trials - tested.revision_trials == never.physics_trials > 0
    assert tested.episode_rewards == never.episode_rewards


def test_the_utility_rule_source_revises_nothing():
    result = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], rule_source="utility")
    assert result.revised_rules == [] and result.goal_reachable is False


@pytest.mark.parametrize("budget", [1, 2, 4])
def test_the_budget_bounds_the_tests(budget):
    result = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], physics_budget=budget)
    assert result.revision_trials <= result.learning_trials <= budget
    assert result.physics_budget_reached or result.revised_rules


def test_a_tiny_budget_leaves_the_rule_standing():
    """One trial: a success is no majority of verify_trials = 3, so the rule stands."""
    result = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], physics_budget=1)
    assert result.revised_rules == [] and result.learning_trials == 1 and result.goal_reachable is False


def test_a_wrong_rule_about_the_state_is_revised():
    """"Towers at most two high" told, but nothing falls: the tower of three is unreachable under it until
    a put onto a block that stands on a block is tested and succeeds."""
    blocks = [Block("b1", "red", "square"), Block("b2", "blue", "square"), Block("b3", "red", "rectangle")]
    scene = Scene(blocks, Space(["red", "blue"], ["square", "rectangle"]))
    result = run(scene, lambda m, t: False, known=[TWO_HIGH])
    assert [r["rule"] for r in result.revised_rules] == [TWO_HIGH]
    assert "level 2" in result.revised_rules[0]["evidence"]
    assert result.learned_rules == [] and result.final_plan_succeeded


def test_a_wrong_known_law_is_revised():
    """"A block put on a square lands on the table", told; physics only drops blocks off triangles.
    Learning puts blocks on squares, they stay: the law is dropped, the triangle rule learned."""
    result = run(SEED, on_triangle, known=[SQUARE_LAW])
    assert [r["rule"] for r in result.revised_rules] == [SQUARE_LAW]
    assert result.revised_rules[0]["reason"] == revision.LAW_MISPREDICTED
    assert result.final_known == []
    assert executability(result.learned_rules) == [TRIANGLE_RULE]
    assert result.final_plan_succeeded


def test_a_right_known_law_stays():
    result = run(SEED, on_triangle, known=[TRIANGLE_LAW])
    assert result.revised_rules == [] and texts(result.final_known) == [TRIANGLE_LAW]
    assert result.final_plan_succeeded


def test_same_seed_same_tests():
    a = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], seed=5)
    b = run(NO_PLAN, on_triangle, known=[NOTHING_ON_RED], seed=5)
    assert a.revised_rules == b.revised_rules and a.physics_trials == b.physics_trials


# --- the pure decisions -----------------------------------------------------------------------

RED_SQ, RED_TRI, BLUE_RECT = ("red", "square", "medium"), ("red", "triangle", "medium"), ("blue", "rectangle", "medium")


def tally(held, broke):
    return Tally(held=held, broke=broke)


@pytest.mark.parametrize(("held", "broke", "k", "done"), [
    (1, 0, 3, True),    # failed first, as the rule says
    (0, 1, 3, False),   # a success: verify
    (0, 2, 3, True),    # two of three succeed whatever the third does
    (1, 1, 3, False),
    (2, 1, 3, True),
    (0, 1, 1, True),    # verify_trials 1: one trial decides
    (0, 0, 3, False),
])
def test_settled(held, broke, k, done):
    assert revision.settled(tally(held, broke), k) is done


def test_a_tie_is_no_contradiction():
    rule = Rule(NOTHING_ON_RED)
    assert revision.executability_verdict(rule, {Cell(BLUE_RECT, RED_SQ): tally(1, 1)}, 2) is None
    found = revision.executability_verdict(rule, {Cell(BLUE_RECT, RED_SQ): tally(1, 2),
                                                  Cell(BLUE_RECT, RED_TRI): tally(1, 0)}, 3)
    assert found.reason == revision.FORBIDDEN_SUCCEEDED
    assert found.evidence.startswith("1 of 2 cells it forbids succeeded when tested in physics (2 of 3 trials there)")
    assert "blue rectangle medium on red square medium" in found.evidence
    assert found.as_dict() == {"rule": NOTHING_ON_RED, "reason": found.reason, "evidence": found.evidence}


def test_an_unsettled_success_does_not_revise():
    assert revision.executability_verdict(Rule(NOTHING_ON_RED), {Cell(BLUE_RECT, RED_SQ): tally(0, 1)}, 3) is None


def test_forbidden_examples_skip_what_learned_rules_forbid():
    blocks = SEED.blocks
    found = revision.forbidden_examples(Rule(NOTHING_ON_RED), [Rule(TRIANGLE_RULE)], [blocks])
    assert set(found) == {Cell(BLUE_RECT, RED_SQ), Cell(RED_TRI, RED_SQ)}  # onto b1 only: b2 is a triangle
    (example,) = found[Cell(BLUE_RECT, RED_SQ)]
    assert example == (blocks, State.all_on_table(["b1", "b2", "b3"]), Action("b3", "b1"))


def test_forbidden_examples_of_a_rule_about_the_state_carry_the_context():
    blocks = (Block("b1", "red", "square"), Block("b2", "blue", "square"), Block("b3", "red", "rectangle"))
    found = revision.forbidden_examples(Rule(TWO_HIGH), [], [blocks])
    assert found and all(c.level == 2 and c.support != "table" for c in found)


def test_trial_order_is_seeded():
    cells = [Cell(BLUE_RECT, RED_SQ), Cell(RED_TRI, RED_SQ), Cell(RED_SQ, RED_TRI)]
    a = revision.trial_order(cells, np.random.default_rng(1))
    assert a == revision.trial_order(reversed(cells), np.random.default_rng(1)) and set(a) == set(cells)


def test_replacements_are_commented():
    rev = Revision(Rule(NOTHING_ON_RED), revision.FORBIDDEN_SUCCEEDED, "...")
    s0 = State.all_on_table(["b1", "b2", "b3"])
    failed = {NOTHING_ON_RED: [(SEED.blocks, s0, Action("b3", "b2"))]}
    other = Rule("-occurs(put(X,Y),I) :- block(X), block_color(Y,blue), step(I).", origin="learned")
    learned = [Rule(TRIANGLE_RULE, origin="learned", comments=("utility -3",)), other]
    marked = revision.replacements(learned, [rev], failed)  # by the failed tests alone
    assert marked[0].comments == ("utility -3", rev.comment()) and marked[1].comments == ()
    # by the cells they share: "nothing on a triangle" forbids the red triangle's cells, as the known rule did
    combos = [Attributes("red", "triangle", "medium"), Attributes("blue", "square", "medium")]
    marked = revision.replacements(learned, [rev], {}, combos)
    assert marked[0].comments == ("utility -3", rev.comment()) and marked[1].comments == ()


def test_the_option_is_validated():
    assert LearningConfig().revise_known == "physics"
    assert learning_config({"revise_known": "never"}).revise_known == "never"
    with pytest.raises(InputError, match="revise_known"):
        learning_config({"revise_known": "sometimes"})



class TwoHighEnv(SymbolicEnv):
    """Symbolic dynamics where a block put on a block that stands on a block falls to the table."""

    def __init__(self, blocks, goal, _fails):
        super().__init__(blocks, goal, lambda moved, target: False)

    def execute(self, action):
        high = action.target != "table" and self.state.location(action.target) != "table"
        self.fails = (lambda moved, target: True) if high else (lambda moved, target: False)
        return super().execute(action)


def test_a_right_rule_about_the_state_stays_at_a_bounded_cost():
    blocks = [Block("b1", "red", "square"), Block("b2", "blue", "square"), Block("b3", "red", "rectangle"),
              Block("b4", "blue", "rectangle")]
    scene = Scene(blocks, Space(["red", "blue", "green"], ["square", "rectangle"]),
                  goal=Goal("on", relations=(("b2", "b1"), ("b4", "b3"))))
    results = {}
    for mode in ("never", "physics"):
        loop = ClosedLoop(scene, make_env=lambda b: TwoHighEnv(b, scene.goal, None), known_rules=[Rule(TWO_HIGH)],
                          config=LearningConfig(episodes=60, variations=3, revise_known=mode),
                          rng=np.random.default_rng(0))
        results[mode] = loop.run()
    tested, never = results["physics"], results["never"]
    assert tested.revised_rules == [] and texts(tested.final_known) == [TWO_HIGH]
    assert tested.final_plan_succeeded and never.final_plan_succeeded
    # the tests: at most CELLS_PER_PHASE cells in the one learning phase, one failing trial each; their
    # failures are kept from the outcome model (the rule explains them), so learning runs as before
    assert 0 < tested.revision_trials <= revision.CELLS_PER_PHASE
    assert tested.learning_trials - tested.revision_trials == never.learning_trials
    assert tested.physics_failures - tested.revision_trials == never.physics_failures


def test_tabletop_run_prints_the_revised_rules(capsys):
    from pathlib import Path

    from tabletop.cli.commands import _print_summary

    summary = {"first_plan": [], "first_plan_succeeded": False, "learned_rules": [TRIANGLE_RULE],
               "revised_rules": [{"rule": NOTHING_ON_RED, "reason": revision.FORBIDDEN_SUCCEEDED, "evidence": "..."}],
               "final_plan": ["put(b3,b1)", "put(b2,b3)"], "final_plan_succeeded": True, "goal_reachable": True,
               "rule_f1": 1.0, "physics_trials": 44, "physics_failures": 9, "episodes": 2700, "wall_time_s": 3.0,
               "learner": "relational"}
    _print_summary(summary, Path("out"))
    lines = capsys.readouterr().out.splitlines()
    assert f"revised known rule: {NOTHING_ON_RED} (a put it forbids succeeded)" in lines
    assert lines.index(f"revised known rule: {NOTHING_ON_RED} (a put it forbids succeeded)") < lines.index(
        f"learned: {TRIANGLE_RULE}")
