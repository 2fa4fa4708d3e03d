"""Success rates by a tree over the put's literals (learner.rate_tree): hand-made trials, pooled over
cells with few trials each, colour pooled away only where it does not matter."""

from __future__ import annotations

import numpy as np
import pytest

from kb.knowledge_base import KnowledgeBase
from kb.rule_kinds import rate_of
from kb.types import Action, Attributes, Block, Cell, State
from learner.induction import Literal
from learner.rate_tree import grow, learn_rate_tree
from learner.success_rates import Trials, learn_success_rates

COLORS = ("red", "blue", "green")
SHAPES = ("square", "cylinder", "rectangle")
SIZES = ("small", "large")
COMBOS = [Attributes(c, s, z) for c in COLORS for s in SHAPES for z in SIZES]
CELLS = [Cell(m, t) for m in COMBOS for t in COMBOS]


def sampled(rate, per_cell: int, seed: int = 0) -> list[Trials]:
    """``per_cell`` seeded trials of every cell, each succeeding with ``rate(cell)``."""
    rng = np.random.default_rng(seed)
    out = []
    for cell in CELLS:
        s = int((rng.random(per_cell) < rate(cell)).sum())
        out.append(Trials(cell, s, per_cell - s))
    return out


def large_onto_small_cylinder(cell: Cell) -> float:
    return 0.5 if cell.moved.size == "large" and cell.target[1:] == ("cylinder", "small") else 1.0


def test_cells_with_two_trials_each_pool_into_one_rate_that_names_no_colour():
    trials = sampled(large_onto_small_cylinder, 2)
    assert learn_success_rates(trials, state=False) == []  # no cell has the 5 trials the groups need
    (rule,) = learn_rate_tree(trials, state=False)
    assert 30 <= rate_of(rule) <= 70
    assert "block_color" not in rule.text
    # what it covers is the put that varies ("X larger than Y" is "X large, Y small" with two sizes)
    blocks = (Block("b1", "blue", "square", "large"), Block("b2", "green", "cylinder", "small"),
              Block("b3", "red", "cylinder", "large"), Block("b4", "red", "square", "small"))
    kb, initial = KnowledgeBase(blocks, [rule]), State.all_on_table(["b1", "b2", "b3", "b4"])
    assert [kb.success_rate(initial, Action(x, y)) < 100 for x, y in (
        ("b1", "b2"), ("b3", "b2"), ("b4", "b2"), ("b1", "b3"), ("b1", "b4"))] == [True, True, False, False, False]
    assert rule.comments and "leaf of the rate tree" in rule.comments[1]


def test_a_colour_that_changes_the_outcome_is_kept():
    trials = sampled(lambda cell: 0.4 if cell.moved.color == "blue" else 1.0, 2)
    (rule,) = learn_rate_tree(trials, state=False)
    assert "block_color(X,blue)" in rule.text and 25 <= rate_of(rule) <= 55


def test_noise_alone_splits_nothing_and_a_coin_everywhere_is_one_rule_over_every_put():
    assert learn_rate_tree(sampled(lambda cell: 1.0, 3), state=False) == []
    (rule,) = learn_rate_tree(sampled(lambda cell: 0.5, 2), state=False)
    assert rule.text.startswith("p_success(put(X,Y),") and ":- block(X), block(Y), step(I)." in rule.text


def test_a_few_trials_do_not_pay_for_a_split():
    """One failure in nine trials of a red square against twenty successes of a blue one: the
    likelihood gained (1.2) is less than the BIC penalty, ln(29)/2 = 1.7, so the tree stays one leaf;
    with four failures in nine it splits by the colour."""
    def leaves(s, f):
        few = {Cell(COMBOS[0], COMBOS[1]): (s, f), Cell(COMBOS[6], COMBOS[1]): (20, 0)}
        return grow(few, state=False)

    (leaf,) = leaves(8, 1)
    assert leaf.literals == () and (leaf.successes, leaf.failures) == (28, 1)
    assert {lit.kind for leaf in leaves(5, 4) for lit in leaf.literals} <= {"x", "same", "diff"}
    assert len(leaves(5, 4)) == 2


