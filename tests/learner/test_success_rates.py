"""Outcome probabilities from physics trials (learner.success_rates): hand-made evidence, the posterior,
both adapters, and the rules in a knowledge base."""

from __future__ import annotations

import pytest

from kb.features import put_features
from kb.knowledge_base import KnowledgeBase
from kb.rule_kinds import rate_of
from kb.rules import format_rules, parse_rules
from kb.types import TABLE, Action, Attributes, Block, Cell, State
from learner.memory import Observed, TransitionMemory, signature
from learner.outcomes import OutcomeModel
from learner.success_rates import (
    Trials,
    beta_cdf,
    beta_quantile,
    learn_success_rates,
    posterior,
    trials_from_memory,
    trials_from_model,
    uncertain,
)

SQUARES = [Attributes(c, "square") for c in ("red", "blue")]
CYLINDERS = [Attributes(c, "cylinder", "small") for c in ("red", "blue", "green")]
BALLS = [Attributes(c, "ball") for c in ("red", "blue")]


def grid(moved, targets, successes, failures) -> list[Trials]:
    return [Trials(Cell(m, t), successes, failures) for m in moved for t in targets]


# --- the posterior ------------------------------------------------------------------------------


def test_beta_quantiles_are_exact_for_integer_parameters():
    assert beta_cdf(0.5, 1, 1) == pytest.approx(0.5) and beta_cdf(0.3, 2, 1) == pytest.approx(0.09)
    assert beta_quantile(0.05, 6, 6) == pytest.approx(0.2713, abs=1e-4)  # Beta(6,6), as scipy gives it
    assert beta_quantile(0.95, 6, 6) == pytest.approx(0.7287, abs=1e-4)
    p = posterior(4, 6)
    assert p.mean == pytest.approx(5 / 12) and p.low < p.mean < p.high and p.trials == 10


@pytest.mark.parametrize("s, f, expected", [
    (5, 5, True), (4, 6, True), (20, 30, True), (2, 3, True),
    (2, 2, False),   # fewer than 5 trials
    (9, 1, False),   # the interval reaches above 0.9: nearly always works
    (1, 9, False),   # ... below 0.1: nearly always fails
    (10, 0, False), (0, 10, False),
])
def test_a_cell_is_uncertain_when_its_interval_lies_between_the_bounds(s, f, expected):
    assert uncertain(posterior(s, f)) is expected


# --- learning -----------------------------------------------------------------------------------


def test_one_uncertain_shape_gives_one_general_rule_with_its_evidence():
    trials = grid(SQUARES, CYLINDERS, 4, 6) + grid(SQUARES, SQUARES, 10, 0)
    (rule,) = learn_success_rates(trials)
    assert rule.text == "p_success(put(X,Y),40,I) :- block(X), block_shape(Y,cylinder), step(I)."
    assert rule.origin == "learned" and rule.is_p_success and rate_of(rule) == 40  # (1+24)/(2+60)
    assert rule.comments[0] == "success rate 40 %: target shape cylinder"
    assert "group 40 %: 6 uncertain cells; evidence over the 6 observed cells covered" in rule.comments[1] and "60 trials, 24 successes" in rule.comments[1]
    assert "posterior mean 0.40, interval [0.30, 0.51]" in rule.comments[1]
    assert rule.comments[2].startswith("covers: ")
    assert parse_rules(format_rules([rule]), source="learned.lp")[0].comments == rule.comments


def test_two_rates_give_two_rules_lowest_first():
    trials = grid(SQUARES, CYLINDERS, 4, 6) + grid(SQUARES, BALLS, 7, 3) + grid(SQUARES, SQUARES, 10, 0)
    rules = learn_success_rates(trials)
    assert [r.text for r in rules] == [
        "p_success(put(X,Y),40,I) :- block(X), block_shape(Y,cylinder), step(I).",
        "p_success(put(X,Y),69,I) :- block(X), block_shape(Y,ball), step(I).",  # (1+28)/(2+40)
    ]
    assert rules[1].comments[1].startswith("group 70 %: 4 uncertain cells")


def test_a_cell_of_a_clearly_different_rate_is_not_covered_but_a_cell_with_few_trials_is():
    trials = (grid(SQUARES, CYLINDERS[1:], 4, 6)                   # blue and green cylinders: 40 %
              + [Trials(Cell(m, CYLINDERS[0]), 10, 0) for m in SQUARES]  # red cylinders always hold
              + [Trials(Cell(SQUARES[0], Attributes("blue", "cylinder", "medium")), 1, 0)]  # one trial: no say
              + grid(SQUARES, SQUARES, 10, 0))
    rules = learn_success_rates(trials)
    # no conjunction says "cylinder, not red": one rule per colour (the pooled rates: the blue one also
    # covers the medium blue cylinder's one success)
    assert [r.text for r in rules] == [
        "p_success(put(X,Y),41,I) :- block(X), block_color(Y,green), step(I).",
        "p_success(put(X,Y),43,I) :- block(X), block_color(Y,blue), block_shape(Y,cylinder), step(I).",
    ]
    kb_rules = [parse_rules(r.text, source="t")[0] for r in rules]
    for target in CYLINDERS[1:]:
        assert 40 <= _rate(kb_rules, SQUARES[0], target) <= 43
    assert _rate(kb_rules, SQUARES[0], CYLINDERS[0]) == 100  # the red one is not covered
    assert _rate(kb_rules, SQUARES[0], SQUARES[1]) == 100


