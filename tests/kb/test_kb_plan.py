"""Shortest plans (KnowledgeBase.plan) against a breadth-first search written here."""

from __future__ import annotations

import time

import clingo
import numpy as np
import pytest

from kb.bounds import moves_lower_bound
from kb.errors import SolveTimeout
from kb.knowledge_base import KnowledgeBase
from kb.rules import parse_rules, rule_shape
from kb.solving import solve_within
from kb.types import TABLE, Action, Block, Goal, State
from tabletop.scenario import load_scene, resolve_scene_path
from tests.kb.blocksworld import fewest_puts, random_state, replay, shortest_horizon
from tests.kb.rulebook import (
    BIGGER_ON_SMALLER,
    EARLY_TABLE,
    OFF_BLUE,
    RED_OFF_TABLE,
    TRIANGLE,
    allowed_by,
    random_blocks,
    rules,
)


def cubes(*names: str) -> list[Block]:
    return [Block(n, "red", "square") for n in names]


def test_sussman_anomaly_needs_three_steps():
    kb = KnowledgeBase(cubes("a", "b", "c"))
    start = State.from_mapping({"a": TABLE, "b": TABLE, "c": "a"})  # c on a, b alone
    goal = Goal("on", relations=(("a", "b"), ("b", "c")))  # a on b on c
    result = kb.plan(start, goal)
    assert result.reachable and result.horizon == 3
    assert result.actions == (Action("c", TABLE), Action("b", "c"), Action("a", "b"))
    assert goal.satisfied(replay(start, result.actions))


def random_goal(names: list[str], rng: np.random.Generator) -> Goal:
    target = random_state(names, rng)
    kind = ("full", "partial", "tower", "stack_all")[int(rng.integers(0, 4))]
    if kind == "full":
        return Goal("on", relations=target.on)
    if kind == "partial":
        keep = [p for p in target.on if rng.random() < 0.5] or [target.on[0]]
        return Goal("on", relations=tuple(keep))
    if kind == "tower":
        order = [str(b) for b in rng.permutation(names)][: int(rng.integers(1, len(names) + 1))]
        return Goal("tower", blocks=tuple(order))
    return Goal("stack_all")


@pytest.mark.parametrize("texts", [(), (TRIANGLE,), (TRIANGLE, BIGGER_ON_SMALLER), (OFF_BLUE,), (RED_OFF_TABLE,)],
                         ids=["no-rules", "triangle", "triangle+size", "state-dependent", "no-red-to-table"])
def test_plans_are_optimal_on_random_instances_up_to_six_blocks(texts):
    rng = np.random.default_rng(2024)
    checked = unreachable = 0
    for n in (1, 2, 3, 4, 5, 6):
        for _ in range(6 if n < 6 else 8):
            blocks = random_blocks(n, rng)
            names = [b.name for b in blocks]
            kb = KnowledgeBase(blocks, rules(*texts), time_limit_s=60)
            allowed = allowed_by(texts, blocks)
            for _ in range(3):
                start, goal = random_state(names, rng), random_goal(names, rng)
                result = kb.plan(start, goal)
                best = shortest_horizon(start, goal, 4 * n, allowed)  # beyond the KB's bound of 2n
                if best is None or best > 2 * n:
                    assert not result.reachable and result.horizon == 2 * n and result.actions == ()
                    assert best is None or not result.complete  # "unreachable" is claimed only when true
                    unreachable += 1
                    continue
                assert result.reachable and result.horizon == best == len(result.actions), (texts, start, goal)
                end = replay(start, result.actions, allowed)
                assert end is not None and goal.satisfied(end)
                assert moves_lower_bound(start, kb._goal_atoms(goal)[0], goal.kind == "stack_all") <= best
                checked += 1
    assert checked >= 60
    if texts == (TRIANGLE,):
        assert unreachable > 0  # some instances need a block on a triangle


