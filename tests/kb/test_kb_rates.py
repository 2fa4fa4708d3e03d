"""Outcome probabilities (CONTRACT section 2d): the rule form, KnowledgeBase.success_rate, and planning
for reliability (the most reliable plan within the slack), checked against an exhaustive search."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kb.knowledge_base import KnowledgeBase, rate_weight
from kb.rule_kinds import (
    dormant,
    executability_parts,
    is_law,
    is_rate,
    rate_of,
    rate_parts,
    split_laws,
    split_rules,
)
from kb.rules import format_rules, ground_estimate, load_rule_file, parse_rules, rule_shape, save_rule_file
from kb.transitions import TransitionJudge
from kb.types import TABLE, Action, Block, Goal, Rule, State
from tests.kb.blocksworld import random_state
from tests.kb.rulebook import TRIANGLE, one, refuse

CYLINDER = ("p_success(put(X,Y),40,I) :- block(X), block_shape(Y,cylinder), block_size(Y,small), step(I).")
TO_BLUE = "p_success(put(X,Y),40,I) :- block(X), block_color(Y,blue), step(I)."
MOVE_BLUE = "p_success(put(X,Y),40,I) :- block_color(X,blue), loc(Y), step(I)."
TO_TABLE = "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block(X), block_shape(Y,triangle), step(I)."


# --- the form -----------------------------------------------------------------------------------


@pytest.mark.parametrize("text, rate", [
    (CYLINDER, 40),  # the contract's example
    (TO_BLUE, 40),
    ("p_success(put(X,Y),0,I) :- block(X), block(Y), step(I).", 0),
    ("p_success(put(X,Y),100,I) :- block(X), block(Y), step(I).", 100),
    ("p_success(put(X,table),75,I) :- block(X), block_shape(X,ball), step(I).", 75),  # onto the table
    ("p_success(put(X,Y),55,I) :- block(X), holds(on(Y,Z),I), block(Z), block_color(Z,red), step(I).", 55),
    ("p_success(put(X,Y),60,I) :- block(X), block(Y), block_size(X,Z1), block_size(Y,Z2), smaller(Z2,Z1), step(I).",
     60),
    ("p_success(put(X,Y),30,I) :- block(X), loc(Y), not block(Y), step(I), I < 3.", 30),
    ("p_success( put(X, Y), 40, I ) :-\n    block(X),\n    block_shape(Y, cylinder), step(I).", 40),
])
def test_outcome_probabilities_are_accepted(text, rate):
    (rule,) = parse_rules(text, source="f.lp", origin="learned")
    assert rule.is_p_success and is_rate(rule) and rule_shape(rule).rate
    assert not rule.is_law and not is_law(rule) and not rule_shape(rule).law
    assert rate_of(rule) == rate and rate_parts(rule)[3] == rate
    assert executability_parts(rule) is None and rule.origin == "learned"


def test_the_shape_of_a_rate_reads_its_body_as_an_executability_rule_would():
    assert rule_shape(one(TO_BLUE)).state_independent and not rule_shape(one(TO_BLUE)).reads_step
    state = one("p_success(put(X,Y),55,I) :- block(X), holds(on(Y,Z),I), block(Z), step(I).")
    assert not rule_shape(state).state_independent and not rule_shape(state).reads_step
    assert rule_shape(one("p_success(put(X,Y),30,I) :- block(X), loc(Y), step(I), I < 3.")).reads_step
    assert rate_parts(one(TO_BLUE)) == ("X", "Y", "I", 40, ("block(X)", "block_color(Y,blue)", "step(I)"))


@pytest.mark.parametrize("text, fragment", [
    ("p_success(put(X,Y),101,I) :- block(X), block(Y), step(I).", "an integer 0..100; found 101"),
    ("p_success(put(X,Y),-5,I) :- block(X), block(Y), step(I).", "an integer 0..100"),
    ("p_success(put(X,Y),P,I) :- block(X), block(Y), step(I), P = 40.", "an integer 0..100; found P"),
    ("p_success(put(X,Y),0.4,I) :- block(X), block(Y), step(I).", ""),  # clingo's syntax error
    ("p_success(put(X,Y),\"40\",I) :- block(X), block(Y), step(I).", "an integer 0..100"),
    ("p_success(put(X,Y),40,0) :- block(X), block(Y).", "the step in the head must be a variable"),
    ("p_success(put(X,Y),40) :- block(X), block(Y), step(I).", "p_success(put(X,Y),P,I) with P in 0..100"),
    ("p_success(move(X,Y),40,I) :- block(X), block(Y), step(I).", "the action in the head must be put(X,Y)"),
    ("p_success(put(X,Y),40,I) :- block(X), step(I).", "unsafe variable Y"),
    ("p_success(put(X,Y),40,I) :- block(X), block(Y), step(I), occurs(put(X,Y),I).", "occurs/2 may only appear"),
    ("p_success(put(X,Y),40,I) :- block(X), block_shape(Y,cylindre), step(I).", "cylindre is not a shape"),
    ("p_success(put(X,Y),40,I) :- block(X), block(Y), step(I), p_success(put(Y,X),30,I).",
     "p_success/3 is not in the vocabulary"),
    ("p_success(put(X,Y),40,I) :- block(X), block(Y), step(I), @f(X) = 1.", "external function"),
    ("not p_success(put(X,Y),40,I) :- block(X), block(Y), step(I).", "cannot be negated"),
    ("-p_success(put(X,Y),40,I) :- block(X), block(Y), step(I).", "or as an outcome probability"),
    ("{ p_success(put(X,Y),40,I) } :- block(X), block(Y), step(I).", "choice"),
    ("p_success(put(X,Y),40,I) :- block(X), block(Y), step(I), 1 { block(Z) }.", "aggregates"),
    ("p_success(put(X,Y),40..50,I) :- block(X), block(Y), step(I).", "an integer 0..100; found (40..50)"),
    ("p_success(put(X,Y),40;50,I) :- block(X), block(Y), step(I).", ""),
])
def test_malformed_rates_are_refused_with_one_line(text, fragment):
    err = refuse(text)
    assert fragment in err.message, err.message
    assert err.where == "line 1" and "\n" not in err.line() and err.line().startswith("f.lp: line 1: ")


def test_directives_and_bounds_hold_for_rates():
    err = refuse(f"{TO_BLUE}\n#include \"/etc/passwd\".\n")
    assert err.where == "line 2" and "#include is not allowed" in err.message and "outcome probabilities" in err.message
    assert "#count is not allowed" in refuse(
        "p_success(put(X,Y),40,I) :- block(X), block(Y), step(I), #count { Z : block(Z) } > 2.").message
    big = refuse("p_success(put(X,Y),1000000000000000000000000000000,I) :- block(X), block(Y), step(I).")
    assert "out of range" in big.message  # not clingo's wrapped-around number
    assert "non-ASCII" in refuse("p_success(put(X,Y),40,I) :- block(X), block_color(X,r\u00e9d), step(I).").message
    many = " ".join(f"X{k} = {k}," for k in range(40))
    assert "variables" in refuse(f"p_success(put(X,Y),40,I) :- block(X), block(Y), {many} step(I).").message
    err = refuse(f"{TRIANGLE}\np_success(put(X,Y),40,I) :- block(X), not block_color(Z,red), step(I).")
    assert err.where == "line 2" and "unsafe variable" in err.message


def test_rate_files_round_trip_and_split(tmp_path):
    path = tmp_path / "learned.lp"
    rules = [Rule(TRIANGLE, origin="learned", comments=("learned in round 1",)),
             Rule(TO_TABLE, origin="learned", comments=("causal law",)),
             Rule(TO_BLUE, origin="learned", comments=("success rate 40 %", "trials 10: 4 successes"))]
    save_rule_file(path, rules)
    text = path.read_text()
    assert "% trials 10: 4 successes\n" + TO_BLUE in text
    loaded = load_rule_file(path)
    assert [r.text for r in loaded] == [TRIANGLE, TO_TABLE, TO_BLUE] and format_rules(loaded) == text
    assert loaded[2].comments == rules[2].comments
    assert [[r.text for r in part] for part in split_rules(loaded)] == [[TRIANGLE], [TO_TABLE], [TO_BLUE]]
    assert [[r.text for r in part] for part in split_laws(loaded)] == [[TRIANGLE], [TO_TABLE]]
    assert not dormant(loaded[1], [loaded[2]])  # a rate forbids nothing
    with pytest.raises(ValueError):
        rate_of(loaded[0])


def test_ground_estimate_of_a_rate_is_that_of_its_body():
    rule = one("-occurs(put(X,Y),I) :- block(X), block_color(Y,blue), step(I).")
    assert ground_estimate(one(TO_BLUE), 8, 17) == ground_estimate(rule, 8, 17)


# --- success_rate -------------------------------------------------------------------------------

BLOCKS = (Block("a", "red", "square"), Block("b", "blue", "square"), Block("c", "green", "cylinder", "small"),
          Block("d", "blue", "cylinder", "small"))
NAMES = [b.name for b in BLOCKS]


def test_success_rate_is_the_lowest_rate_that_applies_and_100_without_one():
    rules = [one(CYLINDER), one(TO_BLUE), one("p_success(put(X,Y),70,I) :- block(X), block_shape(Y,cylinder), "
                                              "holds(on(Y,table),I), step(I).")]
    kb = KnowledgeBase(BLOCKS, rules)
    table = State.all_on_table(NAMES)
    assert kb.success_rate(table, Action("a", "b")) == 40   # blue target
    assert kb.success_rate(table, Action("a", "c")) == 40   # small cylinder (and 70 on the table)
    assert kb.success_rate(table, Action("a", "d")) == 40   # all three apply: the lowest
    assert kb.success_rate(table, Action("c", "a")) == 100  # none applies
    assert kb.success_rate(table, Action("a", TABLE)) == 100
    stacked = State.from_mapping({"a": "table", "b": "table", "c": "a", "d": "table"})
    assert kb.success_rate(stacked, Action("b", "c")) == 40  # c no longer on the table: 70 no longer applies
    only_70 = KnowledgeBase(BLOCKS, [rules[2]])
    assert only_70.success_rate(table, Action("a", "c")) == 70
    assert only_70.success_rate(stacked, Action("b", "c")) == 100
    assert KnowledgeBase(BLOCKS).success_rate(table, Action("a", "b")) == 100
    with pytest.raises(ValueError):
        kb.success_rate(table, Action("a", "a"))
    with pytest.raises(ValueError):
        kb.success_rate(table, Action("a", "zz"))


def test_rates_forbid_nothing_and_are_kept_out_of_executability():
    kb = KnowledgeBase(BLOCKS, [one("p_success(put(X,Y),0,I) :- block(X), loc(Y), step(I).")])
    table = State.all_on_table(NAMES)
    assert len(kb.legal_actions(table)) == 12 and not kb.forbids(Action("a", "b"), table)
    assert kb.success_rules == kb.rules and kb.laws == () and kb.planning_laws == ()
    assert not TransitionJudge(BLOCKS, kb.rules).forbids(table, Action("a", "b"))


# --- planning -----------------------------------------------------------------------------------

RED, BLUE, GREEN = Block("a", "red", "square"), Block("b", "blue", "square"), Block("c", "green", "square")


def test_of_two_equally_short_plans_the_reliable_one_is_chosen():
    kb = KnowledgeBase([RED, BLUE], [one(TO_BLUE)])
    result = kb.plan(State.all_on_table(["a", "b"]), Goal("stack_all"))
    assert result.actions == (Action("b", "a"),) and result.horizon == 1
    assert result.success_probability == 1.0 and result.reliability_proven is True
    assert result.reachable and result.complete
    # only the unreliable way: it is taken, with its probability
    forced = kb.plan(State.all_on_table(["a", "b"]), Goal("on", relations=(("a", "b"),)))
    assert forced.actions == (Action("a", "b"),) and forced.success_probability == pytest.approx(0.4)


def test_a_plan_one_step_longer_but_certain_is_chosen_within_the_slack():
    start = State.from_mapping({"a": "table", "b": "table", "c": "a"})  # c on a; b alone
    rules = [one(MOVE_BLUE)]  # moving the blue block b succeeds 40 % of the time
    shortest = KnowledgeBase([RED, BLUE, GREEN], rules, reliability_slack=0).plan(start, Goal("stack_all"))
    assert shortest.actions == (Action("b", "c"),) and shortest.success_probability == pytest.approx(0.4)
    reliable = KnowledgeBase([RED, BLUE, GREEN], rules).plan(start, Goal("stack_all"))  # default slack 1
    assert reliable.actions == (Action("c", "b"), Action("a", "c")) and reliable.horizon == 2
    assert reliable.success_probability == 1.0
    # the slack may also be given per call
    kb = KnowledgeBase([RED, BLUE, GREEN], rules)
    assert kb.plan(start, Goal("stack_all"), reliability_slack=0).actions == shortest.actions
    assert kb.plan(start, Goal("stack_all"), max_horizon=1).actions == shortest.actions  # the bound caps the slack


def test_a_rate_that_reads_the_state_turns_pruning_off_and_still_finds_the_longer_plan():
    start = State.all_on_table(["a", "b", "c"])
    # a put onto a block standing on the table succeeds 40 % of the time (towers of two are hard to start)
    rules = [one("p_success(put(X,Y),40,I) :- block(X), holds(on(Y,table),I), step(I).")]
    goal = Goal("on", relations=(("a", "b"),))
    plain = KnowledgeBase([RED, BLUE, GREEN], rules, reliability_slack=0).plan(start, goal)
    assert plain.actions == (Action("a", "b"),) and plain.success_probability == pytest.approx(0.4)
    # b onto c (40 %) and a onto b (now above the table: 100 %) is no better; no longer plan avoids a first 40 %
    assert KnowledgeBase([RED, BLUE, GREEN], rules).plan(start, goal).success_probability == pytest.approx(0.4)


def test_a_rate_that_reads_the_step_makes_the_plan_wait():
    start = State.from_mapping({"a": "table", "b": "table", "c": "a"})
    rules = [one("p_success(put(X,Y),30,I) :- block(X), loc(Y), step(I), I < 1.")]
    result = KnowledgeBase([RED, BLUE, GREEN], rules).plan(start, Goal("on", relations=(("b", "c"),)))
    assert result.actions == (Action("b", "c"),) and result.horizon == 2 and result.success_probability == 1.0


def test_a_put_that_never_succeeds_is_used_only_when_every_plan_needs_one():
    start = State.all_on_table(["a", "b", "c"])
    never = [one("p_success(put(X,Y),0,I) :- block(X), block_color(Y,blue), step(I)."),
             one("p_success(put(X,Y),10,I) :- block(X), block_color(Y,green), step(I).")]
    kb = KnowledgeBase([RED, BLUE, GREEN], never)
    avoid = kb.plan(start, Goal("stack_all"))
    assert all(a.target != "b" for a in avoid.actions) and avoid.success_probability == pytest.approx(0.1)
    forced = kb.plan(start, Goal("on", relations=(("a", "b"),)))
    assert forced.actions == (Action("a", "b"),) and forced.success_probability == 0.0 and forced.reachable


def test_rates_keep_unreachable_goals_unreachable():
    kb = KnowledgeBase([RED, BLUE], [one(TRIANGLE.replace("triangle", "square")), one(TO_BLUE)])
    result = kb.plan(State.all_on_table(["a", "b"]), Goal("stack_all"))
    assert not result.reachable and result.complete and result.success_probability is None


def test_without_rates_plans_are_those_of_before():
    """The plans (and the result's fields) the planner gave before outcome probabilities existed."""
    from tabletop.scenario import load_scene, locate_scene

    scene = load_scene(locate_scene("scale-8"))
    rules = [*scene.hidden_rules, one(TRIANGLE)]
    result = KnowledgeBase(scene.blocks, rules).plan(scene.initial, scene.goal)
    assert [str(a) for a in result.actions] == ["put(b7,b4)", "put(b1,b7)", "put(b2,b1)", "put(b8,b2)",
                                                "put(b5,b8)", "put(b6,b5)", "put(b3,b6)"]
    assert result.success_probability is None and result.reliability_proven is None and result.complete
    seed = load_scene(locate_scene("seed-triangle"))
    plain = KnowledgeBase(seed.blocks, seed.hidden_rules).plan(seed.initial, seed.goal)
    assert [str(a) for a in plain.actions] == ["put(b3,b2)", "put(b1,b3)"] and plain.success_probability is None


def test_rate_weights():
    assert rate_weight(100) == 0 and rate_weight(40) == 916 and rate_weight(1) == 4605
    with pytest.raises(ValueError):
        rate_weight(0)


def test_the_conflict_budget_ends_the_optimisation_with_a_plan():
    from tabletop.scenario import load_scene, locate_scene

    scene = load_scene(locate_scene("scale-8"))
    rules = [one("p_success(put(X,Y),60,I) :- block(X), block_color(Y,red), step(I)."),
             one("p_success(put(X,Y),90,I) :- block(X), block_shape(X,square), block_shape(Y,rectangle), step(I).")]
    result = KnowledgeBase(scene.blocks, rules, reliability_conflicts=50).plan(scene.initial, scene.goal)
    assert result.reachable and len(result.actions) == 7 and result.reliability_proven is False
    assert 0 < result.success_probability <= 0.6  # two red blocks: one of them carries another


# --- against an exhaustive search ----------------------------------------------------------------

RATE_TEXTS = [
    "p_success(put(X,Y),40,I) :- block(X), block_color(Y,blue), step(I).",
    "p_success(put(X,Y),70,I) :- block(X), block_shape(X,square), block_shape(Y,cylinder), step(I).",
    "p_success(put(X,Y),90,I) :- block(X), block(Y), block_color(X,C1), block_color(Y,C2), C1 = C2, step(I).",
    "p_success(put(X,table),50,I) :- block(X), block_color(X,red), step(I).",
    "p_success(put(X,Y),20,I) :- block(X), holds(on(Y,Z),I), block(Z), step(I).",  # onto a tower
    "p_success(put(X,Y),60,I) :- block(X), loc(Y), holds(on(X,Z),I), block(Z), step(I).",  # off a tower
]


def _best_probability(kb: KnowledgeBase, start: State, goal: Goal, horizon: int) -> float | None:
    """The highest product of success rates over the plans of at most ``horizon`` puts (every put the
    domain and the executability rules allow), by exhaustive search over states."""
    best: dict[State, float] = {start: 1.0}
    found = 1.0 if goal.satisfied(start) else None
    for _ in range(horizon):
        nxt: dict[State, float] = {}
        for state, p in best.items():
            for action in kb.legal_actions(state):
                after = state.apply(action)
                q = p * kb.success_rate(state, action) / 100
                if q > nxt.get(after, -1.0):
                    nxt[after] = q
        best = nxt
        for state, p in best.items():
            if goal.satisfied(state) and (found is None or p > found):
                found = p
    return found


def _replay(kb: KnowledgeBase, start: State, actions) -> tuple[State, float]:
    state, p = start, 1.0
    for action in actions:
        assert action in kb.legal_actions(state)
        p *= kb.success_rate(state, action) / 100
        state = state.apply(action)
    return state, p


@pytest.mark.parametrize("texts", [RATE_TEXTS[:3], RATE_TEXTS[2:4], RATE_TEXTS[4:], RATE_TEXTS])
def test_plans_are_the_most_reliable_within_the_slack(texts):
    rng = np.random.default_rng(11)
    colors, shapes = ("red", "blue", "green"), ("square", "cylinder")
    checked = 0
    for n in (3, 3, 4, 4, 4):
        for k in range(3):
            names = [f"b{i}" for i in range(1, n + 1)]
            blocks = tuple(Block(name, str(rng.choice(colors)), str(rng.choice(shapes))) for name in names)
            rules = [one(t) for t in texts] + ([one(TRIANGLE.replace("triangle", "cylinder"))] if k == 2 else [])
            kb = KnowledgeBase(blocks, rules, reliability_conflicts=None)
            start, target = random_state(names, rng), random_state(names, rng)
            goal = Goal("on", relations=tuple(target.on)) if k % 2 else Goal("stack_all")
            result = kb.plan(start, goal)
            plain = KnowledgeBase(blocks, [r for r in rules if not r.is_p_success]).plan(start, goal)
            assert result.reachable == plain.reachable
            if not result.reachable:
                continue
            end, p = _replay(kb, start, result.actions)
            assert goal.satisfied(end) and result.success_probability == pytest.approx(p)
            assert len(result.actions) <= len(plain.actions) + 1 and result.reliability_proven
            expected = _best_probability(kb, start, goal, len(plain.actions) + 1)
            # weights are rounded to thousandths of a nat per put: products agree within that
            assert p >= expected * math.exp(-0.0005 * 2 * (len(plain.actions) + 1)) - 1e-12, (start, goal, result)
            checked += 1
    assert checked >= 8
