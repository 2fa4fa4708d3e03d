"""Causal laws from failed puts (learner.causal): hand-made evidence, both adapters, the rule file."""

from __future__ import annotations

from kb.features import put_features
from kb.knowledge_base import KnowledgeBase
from kb.rule_kinds import dormant
from kb.rules import format_rules, parse_rules
from kb.types import TABLE, Action, Block, Rule, State
from learner.causal import Failure, failures_from_memory, failures_from_model, learn_laws
from learner.memory import Observed, TransitionMemory, signature
from learner.outcomes import OutcomeModel

TRIANGLE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
BALL = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,ball), step(I)."
RED_ON_BLUE = "-occurs(put(X,Y),I) :- block(X), block_color(Y,blue), block_color(X,red), step(I)."
BLOCKS = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "square"),
          Block("b4", "green", "ball"))
NAMES = [b.name for b in BLOCKS]
START = State.all_on_table(NAMES)
TOWER = State.from_mapping({"b1": "table", "b2": "table", "b3": "b1", "b4": "table"})
BALL_ON_BLOCK = State.from_mapping({"b1": "table", "b2": "table", "b3": "table", "b4": "b3"})
BLUE_ON_RED = State.from_mapping({"b1": "b2", "b2": "table", "b3": "table", "b4": "table"})


def rule(text: str) -> Rule:
    (parsed,) = parse_rules(text, source="test", origin="learned")
    return parsed


def fail(state: State, action: str, role: str | None, count: int = 1) -> Failure:
    return Failure(BLOCKS, state, Action.parse(action), role, count)


def test_failures_that_agree_on_the_table_give_the_table_law_with_its_evidence():
    failures = [fail(START, "put(b3,b2)", "table", 2), fail(TOWER, "put(b3,b2)", "table"),
                fail(START, "put(b1,b3)", "table")]  # the last one: no rule here covers it
    (law,) = learn_laws(failures, [rule(TRIANGLE)])
    assert law.text == ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block(X), block_shape(Y,triangle), "
                        "step(I).")
    assert law.origin == "learned" and law.is_law
    assert law.comments[0] == f"causal law: where a put ends that this rule forbids: {TRIANGLE}"
    assert law.comments[1] == "support 3 observed failures (2 puts), all ending on the table"
    assert law.comments[2].startswith("e.g. put(b3,b2) in ")
    assert dormant(law, [rule(TRIANGLE)])  # the rule forbids every put the law speaks of


def test_support_and_origin_roles_give_their_heads():
    (support,) = learn_laws([fail(BALL_ON_BLOCK, "put(b1,b4)", "support", 2)], [rule(BALL)])
    assert support.text == ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(Y,L),I), block(X), "
                            "block_shape(Y,ball), step(I).")
    assert support.comments[1] == "support 2 observed failures (1 put), all ending where the target stood"
    (origin,) = learn_laws([fail(BLUE_ON_RED, "put(b1,b3)", "origin")], [rule(RED_ON_BLUE)])
    assert origin.text == ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(X,L),I), block(X), "
                           "block_color(Y,blue), block_color(X,red), step(I).")
    kb = KnowledgeBase(BLOCKS, [rule(RED_ON_BLUE), origin])
    assert kb.predict(BLUE_ON_RED, Action("b1", "b3")) == BLUE_ON_RED  # the block stays where it was


def test_roles_that_one_literal_tells_apart_give_one_law_each():
    failures = [fail(START, "put(b1,b4)", "table", 2), fail(TOWER, "put(b1,b4)", "table"),
                fail(BALL_ON_BLOCK, "put(b1,b4)", "support")]
    on_table, on_block = learn_laws(failures, [rule(BALL)])
    assert on_table.text == ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), holds(on(Y,table),I), block(X), "
                             "block_shape(Y,ball), step(I).")
    assert on_table.comments[1] == ("support 3 observed failures (2 puts) where the target stands on the table, "
                                    "all ending on the table; the rule's other failures: 1 where the target stood")
    assert on_block.text == ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(Y,L),I), holds(on(Y,B),I), "
                             "block(B), block(X), block_shape(Y,ball), step(I).")
    kb = KnowledgeBase(BLOCKS, [rule(BALL), on_table, on_block])
    assert kb.planning_laws == ()
    assert kb.predict(TOWER, Action("b3", "b4")) == TOWER.apply(Action("b3", "table"))


