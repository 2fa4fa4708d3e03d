"""Rules that read the state (CONTRACT section 2b): literals about where the target stands, their ASP
text, their verdicts in context, and the bias shift that turns them on only when physics needs them."""

from __future__ import annotations

import numpy as np

from kb.cells import forbidden_cells
from kb.types import Action, Attributes, Block, Cell, Goal, Rule, State
from learner.config import LearningConfig
from learner.evidence import context_dependent
from learner.induction import Literal, asp_rule, candidate_literals, contradictory, induce
from learner.loop import ClosedLoop
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_loop import Scene, Space

TWO_HIGH = "-occurs(put(X,Y),I) :- block(X), holds(on(Y,Z),I), block(Z), step(I)."
RED, BLUE = Attributes("red", "square", "medium"), Attributes("blue", "triangle", "medium")


def test_a_cell_knows_where_its_target_stands():
    blocks = {"a": Block("a", "red", "square"), "b": Block("b", "blue", "triangle"), "c": Block("c", "red", "square")}
    state = State.all_on_table(["a", "b", "c"]).apply(Action("b", "c"))
    cell = Cell.of(Action("a", "b"), blocks, state)
    assert (cell.support, cell.level) == (RED, 2) and not cell.on_table
    assert Cell.of(Action("a", "b"), blocks) == Cell(RED, BLUE) and Cell(RED, BLUE).on_table
    assert Cell.of(Action("a", "table"), blocks, state) == Cell(RED, None)
    assert "on red square medium (level 2)" in cell.label()


def test_state_literals_hold_where_the_target_stands_and_write_safe_asp():
    on_table, on_block = Cell(RED, BLUE), Cell(RED, BLUE, RED, 3)
    lits = candidate_literals([on_block])
    assert Literal("on", "support", "block") in lits and Literal("level", "level", "3") in lits
    assert Literal("z", "color", "red") in lits and Literal("on", "support", "table") not in lits
    assert not Literal("on", "support", "block").holds(on_table) and Literal("level", "level", "3").holds(on_block)
    assert asp_rule([Literal("on", "support", "block")]) == TWO_HIGH
    assert candidate_literals([on_table], state=False) == [l for l in candidate_literals([on_table]) if not l.reads_state]
    # on table and on block, two levels, two colours of Z can hold on no cell
    assert contradictory([Literal("on", "support", "table"), Literal("z", "color", "red")])
    assert contradictory([Literal("level", "level", "3"), Literal("level", "level", "4")])
    assert not contradictory([Literal("z", "color", "red"), Literal("y", "color", "red")])


def test_forbidden_cells_reads_rules_about_the_state_in_context():
    cells = [Cell(RED, RED), Cell(RED, RED, RED, 2), Cell(RED, BLUE), Cell(RED, BLUE, RED, 3), Cell(RED, None),
             Cell(RED, RED, BLUE, 4)]
    assert forbidden_cells([Rule(TWO_HIGH)], cells) == {1, 3, 5}
    three = asp_rule([Literal("level", "level", "3")])
    assert forbidden_cells([Rule(three)], cells) == {3, 5}
    under = asp_rule([Literal("z", "shape", "triangle")])
    assert forbidden_cells([Rule(under)], cells) == {5}
    assert forbidden_cells([Rule("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).")],
                           cells) == {2, 3}


def test_induction_finds_the_tower_rule_from_cells_in_context():
    candidates = [Cell(RED, BLUE, RED, 2), Cell(BLUE, RED, RED, 2), Cell(RED, RED, BLUE, 3)]
    succeeded = [Cell(RED, BLUE), Cell(BLUE, RED), Cell(RED, RED)]
    rules = induce(candidates, succeeded, {}, {c: 1 for c in candidates})
    assert [asp_rule(r.literals) for r in rules] == [TWO_HIGH]
    # in the attribute language the same evidence has no consistent rule
    assert induce([Cell(c.moved, c.target) for c in candidates], succeeded, {}, {}, state=False) == []


def test_context_dependence_needs_one_failing_and_one_succeeding_context():
    assert not context_dependent({Cell(RED, BLUE): 2}, {Cell(RED, RED, RED, 2): 2})
    assert context_dependent({Cell(RED, BLUE): 2}, {Cell(RED, BLUE, RED, 2): 2})
    assert not context_dependent({Cell(RED, BLUE): 1, Cell(RED, BLUE, RED, 2): 2}, {Cell(RED, BLUE, RED, 2): 1})


def two_high_env(blocks, goal) -> SymbolicEnv:
    """Symbolic dynamics with a rule about the state: nothing stays on a block that stands on a block."""
    env = SymbolicEnv(blocks, goal, lambda moved, target: env.state.location(target.name) != "table")
    return env


def test_the_loop_learns_that_towers_are_at_most_two_high_and_reaches_the_goal():
    blocks = (Block("b1", "red", "square"), Block("b2", "blue", "square"), Block("b3", "green", "rectangle"),
              Block("b4", "yellow", "square"))
    scene = Scene(blocks, Space(("red", "blue", "green", "yellow"), ("square", "rectangle")),
                  goal=Goal("on", relations=(("b4", "b3"),)))
    scene.initial = State.all_on_table([b.name for b in blocks]).apply(Action("b3", "b1"))
    for language, learns in (("state", True), ("attributes", False)):
        loop = ClosedLoop(scene, make_env=lambda bs: two_high_env(bs, scene.goal),
                          config=LearningConfig(episodes=150, variations=4, rule_language=language),
                          rng=np.random.default_rng(0))
        result = loop.run()
        assert ([r.text for r in result.learned_rules if not r.is_law] == [TWO_HIGH]) is learns, result.learned_rules
        assert result.final_plan_succeeded is learns