def test_step_dependent_rule_plans_with_idle_steps():
    blocks = cubes("a", "b", "c")
    kb = KnowledgeBase(blocks, rules(EARLY_TABLE))
    start = State.from_mapping({"a": TABLE, "b": "a", "c": "b"})
    goal = Goal("on", relations=(("c", TABLE),))
    allowed = allowed_by((EARLY_TABLE,), blocks)
    result = kb.plan(start, goal)
    assert result.reachable and result.horizon == shortest_horizon(start, goal, 6, allowed) == 3
    assert result.actions == (Action("c", TABLE),)  # two idle steps first: no put onto the table before step 2


def test_a_plan_that_must_wait_has_no_idle_puts():
    """Among the shortest plans under a rule that reads the step, one with the fewest puts: the steps
    spent waiting for the rule to lift hold no harmless but useless puts (such as c onto a, then back)."""
    blocks = cubes("a", "b", "c", "d")
    kb = KnowledgeBase(blocks, rules(EARLY_TABLE))
    start = State.from_mapping({"a": TABLE, "b": TABLE, "c": "b", "d": TABLE})
    result = kb.plan(start, Goal("on", relations=(("c", TABLE),)))
    assert result.reachable and result.horizon == 3 and result.actions == (Action("c", TABLE),)
    rng = np.random.default_rng(11)
    names = ["a", "b", "c", "d", "e"]
    allowed = allowed_by((EARLY_TABLE,), cubes(*names))
    kb = KnowledgeBase(cubes(*names), rules(EARLY_TABLE))
    for _ in range(25):
        start, goal = random_state(names, rng), random_goal(names, rng)
        result = kb.plan(start, goal)
        assert result.reachable and result.horizon == shortest_horizon(start, goal, 12, allowed)
        assert len(result.actions) == fewest_puts(start, goal, result.horizon, allowed), (start, goal)
        assert goal.satisfied(replay(start, result.actions))


def test_seed_scene_with_nothing_on_a_triangle_puts_the_triangle_on_top():
    scene = load_scene(resolve_scene_path("seed-triangle"))
    kb = KnowledgeBase(scene.blocks, rules(TRIANGLE))
    result = kb.plan(scene.initial, scene.goal)
    assert result.reachable and result.horizon == 2
    end = replay(scene.initial, result.actions)
    assert scene.goal.satisfied(end)
    assert end.towers()[0][-1] == "b2"  # the red triangle is the top block
    assert all(a.target != "b2" for a in result.actions)
    without = KnowledgeBase(scene.blocks).plan(scene.initial, scene.goal)
    assert without.reachable and without.horizon == 2


def test_three_triangles_with_the_rule_are_unreachable():
    blocks = [Block(f"t{i}", "red", "triangle") for i in (1, 2, 3)]
    start = State.all_on_table(["t1", "t2", "t3"])
    result = KnowledgeBase(blocks, rules(TRIANGLE)).plan(start, Goal("stack_all"))
    assert not result.reachable and result.actions == () and result.horizon == 6
    assert KnowledgeBase(blocks).plan(start, Goal("stack_all")).horizon == 2


def test_the_three_goal_forms():
    kb = KnowledgeBase(cubes("a", "b", "c", "d"))
    start = State.from_mapping({"a": TABLE, "b": "a", "c": TABLE, "d": "c"})
    on = kb.plan(start, Goal("on", relations=(("a", "d"),)))
    assert on.horizon == 2 and on.actions[-1] == Action("a", "d")
    tower = kb.plan(start, Goal("tower", blocks=("d", "c", "b", "a")))
    assert tower.horizon == 4  # every block moves once
    assert Goal("tower", blocks=("d", "c", "b", "a")).satisfied(replay(start, tower.actions))
    stack = kb.plan(start, Goal("stack_all"))
    assert stack.horizon == 2 and len(replay(start, stack.actions).towers()) == 1