def test_roles_split_by_an_attribute_when_the_support_does_not_tell():
    blocks = (Block("b1", "red", "square"), Block("b2", "blue", "square"), Block("b3", "green", "triangle"))
    start = State.all_on_table(["b1", "b2", "b3"])
    off = State.from_mapping({"b1": "table", "b2": "b1", "b3": "table"})
    failures = [Failure(blocks, start, Action("b1", "b3"), "table", 2),
                Failure(blocks, off, Action("b2", "b3"), "origin", 1)]
    laws = learn_laws(failures, [rule(TRIANGLE)])
    assert [law.text for law in laws] == [
        ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_color(X,red), block(X), block_shape(Y,triangle), "
         "step(I)."),
        ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(X,L),I), block_color(X,blue), block(X), "
         "block_shape(Y,triangle), step(I)."),
    ]


def test_roles_no_literal_tells_apart_give_no_law():
    # the same put, two outcomes: nothing in the rule language separates them
    failures = [fail(START, "put(b1,b2)", "table"), fail(START, "put(b1,b2)", "origin")]
    assert learn_laws(failures, [rule(TRIANGLE)]) == []
    # failures that ended elsewhere (another block moved) say nothing about where the block lands
    assert learn_laws([fail(START, "put(b1,b2)", None, 3)], [rule(TRIANGLE)]) == []
    # ... but do not hide a role that a literal tells apart from them
    mixed = [fail(START, "put(b1,b2)", None), fail(TOWER, "put(b3,b2)", "table")]
    (law,) = learn_laws(mixed, [rule(TRIANGLE)])
    assert "block_color(X,blue)" in law.text and law.text.startswith("holds(on(X,table),I+1)")


def test_the_role_most_failures_show_gives_the_law_when_no_literal_tells_the_roles_apart():
    # the same put mostly ends on the table, once it moved another block too (role None): the table is the
    # likeliest outcome, and the intended effect (what the KB predicts without a law) is none
    failures = [fail(START, "put(b1,b2)", "table", 3), fail(START, "put(b1,b2)", None)]
    (law,) = learn_laws(failures, [rule(TRIANGLE)])
    assert law.text == ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block(X), block_shape(Y,triangle), "
                        "step(I).")
    assert law.comments[1] == ("support 3 of the rule's 4 observed failures (1 put), ending on the table; no literal "
                               "tells them from the others: 1 elsewhere")
    even = [fail(START, "put(b1,b2)", "table", 2), fail(START, "put(b1,b2)", None, 2)]
    assert learn_laws(even, [rule(TRIANGLE)]) == []  # half is no majority
    assert learn_laws(failures, [rule(TRIANGLE)], min_support=4) == []


def test_min_support_and_what_is_passed_over():
    failures = [fail(START, "put(b3,b2)", "table")]
    assert learn_laws(failures, [rule(TRIANGLE)], min_support=2) == []
    assert len(learn_laws(failures * 2, [rule(TRIANGLE)], min_support=2)) == 1
    table_rule = rule("-occurs(put(X,table),I) :- block_color(X,red), step(I).")
    existing = learn_laws(failures, [rule(TRIANGLE)])
    assert learn_laws([*failures, fail(START, "put(b1,table)", "origin")], [table_rule, *existing]) == []
    assert learn_laws([], [rule(TRIANGLE)]) == []
    # two rules, one law each, in the order of the rules; a put covered by both counts for both
    both = learn_laws([fail(START, "put(b1,b2)", "table"), fail(BLUE_ON_RED, "put(b1,b3)", "table")],
                      [rule(RED_ON_BLUE), rule(TRIANGLE)])
    assert [law.comments[0].split(": ", 2)[-1] for law in both] == [RED_ON_BLUE, TRIANGLE]