def test_leaves_are_disjoint_and_take_the_universe_cells_without_trials():
    trials = sampled(large_onto_small_cylinder, 2)
    counts = {t.cell: (t.successes, t.failures) for t in trials[: len(trials) // 2]}
    leaves = grow(counts, universe=CELLS, state=False)
    placed = [c for leaf in leaves for c in leaf.cells]
    assert sorted(placed, key=Cell.sort_key) == sorted(CELLS, key=Cell.sort_key)
    for leaf in leaves:
        assert all(all(lit.holds(c) for lit in leaf.literals) for c in leaf.cells)


def test_with_state_the_tree_may_split_by_where_the_target_stands():
    on_table = [Trials(Cell(m, t), 3, 0) for m in COMBOS[:6] for t in COMBOS[:6]]
    on_block = [Trials(Cell(m, t, COMBOS[0], 2), 1, 2) for m in COMBOS[:6] for t in COMBOS[:6]]
    rules = learn_rate_tree(on_table + on_block, state=True)
    assert len(rules) == 1 and "holds(on(Y,Z),I)" in rules[0].text
    leaves = grow({t.cell: (t.successes, t.failures) for t in on_table + on_block}, state=True)
    assert Literal("on", "support", "block") in leaves[0].literals + leaves[-1].literals


def test_forbidden_cells_are_no_evidence_and_the_rules_plan():
    trials = sampled(large_onto_small_cylinder, 3)
    trials += [Trials(Cell(m, Attributes("red", "triangle", "small")), 0, 3) for m in COMBOS]
    rules = learn_rate_tree(trials, state=False, forbidden=lambda cell: cell.target.shape == "triangle")
    assert len(rules) == 1
    blocks = (Block("b1", "blue", "square", "large"), Block("b2", "green", "cylinder", "small"))
    kb = KnowledgeBase(blocks, rules)
    initial = State.all_on_table(["b1", "b2"])
    assert kb.success_rate(initial, Action("b1", "b2")) == rate_of(rules[0])
    assert kb.success_rate(initial, Action("b2", "b1")) == 100


@pytest.mark.parametrize("seed", [0, 1])
def test_the_same_trials_give_the_same_rules(seed):
    trials = sampled(large_onto_small_cylinder, 2, seed)
    assert [r.text for r in learn_rate_tree(trials, state=False)] == [r.text for r in learn_rate_tree(trials, state=False)]


def test_a_path_that_takes_a_relation_first_still_reaches_a_geometry_pair():
    """The default depth, 5: "X larger than Y" is split on first here, so telling a large square on a
    small cylinder (0.28) from a medium one (0.46) takes the four attribute literals after it."""
    combos = [Attributes("red", s, z) for s in ("square", "cylinder") for z in ("small", "medium", "large")]
    order = {"small": 0, "medium": 1, "large": 2}

    def rate(m: Attributes, t: Attributes) -> float:
        if order[m.size] <= order[t.size]:
            return 1.0
        factors = [(t.shape == "cylinder", 0.8), (m.shape == "square", 0.8), (t.size == "small", 0.8),
                   (m.size == "large", 0.6)]
        r = 0.9
        for holds, factor in factors:  # each a little worse, within the one before
            if not holds:
                break
            r *= factor
        return r

    counts = {Cell(m, t): (round(400 * rate(m, t)), 400 - round(400 * rate(m, t))) for m in combos for t in combos}
    leaves = {leaf.literals: leaf for leaf in grow(counts, state=False)}
    path = (Literal("larger", "size", ""), Literal("y", "shape", "cylinder"), Literal("x", "shape", "square"),
            Literal("y", "size", "small"))
    assert leaves[(*path, Literal("x", "size", "large"))].mean == pytest.approx(0.28, abs=0.01)
    assert leaves[(*path, Literal("x", "size", "medium"))].mean == pytest.approx(0.46, abs=0.01)
    assert path in {leaf.literals for leaf in grow(counts, state=False, depth=4)}  # four: the two pooled
