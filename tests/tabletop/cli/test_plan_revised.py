"""``tabletop plan --kb learned.lp`` plans with the run's final KB: the known rules the run revised
(named in the file's header, ``kb.rules.revised_header``) are left out, as the run left them out; so do
``tabletop run --kb``, ``tabletop.run(kb=...)`` and the Gymnasium mask's ``kb=``."""

from __future__ import annotations

from kb.rules import format_rules, parse_rules, read_kb_file, revised_header, revised_known
from kb.types import Action
from tabletop.api import load
from tabletop.cli.plan import plan_payload, text_lines
from tabletop.kb_mask import KbMask, read_kb

NOTHING_ON_RED = "-occurs(put(X,Y),I) :- block(X), block_color(Y,red), step(I)."
TRIANGLE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
REVISED = [{"rule": NOTHING_ON_RED, "reason": "a put it forbids succeeded", "evidence": "1 of 1 cell (2 of 2 trials)"}]


def test_the_header_names_the_revised_rules_and_reads_back():
    text = format_rules(parse_rules(TRIANGLE, source="t"), revised_header(REVISED))
    assert revised_known(text) == [NOTHING_ON_RED]
    assert revised_known(format_rules(parse_rules(TRIANGLE, source="t"))) == []
    # only the header counts: the same words in a rule's own comments later on do not
    late = format_rules(parse_rules(TRIANGLE, source="t")) + f"\n% revised known rule: {NOTHING_ON_RED} (x)\n{TRIANGLE}\n"
    assert revised_known(late) == []


def test_plan_with_a_runs_learned_rules_leaves_the_revised_known_rule_out(tmp_path):
    learned = tmp_path / "learned.lp"
    learned.write_text(format_rules(parse_rules(TRIANGLE, source="t"), revised_header(REVISED)))
    without = plan_payload("wrong-known-rule")
    assert without["reachable"] is False and "dropped_known" not in without  # the wrong rule blocks every way
    payload = plan_payload("wrong-known-rule", [learned])
    assert payload["reachable"] is True and payload["dropped_known"] == [NOTHING_ON_RED]
    assert payload["plan"][-1].startswith("put(b2,")  # the triangle on top
    assert any("left out (revised by the run)" in line for line in text_lines(payload))


def test_every_reader_of_kb_leaves_the_revised_known_rule_out(tmp_path):
    learned = tmp_path / "learned.lp"
    text = format_rules(parse_rules(TRIANGLE, source="t"), revised_header(REVISED))
    learned.write_text(text)
    rules, revised = read_kb_file(learned)
    assert [r.text for r in rules] == [TRIANGLE] and revised == [NOTHING_ON_RED]
    assert read_kb([learned, TRIANGLE])[1] == [NOTHING_ON_RED] == read_kb(text)[1]
    scene = load("wrong-known-rule")
    assert [r.text for r in scene.known_rules] == [NOTHING_ON_RED]
    assert [r.text for r in scene.with_known_rules(rules, revised).known_rules] == [TRIANGLE]
    assert [r.text for r in scene.with_known_rules(rules).known_rules] == [NOTHING_ON_RED, TRIANGLE]
    told, relearned = KbMask(scene), KbMask(scene, kb=learned)
    onto_red = Action.parse("put(b3,b1)")  # the blue rectangle onto the red square
    assert told(scene.initial)[told.actions.index(onto_red)] == 0
    assert relearned(scene.initial)[relearned.actions.index(onto_red)] == 1
    assert {r.text for r in relearned.rules} == {TRIANGLE}
