"""Legal actions and forbids (KnowledgeBase.legal_actions, .forbids, .rules_forbid)."""

from __future__ import annotations

import numpy as np
import pytest

from kb.knowledge_base import KnowledgeBase, legal_actions_one_shot
from kb.types import TABLE, Action, Block, State
from tests.kb.blocksworld import domain_moves, random_state
from tests.kb.rulebook import BIGGER_ON_SMALLER, OFF_BLUE, TRIANGLE, allowed_by, random_blocks, rules

RULE_SETS = [(), (TRIANGLE,), (TRIANGLE, BIGGER_ON_SMALLER), (OFF_BLUE, BIGGER_ON_SMALLER)]


@pytest.mark.parametrize("texts", RULE_SETS)
def test_legal_actions_match_the_python_reading_on_random_states(texts):
    rng = np.random.default_rng(7)
    for n in (1, 2, 3, 5, 7):
        blocks = random_blocks(n, rng)
        kb = KnowledgeBase(blocks, rules(*texts), legal_cache_size=0)
        allowed = allowed_by(texts, blocks)
        for _ in range(25):
            state = random_state([b.name for b in blocks], rng)
            expected = [a for a in domain_moves(state) if allowed(a, state, 0)]
            assert kb.legal_actions(state) == expected, (texts, state)


def test_switching_states_in_place_agrees_with_a_fresh_control_per_query():
    rng = np.random.default_rng(11)
    blocks = random_blocks(6, rng)
    rs = rules(TRIANGLE, OFF_BLUE)
    kb = KnowledgeBase(blocks, rs, legal_cache_size=0)
    state = State.all_on_table([b.name for b in blocks])
    for _ in range(40):  # a random walk: consecutive queries differ in one block, as in learning
        legal = kb.legal_actions(state)
        assert legal == legal_actions_one_shot(blocks, rs, state)
        if not legal:
            break
        state = state.apply(legal[int(rng.integers(0, len(legal)))])


def test_cached_and_uncached_answers_are_the_same():
    rng = np.random.default_rng(3)
    blocks = random_blocks(5, rng)
    cached, uncached = KnowledgeBase(blocks, rules(TRIANGLE)), KnowledgeBase(blocks, rules(TRIANGLE), legal_cache_size=0)
    states = [random_state([b.name for b in blocks], rng) for _ in range(20)]
    for state in states + states:
        assert cached.legal_actions(state) == uncached.legal_actions(state)


def seed_blocks() -> list[Block]:
    return [Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle")]


def test_forbids_and_rules_forbid_on_the_seed_scene():
    kb = KnowledgeBase(seed_blocks(), rules(TRIANGLE))
    state = State.all_on_table(["b1", "b2", "b3"])
    assert kb.forbids(Action("b3", "b2"), state) and kb.rules_forbid(Action("b3", "b2"), state)
    assert not kb.forbids(Action("b3", "b1"), state) and not kb.rules_forbid(Action("b3", "b1"), state)
    assert kb.forbids(Action("b1", TABLE), state)  # already there: the domain forbids it ...
    assert not kb.rules_forbid(Action("b1", TABLE), state)  # ... but no rule does
    assert kb.forbids(Action("b1", "b1"), state)
    stacked = State.from_mapping({"b1": "table", "b2": "b1", "b3": "table"})
    assert kb.forbids(Action("b1", "b3"), stacked)  # b1 is not clear
    assert kb.forbids(Action("b3", "b1"), stacked)  # the target is not clear


def test_without_rules_only_the_domain_conditions_apply():
    kb = KnowledgeBase(seed_blocks())
    state = State.all_on_table(["b1", "b2", "b3"])
    assert kb.legal_actions(state) == domain_moves(state)
    assert len(kb.legal_actions(state)) == 6


def test_adding_rules_rebuilds_the_answers():
    kb = KnowledgeBase(seed_blocks())
    state = State.all_on_table(["b1", "b2", "b3"])
    assert Action("b1", "b2") in kb.legal_actions(state)
    kb.add_rules(rules(TRIANGLE))
    assert Action("b1", "b2") not in kb.legal_actions(state)
    assert [r.text for r in kb.rules] == [TRIANGLE]
    kb.add_rules(rules(TRIANGLE))  # the same rule again is not duplicated
    assert len(kb.rules) == 1


def test_bad_states_and_actions_are_refused():
    kb = KnowledgeBase(seed_blocks())
    with pytest.raises(ValueError, match="exactly the blocks"):
        kb.legal_actions(State.all_on_table(["b1", "b2"]))
    with pytest.raises(ValueError, match="cyclic"):
        kb.legal_actions(State.from_mapping({"b1": "b2", "b2": "b1", "b3": "table"}))
    with pytest.raises(ValueError, match="b3 already carries"):
        kb.legal_actions(State.from_mapping({"b1": "b3", "b2": "b3", "b3": "table"}))
    cycle = State.from_mapping({"b1": "b2", "b2": "b1", "b3": "table"})
    for ask in (kb.forbids, kb.rules_forbid):  # a put onto itself too: the state is checked first
        with pytest.raises(ValueError, match="cyclic"):
            ask(Action("b1", "b1"), cycle)
        with pytest.raises(TypeError, match="expected kb.types.State"):
            ask(Action("b1", "b2"), {"b1": "table"})
    with pytest.raises(ValueError, match="unknown block"):
        kb.forbids(Action("b9", "b1"), State.all_on_table(["b1", "b2", "b3"]))
    with pytest.raises(ValueError, match="duplicate"):
        KnowledgeBase([Block("b1", "red", "square"), Block("b1", "red", "square")])