def test_a_state_at_the_goal_has_horizon_zero_and_a_small_bound_is_respected():
    kb = KnowledgeBase(cubes("a", "b", "c"))
    start = State.from_mapping({"a": TABLE, "b": "a", "c": "b"})
    stacked = kb.plan(start, Goal("stack_all"))
    assert stacked.reachable and stacked.horizon == 0 and stacked.actions == ()
    at_goal = kb.plan(start, Goal("tower", blocks=("a", "b", "c")))
    assert at_goal.reachable and at_goal.horizon == 0 and at_goal.actions == ()
    reverse = Goal("tower", blocks=("c", "b", "a"))
    assert kb.plan(start, reverse).horizon == 3
    short = kb.plan(start, reverse, max_horizon=2)
    assert not short.reachable and short.horizon == 2


def test_plans_survive_a_save_and_load_round_trip(tmp_path):
    rng = np.random.default_rng(5)
    blocks = random_blocks(5, rng)
    names = [b.name for b in blocks]
    kb = KnowledgeBase(blocks, rules(TRIANGLE, BIGGER_ON_SMALLER))
    path = tmp_path / "kb.lp"
    kb.save(path)
    again = KnowledgeBase(blocks)
    again.load(path)
    assert [r.text for r in again.rules] == [r.text for r in kb.rules]
    for _ in range(8):
        start, goal = random_state(names, rng), random_goal(names, rng)
        a, b = kb.plan(start, goal), again.plan(start, goal)
        assert (a.actions, a.reachable, a.horizon) == (b.actions, b.reachable, b.horizon)


def test_consecutive_plans_with_other_goals_are_independent():
    kb = KnowledgeBase(cubes("a", "b", "c", "d"))
    start = State.all_on_table(["a", "b", "c", "d"])
    long = kb.plan(start, Goal("tower", blocks=("a", "b", "c", "d")))
    assert long.horizon == 3
    # a later, shorter query, and a goal of another form, are not affected by the first
    assert kb.plan(start, Goal("on", relations=(("b", "a"),))).actions == (Action("b", "a"),)
    assert kb.plan(start, Goal("stack_all")).horizon == 3


def hard_instance() -> tuple[KnowledgeBase, State, Goal]:
    rng = np.random.default_rng(3)
    names = [f"b{i}" for i in range(1, 15)]
    blocks = [Block(n, "red", "square") for n in names]
    start, goal = random_state(names, rng), random_state(names, rng)
    return KnowledgeBase(blocks, time_limit_s=0.02), start, Goal("on", relations=goal.on)


def test_time_limit_raises_solve_timeout_and_the_kb_stays_usable():
    kb, start, goal = hard_instance()
    with pytest.raises(SolveTimeout, match="time limit"):
        kb.plan(start, goal)
    kb.time_limit_s = 60.0
    result = kb.plan(start, Goal("on", relations=(("b1", TABLE),)))
    assert result.reachable


def test_solve_within_cancels_a_hard_search():
    # 11 pigeons in 10 holes: hopeless for CDCL within a fraction of a second
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], "p(1..11). h(1..10). 1 { in(P,H) : h(H) } 1 :- p(P). :- h(H), 2 { in(P,H) : p(P) }.")
    ctl.ground([("base", [])])
    with pytest.raises(SolveTimeout, match="cancelled"):
        solve_within(ctl, time.perf_counter() + 0.2, "pigeons")


def test_a_time_limit_during_the_fewest_puts_proof_keeps_the_shortest_plan_found(monkeypatch):
    """The limit runs out after a model at the shortest horizon: that plan is returned, not an error."""
    from kb import planner

    def cut_after_a_model(ctl, deadline, what, on_model=None):
        result = solve_within(ctl, deadline, what, on_model=on_model)
        if result.satisfiable:
            raise SolveTimeout(f"{what}: no answer within the time limit; the search was cancelled")
        return result

    monkeypatch.setattr(planner, "solve_within", cut_after_a_model)
    kb = KnowledgeBase(cubes("a", "b", "c", "d"), rules(EARLY_TABLE))
    start = State.from_mapping({"a": TABLE, "b": TABLE, "c": "b", "d": TABLE})
    result = kb.plan(start, Goal("on", relations=(("c", TABLE),)))
    assert result.reachable and result.horizon == 3 and Action("c", TABLE) in result.actions