def test_nothing_uncertain_learns_nothing():
    assert learn_success_rates(grid(SQUARES, SQUARES, 10, 0) + grid(SQUARES, CYLINDERS, 0, 10)) == []
    assert learn_success_rates(grid(SQUARES, CYLINDERS, 2, 2)) == []  # 4 trials a cell: too few
    assert learn_success_rates(grid(SQUARES, CYLINDERS, 2, 2), min_trials=4) != []
    assert learn_success_rates([]) == []


def test_where_the_target_stands_is_read_with_state_literals_and_pooled_without():
    on_table = [Trials(Cell(m, t), 4, 6) for m in SQUARES for t in SQUARES]
    on_block = [Trials(Cell(m, t, Attributes("green", "square"), 2), 10, 0) for m in SQUARES for t in SQUARES]
    (rule,) = learn_success_rates(on_table + on_block)
    assert rule.text == "p_success(put(X,Y),40,I) :- block(X), holds(on(Y,table),I), step(I)."
    # without the state's literals the two contexts pool: 56 successes in 80 trials, 70 %
    (pooled,) = learn_success_rates(on_table + on_block, state=False)
    assert rate_of(pooled) == 70 and "holds" not in pooled.text


def test_the_trials_of_forbidden_puts_are_no_evidence_of_a_rate():
    large, cylinder = Attributes("blue", "square", "large"), Attributes("green", "cylinder", "small")
    triangles = [Attributes(c, "triangle", "small") for c in ("red", "green", "blue")]
    trials = ([Trials(Cell(large, cylinder), 10, 10)]                     # half of the time
              + [Trials(Cell(large, t), 0, 3) for t in triangles]         # what the triangle rule forbids
              + [Trials(Cell(Attributes("red", "square", "small"), cylinder), 10, 0)])
    (blind,) = learn_success_rates(trials)
    assert rate_of(blind) == 39 and "3 observed cells covered: 26 trials" in blind.comments[1]  # pulled down
    (rule,) = learn_success_rates(trials, forbidden=lambda cell: cell.target.shape == "triangle")
    assert rule.text == "p_success(put(X,Y),50,I) :- block(X), block(Y), block_color(X,blue), step(I)."
    assert "1 observed cell covered: 20 trials, 10 successes" in rule.comments[1]


def test_puts_onto_the_table_are_left_out():
    assert learn_success_rates([Trials(Cell(SQUARES[0], None), 4, 6)]) == []


def _rate(rules, moved: Attributes, target: Attributes) -> int:
    blocks = (Block("x", *moved), Block("y", *target))
    return KnowledgeBase(blocks, rules).success_rate(State.all_on_table(["x", "y"]), Action("x", "y"))


# --- adapters -----------------------------------------------------------------------------------

BLOCKS = (Block("b1", "red", "square"), Block("b2", "blue", "cylinder", "small"), Block("b3", "green", "square"),
          Block("b4", "blue", "cylinder", "small"))
BY_NAME = {b.name: b for b in BLOCKS}
NAMES = [b.name for b in BLOCKS]
START = State.all_on_table(NAMES)


def _observe(state: State, action: Action, succeeded: bool) -> Observed:
    after = state.apply(action) if succeeded else state.apply(Action(action.block, TABLE))
    return Observed(after, 0.0, succeeded, False)


def test_trials_from_memory_pool_concrete_puts_by_cell():
    memory = TransitionMemory()
    sig = signature(BLOCKS)
    for k in range(10):  # put(b1,b2) and put(b1,b4): same cell (red square onto small blue cylinder)
        action = Action("b1", "b2" if k % 2 else "b4")
        memory.store(sig, START, action, _observe(START, action, k < 4))
    memory.store(sig, START, Action("b1", TABLE), _observe(START, Action("b1", TABLE), True))
    (trials,) = trials_from_memory(memory)
    assert trials.cell == Cell(BLOCKS[0].attrs, BLOCKS[1].attrs) and (trials.successes, trials.failures) == (4, 6)
    (rule,) = learn_success_rates(trials_from_memory(memory))
    assert rate_of(rule) == 42 and rule.comments[1].startswith("group 40 %: 1 uncertain cell; evidence over the 1 observed cell covered")  # (1+4)/(2+10)


def test_trials_from_model_read_each_abstract_transition():
    model = OutcomeModel(verify_trials=20)
    action = Action("b3", "b2")
    features = put_features(BY_NAME, START, action)
    for k in range(10):
        model.record(features, succeeded=k < 5, role=None if k < 5 else "table", physical=True, reward=0.0,
                     goal_reached=False, example=(BLOCKS, START, action))
    model.record(features, succeeded=True, role=None, physical=False, reward=0.0, goal_reached=False)  # no evidence
    (trials,) = trials_from_model(model)
    assert trials.cell == Cell(BLOCKS[2].attrs, BLOCKS[1].attrs, TABLE, 1)
    assert (trials.successes, trials.failures) == (5, 5)
    (rule,) = learn_success_rates(trials_from_model(model))
    assert rate_of(rule) == 50
    kb = KnowledgeBase(BLOCKS, [rule])
    assert kb.success_rate(START, action) == 50
