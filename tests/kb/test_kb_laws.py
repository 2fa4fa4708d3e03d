"""Causal laws (CONTRACT section 2c): validation, prediction, and planning with laws.

Planning is checked against a breadth-first search with an independent Python reading of each law
(where the moved block lands; a put whose laws leave no state of the vocabulary is impossible).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from kb.errors import InputError
from kb.knowledge_base import KnowledgeBase
from kb.rule_kinds import dormant, is_law, split_laws
from kb.rules import format_rules, ground_estimate, load_rule_file, parse_rules, rule_shape, save_rule_file
from kb.types import TABLE, Action, Block, Goal, Rule, State
from tests.kb.blocksworld import random_state
from tests.kb.rulebook import TRIANGLE, refuse
from tests.kb.rulebook import one as law

TO_TABLE = "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block(X), block_shape(Y,triangle), step(I)."
TO_SUPPORT = ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(Y,L),I), block(X), block_shape(Y,ball), "
              "step(I).")
STAYS = ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(X,L),I), block(X), block_color(Y,blue), "
         "block_shape(Y,square), step(I).")


# --- the form -----------------------------------------------------------------------------------


@pytest.mark.parametrize("text", [
    TO_TABLE, TO_SUPPORT, STAYS,
    "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangle), step(I).",  # the contract's example
    "holds(on(X,table),I+1) :- occurs(put(X,Y),I).",                                    # every put
    "holds(on(X,L),I+1) :- occurs(put(X,Y),I), loc(L), L != Y, block_shape(Y,ball), not block(L).",
    "holds(on(X,Y),I+1) :- occurs(put(X,Y),I), block_shape(Y,ball).",                   # the intended effect
    "holds(on(X,table),I+1) :- occurs(put(X,Y),I), holds(on(Y,Z),I), block(Z), block_shape(Z,ball), step(I).",
    "holds(on(X,table),I+1) :- occurs(put(X,Y),I), holds(on(X,table),0), not holds(on(Y,table),I), I > 2.",
    "holds(on(X,table), I + 1) :-\n    occurs(put(X,Y), I),\n    block_shape(Y, triangle).",
])
def test_causal_laws_are_accepted(text):
    (rule,) = parse_rules(text, source="f.lp", origin="learned")
    assert rule.is_law and is_law(rule) and rule_shape(rule).law
    assert not rule_shape(rule).state_independent  # a law changes what a put does
    assert rule.origin == "learned"


@pytest.mark.parametrize("text, fragment", [
    # the head moves another block than the put's
    ("holds(on(Y,table),I+1) :- occurs(put(X,Y),I), block(X), step(I).", "its head must be holds(on(X,L),I+1)"),
    ("holds(on(Z,table),I+1) :- occurs(put(X,Y),I), block(Z), step(I).", "it would move another block"),
    # a step other than the next one
    ("holds(on(X,table),I+2) :- occurs(put(X,Y),I), block(X), step(I).", "the step after its put"),
    ("holds(on(X,table),I) :- occurs(put(X,Y),I), block(X), step(I).", "the step after its put"),
    ("holds(on(X,table),J) :- occurs(put(X,Y),I), step(J), J = I+1.", "the step after its put"),
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),J), step(I), J = I.", "the step after its put"),
    # the location: unbound, not a location, a named block, the block itself
    ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), block(X), step(I).", "L in holds(on(X,L),(I+1)) is bound by no"),
    ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), step(L).", "is bound by no body atom as a location"),
    ("holds(on(X,I),I+1) :- occurs(put(X,Y),I).", "the put's step, not a location"),
    ("holds(on(X,b1),I+1) :- occurs(put(X,Y),I).", "must be table or a variable"),
    ("holds(on(X,X),I+1) :- occurs(put(X,Y),I).", "cannot put X on itself"),
    # the put
    ("holds(on(X,table),I+1) :- block(X), step(I).", "without occurs(put(X,Y),I) in the body"),
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), occurs(put(Y,X),I).", "one occurs(put(X,Y),I)"),
    ("holds(on(X,table),I+1) :- not occurs(put(X,Y),I), block(X), loc(Y), step(I).", "must be positive"),
    ("holds(on(X,table),I+1) :- occurs(put(X,table),I).", "with variables X, Y, I"),
    ("holds(on(X,table),I+1) :- occurs(put(X,X),I).", "three distinct named variables"),
    ("holds(on(X,table),I+1) :- occurs(move(X,Y),I).", "with variables X, Y, I"),
    # the body reads no step but the put's (or 0): a law never reads what it causes
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), holds(on(Y,Z),I+1).", "reads the state at its put's step I"),
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), holds(on(Y,Z),J), step(J).", "not at J"),
    # the rest of the body as for executability rules
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangel).", "triangel is not a shape"),
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), near(X,Y).", "near/2 is not in the vocabulary"),
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), holds(clear(Y),I).", "the only fluent is on"),
    ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), @f(X) = 1.", "external function"),
    ("holds(clear(X),I+1) :- occurs(put(X,Y),I).", "must be holds(on(X,L),I+1)"),
    ("holds(on(X,table),0).", "may only derive -occurs"),
    ("{ holds(on(X,table),I+1) } :- occurs(put(X,Y),I).", "choice"),
])
def test_malformed_laws_are_refused_with_one_line(text, fragment):
    err = refuse(text)
    assert fragment in err.message, err.message
    assert err.where == "line 1" and "\n" not in err.line() and err.line().startswith("f.lp: line 1: ")


def test_a_directive_beside_a_law_is_refused_before_clingo_reads_it():
    err = refuse(f"{TO_TABLE}\n#include \"/etc/passwd\".\n")
    assert err.where == "line 2" and "#include is not allowed" in err.message and "causal laws" in err.message


def test_an_unsafe_law_names_its_variable_and_line():
    err = refuse(f"{TRIANGLE}\nholds(on(X,table),I+1) :- occurs(put(X,Y),I), not block_color(Z,red).")
    assert err.where == "line 2" and "unsafe variable Z" in err.message


def test_bounds_hold_for_laws():
    many = " ".join(f"X{k} = {k}," for k in range(40))
    assert "variables" in refuse(f"holds(on(X,table),I+1) :- occurs(put(X,Y),I), {many} step(I).").message
    assert "out of range" in refuse("holds(on(X,table),I+1) :- occurs(put(X,Y),I), I > 99999999999.").message
    assert "non-ASCII" in refuse("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_color(X,r\u00e9d).").message


def test_law_files_round_trip_with_their_comments(tmp_path):
    path = tmp_path / "learned.lp"
    rules = [Rule(TRIANGLE, origin="learned", comments=("learned in round 1: target shape triangle",)),
             Rule(TO_TABLE, origin="learned",
                  comments=("causal law: ...", "support 3 observed failures, all ending on the table"))]
    save_rule_file(path, rules)
    text = path.read_text()
    assert "% support 3 observed failures, all ending on the table\n" + TO_TABLE in text
    loaded = load_rule_file(path)
    assert [r.text for r in loaded] == [TRIANGLE, TO_TABLE]
    assert loaded[1].comments == rules[1].comments and format_rules(loaded) == text
    assert [[r.text for r in part] for part in split_laws(loaded)] == [[TRIANGLE], [TO_TABLE]]


def test_dormant_laws_are_those_an_executability_rule_covers():
    tri = law(TRIANGLE)
    assert dormant(law(TO_TABLE), [tri])
    assert dormant(law(TO_TABLE.replace("block(X), ", "holds(on(Y,table),I), block(X), ")), [tri])
    assert not dormant(law("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangle), step(I)."), [tri])
    assert not dormant(law(TO_SUPPORT), [tri])
    # the rule's variables must be the law's put
    assert not dormant(law(TO_TABLE.replace("X", "A")), [tri])
    assert not dormant(tri, [tri])


def test_ground_estimate_counts_the_put_of_a_law():
    assert ground_estimate(law(TO_TABLE), 8, 17) == ground_estimate(law(TRIANGLE), 8, 17)
    assert ground_estimate(law("holds(on(X,table),I+1) :- occurs(put(X,Y),I)."), 8, 17) == 8 * 9


# --- prediction ---------------------------------------------------------------------------------

BLOCKS = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "square"),
          Block("b4", "green", "ball"))
NAMES = [b.name for b in BLOCKS]


def test_predict_is_the_intended_effect_without_laws():
    kb = KnowledgeBase(BLOCKS, [law(TRIANGLE)])
    start = State.all_on_table(NAMES)
    assert kb.predict(start, Action("b1", "b2")) == start.apply(Action("b1", "b2"))  # forbidden, still predicted
    with pytest.raises(ValueError, match="already carries"):
        kb.predict(State.from_mapping({"b1": "b2", "b2": "table", "b3": "table", "b4": "table"}), Action("b3", "b2"))
    with pytest.raises(ValueError, match="unknown"):
        kb.predict(start, Action("b9", "b2"))


def test_predict_follows_the_laws():
    kb = KnowledgeBase(BLOCKS, [law(TRIANGLE), law(TO_TABLE), law(TO_SUPPORT), law(STAYS)])
    assert len(kb.laws) == 3 and kb.planning_laws == (law(TO_SUPPORT), law(STAYS))
    start = State.all_on_table(NAMES)
    tower = State.from_mapping({"b1": "b3", "b2": "table", "b3": "table", "b4": "table"})
    # onto the triangle: on the table, whatever the state
    assert kb.predict(tower, Action("b1", "b2")) == tower.apply(Action("b1", "table"))
    # onto the ball on the table: where the ball stands, the table
    assert kb.predict(tower, Action("b1", "b4")) == tower.apply(Action("b1", "table"))
    # onto the ball on a block: where the ball stands is taken: no state of the vocabulary
    on_block = State.from_mapping({"b1": "table", "b2": "table", "b3": "table", "b4": "b3"})
    assert kb.predict(on_block, Action("b1", "b4")) is None
    # onto the blue square: the block stays
    assert kb.predict(State.from_mapping({"b1": "b4", "b2": "table", "b3": "table", "b4": "table"}),
                      Action("b1", "b3")) == State.from_mapping({"b1": "b4", "b2": "table", "b3": "table", "b4": "table"})
    # no law: the intended effect
    assert kb.predict(start, Action("b3", "b1")) == start.apply(Action("b3", "b1"))
    assert kb.predict(tower, Action("b1", "table")) == start


def test_two_laws_that_disagree_predict_nothing_and_planning_avoids_the_put():
    blocks = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "square"))
    other = "holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(X,L),I), block_color(Y,red), block(Y), step(I)."
    kb = KnowledgeBase(blocks, [law(TO_TABLE), law(other)])
    s = State.from_mapping({"b1": "b3", "b2": "table", "b3": "table"})
    assert kb.predict(s, Action("b1", "b2")) is None
    # the only plan to b1 on the table in one step then is put(b1,table)
    result = kb.plan(s, Goal("on", relations=(("b1", "table"),)))
    assert result.actions == (Action("b1", "table"),)


# --- planning with laws, against a breadth-first search --------------------------------------


def python_landing(text: str, blocks: dict[str, Block]):
    """An independent reading of a law: (action, state) -> where the block lands, or None (no say)."""
    def landing(a: Action, s: State) -> str | None:
        if a.target == TABLE:
            return None
        y = blocks[a.target]
        if text == TO_TABLE:
            return TABLE if y.shape == "triangle" else None
        if text == TO_SUPPORT:
            return s.location(a.target) if y.shape == "ball" else None
        if text == STAYS:
            return s.location(a.block) if (y.color, y.shape) == ("blue", "square") else None
        raise KeyError(text)
    return landing


def successors(state: State, laws, forbidden) -> list[tuple[Action, State]]:
    where = state.as_dict()
    covered = set(where.values())
    clear = [b for b in where if b not in covered]
    found = []
    for b in clear:
        for loc in (TABLE, *clear):
            a = Action(b, loc)
            if loc == b or where[b] == loc or forbidden(a):
                continue
            places = {p for p in (landing(a, state) for landing in laws) if p is not None}
            if len(places) > 1:
                continue
            place = places.pop() if places else loc
            if place != TABLE and any(other == place and o != b for o, other in where.items()):
                continue  # lands on a block that carries another: outside the vocabulary
            found.append((a, state.apply(Action(b, place))))
    return found


def bfs(start: State, goal: Goal, bound: int, laws, forbidden) -> int | None:
    frontier, seen = {start}, {start}
    for t in range(bound + 1):
        if any(goal.satisfied(s) for s in frontier):
            return t
        frontier = {after for s in frontier for _, after in successors(s, laws, forbidden)} - seen
        seen |= frontier
    return None


def replay(start: State, actions, laws, forbidden) -> State | None:
    state = start
    for a in actions:
        step = dict(successors(state, laws, forbidden))
        if a not in step:
            return None
        state = step[a]
    return state


@pytest.mark.parametrize("texts", [(TO_TABLE,), (TO_SUPPORT,), (STAYS,), (TO_TABLE, TO_SUPPORT, STAYS)])
def test_plans_with_laws_are_shortest_and_replay(texts):
    rng = np.random.default_rng(7)
    shapes, colors = ("square", "triangle", "ball"), ("red", "blue")
    checked = reached = 0
    for n in (3, 4, 4, 5, 5):
        for _ in range(4):
            names = [f"b{i}" for i in range(1, n + 1)]
            blocks = tuple(Block(name, str(rng.choice(colors)), str(rng.choice(shapes, p=[0.6, 0.2, 0.2])))
                           for name in names)
            by_name = {b.name: b for b in blocks}
            laws = [python_landing(t, by_name) for t in texts]
            kb = KnowledgeBase(blocks, [law(t) for t in texts])
            start = random_state(names, rng)
            target = random_state(names, rng)
            goal = Goal("on", relations=tuple(target.on)) if checked % 2 else Goal("stack_all")
            checked += 1
            result = kb.plan(start, goal)
            expected = bfs(start, goal, 600, laws, lambda a: False)  # longer than any path over 501 states
            if expected is None:  # laws that can fire make the bound no proof; the search over every state is
                assert not result.reachable and result.complete
                continue
            assert result.reachable and len(result.actions) == expected, (start, goal, result)
            end = replay(start, result.actions, laws, lambda a: False)
            assert end is not None and goal.satisfied(end)
            reached += 1
    assert reached >= (6 if len(texts) == 1 else 3)


def test_a_plan_may_use_a_law_and_dormant_laws_change_nothing():
    blocks = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
    s = State.from_mapping({"b1": "b3", "b2": "table", "b3": "table"})
    goal = Goal("on", relations=(("b3", "b1"),))
    with_law = KnowledgeBase(blocks, [law(TO_TABLE)]).plan(s, goal)
    assert len(with_law.actions) == 2 and with_law.reachable  # put(b1,table) or put(b1,b2): both land b1 on the table
    goal2 = Goal("on", relations=(("b1", "table"), ("b3", "b1")))
    plain = KnowledgeBase(blocks, [law(TRIANGLE)]).plan(s, goal2)
    both = KnowledgeBase(blocks, [law(TRIANGLE), law(TO_TABLE)])
    assert both.planning_laws == ()
    assert both.plan(s, goal2).actions == plain.actions and both.plan(s, goal2).complete == plain.complete
    # the seed scene: a dormant law keeps the proof that three triangles cannot be stacked
    three = tuple(Block(f"t{i}", "red", "triangle") for i in range(1, 4))
    result = KnowledgeBase(three, [law(TRIANGLE), law(TO_TABLE)]).plan(State.all_on_table(["t1", "t2", "t3"]),
                                                                      Goal("stack_all"))
    assert not result.reachable and result.complete and result.unreachable


def test_a_law_that_sends_every_put_onto_a_triangle_to_the_table_is_used_to_clear_a_block():
    # b1 on b3, wanted: b3 on b1 on the table. Puts onto the table are forbidden, so without the law
    # b1 never reaches the table; with it, a put onto the triangle takes it there
    blocks = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
    no_table = "-occurs(put(X,table),I) :- block(X), step(I)."
    s = State.from_mapping({"b1": "b3", "b2": "table", "b3": "table"})
    goal = Goal("on", relations=(("b1", "table"), ("b3", "b1")))
    assert not KnowledgeBase(blocks, [law(no_table)]).plan(s, goal).reachable
    result = KnowledgeBase(blocks, [law(no_table), law(TO_TABLE)]).plan(s, goal)
    assert result.actions == (Action("b1", "b2"), Action("b3", "b1"))


def test_laws_keep_the_symmetry_of_unnamed_blocks():
    blocks = tuple(Block(f"b{i}", "red", "square") for i in range(1, 7)) + (Block("t1", "red", "triangle"),)
    kb = KnowledgeBase(blocks, [law(TO_TABLE)])
    result = kb.plan(State.all_on_table([b.name for b in blocks]), Goal("stack_all"))
    assert result.reachable and len(result.actions) == 6


def test_laws_cost_no_step_zero_program_and_are_checked_for_grounding():
    kb = KnowledgeBase(BLOCKS, [law(TO_TABLE)])
    assert kb.legal_actions(State.all_on_table(NAMES)) == KnowledgeBase(BLOCKS).legal_actions(
        State.all_on_table(NAMES))
    assert not kb.rules_forbid(Action("b1", "b2"), State.all_on_table(NAMES))
    many = [b for b in itertools.islice((Block(f"c{i}", "red", "square") for i in range(60)), 60)]
    with pytest.raises(InputError, match="too large to ground"):
        KnowledgeBase(many, [law("holds(on(X,L),I+1) :- occurs(put(X,Y),I), loc(L), holds(on(A,B),I), "
                                 "holds(on(C,D),I), block(A), block(C).")])


def test_predict_agrees_with_the_outside_reading_of_the_laws_by_their_heads():
    """CONTRACT 2c: outside checks (kb.transitions.OutcomePredictor) read a law by its head alone."""
    from kb.transitions import OutcomePredictor

    rng = np.random.default_rng(3)
    texts = [TRIANGLE, TO_TABLE, TO_SUPPORT, STAYS]
    kb = KnowledgeBase(BLOCKS, [law(t) for t in texts])
    outside = OutcomePredictor(BLOCKS, [t for t in texts if law(t).is_law])
    compared = 0
    for _ in range(40):
        state = random_state(NAMES, rng)
        for b, loc in itertools.product(NAMES, [TABLE, *NAMES]):
            action = Action(b, loc)
            if b == loc or not state.is_clear(b) or (loc != TABLE and not state.is_clear(loc)):
                continue
            assert kb.predict(state, action) == outside.predict(state, action), (state, action)
            compared += 1
    assert compared > 200