def test_step_dependent_rules_wait_and_do_not_claim_unreachable():
    """With a rule that forbids every put before step 5, the plan waits; no claim is a proof."""
    blocks = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
    wait = parse_rules("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), I < 5.", source="test")
    result = KnowledgeBase(blocks, wait).plan(State.all_on_table(["b1", "b2", "b3"]), Goal("stack_all"))
    assert result.reachable and len(result.actions) == 2 and result.horizon == 7
    capped = KnowledgeBase(blocks).plan(State.all_on_table(["b1", "b2", "b3"]), Goal("stack_all"), max_horizon=1)
    assert not capped.reachable and not capped.complete and not capped.unreachable
    # a negative number can be a step to wait for too: -I > -5 is I < 5
    negated = parse_rules("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), -I > -5.", source="test")
    result = KnowledgeBase(blocks, negated).plan(State.all_on_table(["b1", "b2", "b3"]), Goal("stack_all"))
    assert result.reachable and len(result.actions) == 2 and result.horizon == 7
    shifted = parse_rules("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), I+2 < 7.", source="test")
    result = KnowledgeBase(blocks, shifted).plan(State.all_on_table(["b1", "b2", "b3"]), Goal("stack_all"))
    assert result.reachable and len(result.actions) == 2 and result.horizon == 7


def test_a_comparison_true_at_every_step_asks_for_no_waiting():
    """``I > -1000`` holds from step 0 on: the rule forbids every put at every step, so the search ends
    at twice the blocks (it used to pad the horizon to 1,000 steps and end in the time limit)."""
    blocks = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
    never = parse_rules("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), I > -1000.", source="test")
    result = KnowledgeBase(blocks, never).plan(State.all_on_table(["b1", "b2", "b3"]), Goal("stack_all"))
    assert not result.reachable and not result.complete and result.horizon == 6


@pytest.mark.parametrize(("body", "waits"), [
    ("I < 8", 9), ("I <= 8", 9), ("-I > -8", 9), ("-I >= -8", 9), ("I+2 > 5", 4), ("I+2 <= 7", 6),
    ("2 < I+3 < 9", 7), ("0 <= I <= 5", 6), ("I <= 8-I", 5), ("I > -1000", 0), ("I != 5", 6), ("I = 3", 4),
    ("holds(on(X,Y),I-4)", 4), ("holds(on(X,Y),J), I > J+2, J > 1", 2),
])
def test_waiting_steps_of_a_rule(body, waits):
    """From that step on, a comparison of the step with integers keeps its truth (checked over steps
    0-60 by clingo itself); other integers count by their size."""
    rule, = parse_rules(f"-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), {body}.", source="test")
    assert rule_shape(rule).waits == waits
    comparisons = [c for c in body.split(", ") if "holds" not in c and "J" not in c]
    if comparisons:
        program = f"step(0..60). t(I) :- step(I), {', '.join(comparisons)}."
        control = clingo.Control()
        control.add("base", [], program)
        control.ground([("base", [])])
        true_at = {atom.symbol.arguments[0].number for atom in control.symbolic_atoms.by_signature("t", 1)}
        changes = [i for i in range(60) if (i in true_at) != (i + 1 in true_at)]
        assert all(i + 1 <= waits for i in changes)  # the last change is within the wait
        assert not changes or waits <= changes[-1] + 2  # ... and at most one step late


