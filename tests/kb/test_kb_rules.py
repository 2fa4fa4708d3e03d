"""Rule parsing, validation and rule files (kb.rules)."""

from __future__ import annotations

import os

import pytest

from kb.errors import InputError
from kb.rules import format_rules, load_rule_file, parse_rules, rule_shape, save_rule_file, validate_rules
from kb.types import Rule
from tests.kb.rulebook import TRIANGLE, refuse


def test_contract_rule_parses_with_comments_and_origin():
    text = "% utility -3.2\n% scenes: seed\n" + TRIANGLE + "\n\n% unrelated\n\n" + TRIANGLE.replace("triangle", "ball")
    rules = parse_rules(text, source="f.lp", origin="learned")
    assert [r.text for r in rules] == [TRIANGLE, TRIANGLE.replace("triangle", "ball")]
    assert rules[0].comments == ("utility -3.2", "scenes: seed")
    assert rules[1].comments == ()  # a blank line separates the comment from the rule
    assert all(r.origin == "learned" for r in rules)


def test_multiline_rule_and_two_rules_on_one_line():
    rules = parse_rules("-occurs(put(X,Y),I) :-\n    block(X),\n    block_shape(Y,ball), step(I).\n"
                        f"{TRIANGLE} {TRIANGLE.replace('triangle', 'cylinder')}", source="f.lp")
    assert rules[0].text == "-occurs(put(X,Y),I) :- block(X), block_shape(Y,ball), step(I)."
    assert len(rules) == 3


@pytest.mark.parametrize("text, word", [
    ('#script (python)\nimport os\nos.system("true")\n#end.', "#script"),
    ('#include "other.lp".', "#include"),
    ("#external holds(on(b1,table),0).", "#external"),
    ("#program step(t).", "#program"),
    ("#const n = 3.", "#const"),
    ("#show block/1.", "#show"),
    ("#minimize { 1,X : block(X) }.", "#minimize"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), #count { Z : block(Z) } > 2.", "#count"),
])
def test_directives_are_refused_before_clingo_sees_them(text, word):
    err = refuse(text)
    assert word in err.message and err.where == "line 1"


def test_include_never_opens_the_file(tmp_path):
    secret = tmp_path / "secret.lp"
    secret.write_text("this is not ASP at all (((")
    err = refuse(f"% comment\n{TRIANGLE}\n#include \"{secret}\".")
    assert "#include" in err.message and err.where == "line 3"
    assert "syntax" not in err.message


def test_hash_inside_comments_and_strings_is_fine():
    rules = parse_rules(f'% #script is mentioned here\n%* and #include here *%\n{TRIANGLE}', source="f.lp")
    assert len(rules) == 1


@pytest.mark.parametrize("text, fragment", [
    ("holds(on(b1,table),0).", "may only derive -occurs"),
    (":- block(X), block_shape(X,ball).", "integrity constraints"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), near(X,Y).", "near/2 is not in the vocabulary"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), block_shape(X).", "block_shape/1"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), occurs(put(Y,X),I).", "occurs/2 may only appear in the head"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), holds(clear(Y),I).", "the only fluent is on"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), -holds(on(X,Y),I).", "classical negation"),
    ("-occurs(move(X,Y),I) :- block(X), loc(Y), step(I).", "must be put(X,Y)"),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), @danger(X) = 1.", "external function"),
    ("-occurs(put(X,Y),I) ; -occurs(put(Y,X),I) :- block(X), block(Y), step(I).", "disjunctive"),
    ("{ -occurs(put(X,Y),I) } :- block(X), block(Y), step(I).", "choice"),
    # an interval binds variables outside the vocabulary and grounds over ranges (this one: 10^9 rules)
    ("-occurs(put(X,Y),I) :- X = 1..1000, Y = 1..1000, I = 1..1000.", "intervals (a..b) are not allowed"),
    ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I), block_color(X,(red;blue)).", "pools (a;b)"),
    # a value no scenario can give a block: the rule could never fire (a typo)
    ("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangel), step(I).", "triangel is not a shape (known: square"),
    ('-occurs(put(X,Y),I) :- block(X), block_color(Y,"red"), step(I).', '"red" is not a colour'),
    ("-occurs(put(X,Y),I) :- block(X), not block_size(Y,huge), block(Y), step(I).", "huge is not a size"),
    ("-occurs(put(X,Y),I) :- block(X), block_size(X,Z), smaller(big,Z), block(Y), step(I).", "big is not a size"),
])
def test_rules_outside_the_vocabulary_are_refused(text, fragment):
    assert fragment in refuse(text).message


def test_unsafe_rule_is_refused_with_the_variable_and_line():
    err = refuse(f"{TRIANGLE}\n-occurs(put(X,Y),I) :- block(X), step(I).")
    assert err.where == "line 2"
    assert "unsafe variable Y" in err.message