def test_rules_that_read_the_state_get_laws_and_rules_that_read_other_steps_none():
    on_block = rule("-occurs(put(X,Y),I) :- block(X), holds(on(Y,Z),I), block(Z), step(I).")
    (law,) = learn_laws([fail(TOWER, "put(b4,b3)", "table")], [on_block])
    assert law.text == ("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block(X), holds(on(Y,Z),I), block(Z), "
                        "step(I).")
    assert KnowledgeBase(BLOCKS, [law]).predict(TOWER, Action("b4", "b3")) == TOWER.apply(Action("b4", "table"))
    later = rule("-occurs(put(X,Y),I) :- block(X), block(Y), step(I), step(J), J = I+1, holds(on(Y,table),J).")
    assert learn_laws([fail(START, "put(b1,b3)", "table")], [later]) == []


def test_laws_go_to_learned_lp_and_load_back(tmp_path):
    from kb.rules import load_rule_file, save_rule_file

    rules = [rule(TRIANGLE)]
    laws = learn_laws([fail(START, "put(b3,b2)", "table", 4)], rules)
    path = tmp_path / "learned.lp"
    save_rule_file(path, rules + laws)
    text = path.read_text()
    assert "% support 4 observed failures (1 put), all ending on the table\n% e.g. put(b3,b2) in " in text
    assert text.index("support 4") < text.index("holds(on(X,table),I+1)")
    loaded = load_rule_file(path)
    assert [r.text for r in loaded] == [r.text for r in rules + laws]
    assert [r.comments for r in loaded][1] == laws[0].comments and format_rules(loaded) == text
    kb = KnowledgeBase(BLOCKS, loaded)
    assert [r.text for r in kb.laws] == [law.text for law in laws] and kb.planning_laws == ()
    assert kb.predict(START, Action("b3", "b2")) == START  # b3 ends on the table, where it was


# --- the adapters -------------------------------------------------------------------------------


def observed(after: State, succeeded: bool) -> Observed:
    return Observed(after, -1.0 if not succeeded else 0.0, succeeded, False)


def test_failures_from_the_relational_outcome_model():
    model = OutcomeModel()
    by_name = {b.name: b for b in BLOCKS}
    high = State.from_mapping({"b1": "table", "b2": "b1", "b3": "table", "b4": "table"})  # the triangle on b1
    puts = [(START, "put(b3,b2)", START), (TOWER, "put(b3,b2)", TOWER.apply(Action("b3", "table"))),
            (high, "put(b3,b2)", high), (START, "put(b1,b3)", START.apply(Action("b1", "b3"))),
            (START, "put(b1,table)", START)]
    for state, text, after in puts:
        action = Action.parse(text)
        succeeded = after == state.apply(action)
        model.file(put_features(by_name, state, action), BLOCKS, state, action, observed(after, succeeded))
    found = failures_from_model(model)
    assert sorted((f.action, f.role, f.count) for f in found) == [
        (Action("b3", "b2"), "table", 1), (Action("b3", "b2"), "table", 2)]
    assert all(f.blocks == tuple(sorted(BLOCKS)) for f in found)
    (law,) = learn_laws(found, [rule(TRIANGLE)])
    assert law.comments[1] == "support 3 observed failures (2 puts), all ending on the table"


def test_failures_from_the_tabular_memory():
    memory = TransitionMemory()
    sig = signature(BLOCKS)
    memory.store(sig, START, Action("b3", "b2"), observed(START, False))
    memory.store(sig, START, Action("b3", "b2"), observed(START, False))
    memory.store(sig, TOWER, Action("b3", "b2"), observed(TOWER.apply(Action("b3", "table")), False))
    memory.store(sig, START, Action("b1", "b3"), observed(START.apply(Action("b1", "b3")), True))
    memory.store(sig, TOWER, Action("b3", TABLE), observed(TOWER, False))  # onto the table: not a put onto a block
    pushed = State.from_mapping({"b1": "table", "b2": "table", "b3": "table", "b4": "table"})
    memory.store(sig, BALL_ON_BLOCK, Action("b1", "b4"), observed(pushed, False))  # b4 moved too: role None
    found = failures_from_memory(memory)
    assert sorted((str(f.action), f.role, f.count) for f in found) == [
        ("put(b1,b4)", None, 1), ("put(b3,b2)", "table", 1), ("put(b3,b2)", "table", 2)]
    assert learn_laws(found, [rule(BALL)]) == []
    (law,) = learn_laws(found, [rule(TRIANGLE), rule(BALL)])
    assert law.comments[1] == "support 3 observed failures (2 puts), all ending on the table"