def test_a_rule_that_forbids_puts_onto_the_table_needs_the_search_for_a_proof():
    """Clearing the table is what makes 2 x blocks a complete bound; a rule that forbids a table put
    leaves plans that need more steps, so an empty search within the bound proves nothing. On up to
    kb.limits.SEARCH_BLOCKS blocks the search over every state the puts reach decides instead."""
    blocks = [Block("a", "red", "square"), Block("b", "blue", "square")]
    no_table = "-occurs(put(X,Y),I) :- block_color(X,red), loc(Y), not block(Y), step(I)."
    kb = KnowledgeBase(blocks, rules(no_table))
    start = State.from_mapping({"a": "b", "b": TABLE})
    result = kb.plan(start, Goal("on", relations=(("b", "a"),)))
    assert not result.reachable and result.complete  # a cannot leave b: the search proves it
    within = kb.plan(start, Goal("on", relations=(("b", "a"),)), max_horizon=2)
    assert not within.reachable and within.complete  # unreachable at any horizon, so within 2 too
    plain = KnowledgeBase(blocks, rules(TRIANGLE)).plan(start, Goal("on", relations=(("b", "a"),)))
    assert plain.reachable and plain.complete


def test_the_search_plans_a_goal_further_than_the_default_bound(monkeypatch):
    """Where rules read the state, a plan may need more than the default bound's steps; the search over
    every state finds how many, and the plan is made at that horizon (the bound here cut to 1)."""
    from kb import knowledge_base

    blocks = cubes("a", "b", "c")
    kb = KnowledgeBase(blocks, rules(OFF_BLUE))
    start, goal = State.all_on_table(["a", "b", "c"]), Goal("tower", blocks=("a", "b", "c"))
    full = kb.plan(start, goal)
    assert full.reachable and full.horizon == 2
    monkeypatch.setattr(knowledge_base, "default_bound", lambda blocks, rules: 1)
    cut = kb.plan(start, goal)
    assert cut.reachable and cut.actions == full.actions and cut.horizon == 2
    assert not kb.plan(start, goal, max_horizon=1).reachable  # a horizon asked for is kept


def test_a_rule_that_reads_the_start_state_is_not_searched():
    """``holds(F,0)`` is where the plan began, not the state a put is made in: the search, which judges
    every state it reaches as a start, would decide another problem (here it claimed a goal unreachable
    within 2 steps that a plan of 3 reaches), so it is left out and no proof is claimed."""
    started_on_table = "-occurs(put(X,Y),I) :- block(X), block(Y), holds(on(X,table),0), step(I)."
    kb = KnowledgeBase(cubes("a", "b", "c"), rules(started_on_table))
    start, goal = State.from_mapping({"a": "b", "b": "c", "c": TABLE}), Goal("on", relations=(("a", "c"),))
    capped = kb.plan(start, goal, max_horizon=2)
    assert not capped.reachable and not capped.complete
    assert kb.plan(start, goal, max_horizon=3).actions == (Action("a", TABLE), Action("b", TABLE), Action("a", "c"))
    assert rule_shape(rules(started_on_table)[0]).reads_start


TWO_HIGH_ONLY = "-occurs(put(X,Y),I) :- block(X), holds(on(Y,Z),I), block(Z), step(I)."


def test_a_search_cut_by_its_deadline_decides_nothing():
    blocks = [Block(n, "red", "square") for n in ("a", "b", "c")]
    kb = KnowledgeBase(blocks, parse_rules(TWO_HIGH_ONLY, source="t"))
    start = State.all_on_table(["a", "b", "c"])
    goal = Goal("tower", blocks=("a", "b", "c"))
    assert kb._search(start, goal, time.perf_counter() + 60) == (True, None)  # towers at most two high
    assert kb._search(start, Goal("tower", blocks=("a", "b")), time.perf_counter() + 60) == (True, 1)
    assert kb._search(start, goal, time.perf_counter() - 1) == (False, None)  # no time: no proof