def test_negated_literal_does_not_bind():
    err = refuse("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), not holds(on(Z,Y),I).")
    assert "unsafe variable Z" in err.message


def test_syntax_error_names_the_line():
    err = refuse(f"{TRIANGLE}\n-occurs(put(X,Y),I) :- block(X) loc(Y).")
    assert err.where == "line 2" and "syntax error" in err.message


def test_scenario_location_is_used_when_given():
    err = refuse("-occurs(put(X,Y),I) :- block(X), step(I).", where="rules.known[0]")
    assert err.line() == "f.lp: rules.known[0]: unsafe variable Y: every variable must occur in a positive " \
                         "body atom, e.g. block(X), loc(Y), step(I)"


def test_error_is_one_line():
    err = refuse("-occurs(put(X,Y),I) :- block(X),\n step(I),\n Q = 1.\n")
    assert "\n" not in err.line()


def test_rule_shape_state_independence():
    assert rule_shape(Rule(TRIANGLE)).state_independent
    assert not rule_shape(Rule("-occurs(put(X,Y),I) :- block(X), holds(on(X,Y),I).")).state_independent
    assert not rule_shape(Rule("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), I < 2.")).state_independent


@pytest.mark.parametrize("text, reads", [
    (TRIANGLE, False),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), holds(on(X,Z),I), block_color(Z,blue), step(I).", False),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), I < 2.", True),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), holds(on(X,Z),0), block_color(Z,blue), step(I).", False),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), holds(on(X,Z),J), step(I), J = I - 1.", True),
    ("-occurs(put(X,table),I) :- block(X), step(I), holds(on(X,Z),0), not holds(on(X,Z),1).", True),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), step(J), J < 2, holds(on(X,table),J).", True),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), step(3).", True),
    ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), holds(on(X,I),I).", True),
])
def test_rule_shape_says_which_rules_read_the_step(text, reads):
    assert rule_shape(Rule(text)).reads_step is reads



def test_the_head_step_must_be_a_variable():
    # a constant or an interval in the head would ground per step number (0..50000000 never ends)
    for head in ("0", "0..50000000"):
        with pytest.raises(InputError, match="step in the head must be a variable"):
            rule_shape(Rule(f"-occurs(put(X,Y),{head}) :- block(X), loc(Y)."))


def test_validate_rules_checks_rules_made_by_hand():
    assert validate_rules([Rule(TRIANGLE), Rule(TRIANGLE, origin="learned")]) == (Rule(TRIANGLE),)
    with pytest.raises(InputError, match="unsafe"):
        validate_rules([Rule("-occurs(put(X,Y),I) :- block(X), step(I).")])
    with pytest.raises(InputError, match="exactly one rule"):
        validate_rules([Rule(TRIANGLE + " " + TRIANGLE.replace("triangle", "ball"))])
    with pytest.raises(InputError, match="#script"):
        validate_rules([Rule("#script (python) #end")])


def test_rule_file_round_trip(tmp_path):
    rules = [Rule(TRIANGLE, origin="learned", comments=("utility -4.0", "support 3 cells")),
             Rule(TRIANGLE.replace("triangle", "ball"))]
    path = tmp_path / "learned.lp"
    save_rule_file(path, rules, header=["learned by a test"])
    text = path.read_text()
    assert text.startswith("% learned by a test\n\n% utility -4.0\n% support 3 cells\n" + TRIANGLE)
    loaded = load_rule_file(path)
    assert [r.text for r in loaded] == [r.text for r in rules]
    assert [r.comments for r in loaded] == [r.comments for r in rules]
    assert all(r.origin == str(path) for r in loaded)
    assert os.listdir(tmp_path) == ["learned.lp"]  # no temporary file left behind
    assert format_rules([]) == ""


def test_save_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    path = tmp_path / "kb.lp"
    save_rule_file(path, [Rule(TRIANGLE)])
    before = path.read_text()

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        save_rule_file(path, [Rule(TRIANGLE.replace("triangle", "ball"))])
    assert path.read_text() == before
    assert os.listdir(tmp_path) == ["kb.lp"]  # the temporary file is removed


def test_load_rule_file_errors_name_file_and_line(tmp_path):
    path = tmp_path / "bad.lp"
    path.write_text(f"% fine\n{TRIANGLE}\n#script (python)\n#end.\n")
    with pytest.raises(InputError) as info:
        load_rule_file(path)
    assert info.value.source == str(path) and info.value.where == "line 3"
    with pytest.raises(InputError, match="no such file"):
        load_rule_file(tmp_path / "missing.lp")


def test_nested_block_comments_inside_a_rule_are_one_comment_as_clingo_reads_them():
    (rule,) = parse_rules("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I) "
                          "%* a %* nested *% , block_color(X,blue) *%\n.", source="f.lp")
    assert rule.text == "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I) ."
    assert "#include" not in parse_rules('%* %* *% #include "x". *%\n' + TRIANGLE, source="f.lp")[0].text
