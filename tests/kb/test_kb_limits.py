"""The knowledge base's bounds (kb/limits.py, docs/limits.md) and its symmetry breaking (issue 17).

One test per reproducer: a refusal is exit code 2 with exactly one ``error:`` line and no
traceback, and comes at once (no grounding or solving to a time limit); 16 identical blocks
stack in well under the time limit; symmetry breaking never makes a plan longer.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kb.rules
from kb import planner
from kb.errors import InputError
from kb.knowledge_base import KnowledgeBase
from kb.limits import MAX_GROUND_INSTANCES, MAX_HORIZON, MAX_RULE_FILE_BYTES, MAX_RULE_INTEGER
from kb.rules import ground_estimate, load_rule_file, parse_rules, validate_rules
from kb.types import TABLE, Block, Goal, Rule, State
from tests.kb.blocksworld import random_state, replay, shortest_horizon
from tests.kb.rulebook import BIGGER_ON_SMALLER, EARLY_TABLE, OFF_BLUE, TRIANGLE, allowed_by, rules


def plan_cli(*args: str | Path, timeout: float = 60) -> subprocess.CompletedProcess:
    """``tabletop plan ARGS``. No stopwatch: before the bounds these ran into the 10 s solve limit (exit 1)
    or on past 30 s, so the exit code and the one error line are what tell the fix; timeouts are
    benchmarks' business (docs/performance.md), not tests'."""
    out = subprocess.run([sys.executable, "-m", "tabletop", "plan", *map(str, args)], capture_output=True,
                         text=True, timeout=timeout, check=False, stdin=subprocess.DEVNULL)
    return out


def assert_refused(out: subprocess.CompletedProcess, *fragments: str) -> str:
    assert out.returncode == 2, (out.returncode, out.stderr[-2000:])
    assert out.stdout == ""
    assert "Traceback" not in out.stderr and "PANIC" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out.stderr[-2000:]
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def scenario(path: Path, n: int, goal: str = "stack_all = true", known: list[str] = (), color=None) -> Path:
    parts = [f'name = "{path.stem}"']
    for i in range(1, n + 1):
        parts.append(f'[[block]]\nname = "b{i}"\ncolor = "{color(i) if color else "red"}"\nshape = "square"')
    parts.append(f"[goal]\n{goal}")
    if known:
        parts.append("[rules]\nknown = [" + ", ".join(f"'{r}'" for r in known) + "]")
    path.write_text("\n\n".join(parts) + "\n", encoding="utf-8")
    return path


def rule_file(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


# --- issue 17, reproducer 1: a non-ASCII constant ------------------------------------------------

NON_ASCII = "-occurs(put(X,Y),I) :- block(X), block_color(Y,rößt), step(I)."


def test_non_ascii_constant_in_a_scenario_is_refused_before_clingo(tmp_path):
    out = plan_cli(scenario(tmp_path / "umlaut.toml", 3, known=[NON_ASCII]))
    assert_refused(out, "rules.known[0]", "non-ASCII character U+00F6")


def test_non_ascii_constant_in_a_rule_file_is_refused_and_comments_may_hold_any(tmp_path):
    out = plan_cli("seed-triangle", "--kb", rule_file(tmp_path / "umlaut.lp", f"% fine: ß\n{NON_ASCII}\n"))
    assert_refused(out, "umlaut.lp: line 2", "U+00F6")
    fine = rule_file(tmp_path / "fine.lp", f"% rößt, ×, 🙂 in a comment\n%* and ß here *%\n{TRIANGLE}\n")
    assert len(load_rule_file(fine)) == 1
    with pytest.raises(InputError, match="control character U\\+0001"):
        parse_rules("-occurs(put(X,Y),I) :- block(X), block(Y), X != \x01, step(I).", source="t")
    with pytest.raises(InputError, match="U\\+00E9"):
        parse_rules('-occurs(put(X,Y),I) :- block(X), block(Y), X != "café", step(I).', source="t")


# --- reproducer 3, rule-file part: inputs with no end, and what is no rule file ------------------


@pytest.mark.parametrize("make, fragment", [
    (lambda tmp: Path("/dev/zero"), "not a regular file"),
    (lambda tmp: tmp, "a directory"),
    (lambda tmp: (os.mkfifo(tmp / "fifo"), tmp / "fifo")[1], "not a regular file"),
    (lambda tmp: rule_file(tmp / "big.lp", "%" * MAX_RULE_FILE_BYTES + "\n"), "at most 1048576 bytes"),
    (lambda tmp: (tmp / "latin1.lp").write_bytes(f"% a\n{TRIANGLE} % caf\xe9\n".encode("latin-1"))
     and tmp / "latin1.lp", "line 2: not UTF-8 text (byte 0xe9)"),
])
def test_rule_files_must_be_regular_utf8_files_of_at_most_a_mebibyte(tmp_path, make, fragment):
    path = make(tmp_path)
    out = plan_cli("seed-triangle", "--kb", path, "--json", timeout=30)
    assert_refused(out, str(path), fragment)
    with pytest.raises(InputError, match=fragment.split(" (")[0]):  # Gymnasium's kb= reads files the same way
        from tabletop.kb_mask import kb_rules

        kb_rules(str(path))


def test_the_null_device_is_an_empty_rule_file():
    assert load_rule_file(os.devnull) == []


# --- reproducer 5: rules too large to check or to ground --------------------------------------------


@pytest.mark.parametrize("text, fragment", [
    ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)" + ", block(X)" * 10_000 + ".\n",
     "line 1: a rule longer than 4096 characters"),
    ("".join(f"-occurs(put(X,Y),I) :- block(X), block(Y), step(I), I > {k % 1000}.\n" for k in range(10_000)),
     "line 1001: more than 1000 rules in one text"),
    ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)" + "".join(f", loc(V{k})" for k in range(10_000)) + ".\n",
     "line 1: a rule longer than 4096 characters"),
    ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)" + ", block(X)" * 70 + ".\n",
     "a rule body of 73 literals is not allowed: at most 64"),
    ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)" + "".join(f", loc(V{k})" for k in range(20)) + ".\n",
     "a rule with 23 variables is not allowed: at most 16"),
    ("".join(f"-occurs(put(X,Y),I) :- block(X), block(Y), step(I), I > {k}" + ", block_color(X,red)" * 56 + ".\n"
             for k in range(200)), "line 167: more than 10000 body literals in one text"),
    # a term nested 100,000 deep used to crash clingo's parser (a segmentation fault)
    ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I), I != " + "(" * 100_000 + "1" + ")" * 100_000 + ".\n",
     "a rule longer than 4096 characters"),
])
def test_rules_too_large_to_check_are_refused_at_once(tmp_path, text, fragment):
    out = plan_cli("seed-triangle", "--kb", rule_file(tmp_path / "large.lp", text))
    assert_refused(out, "large.lp", fragment)


def test_a_rule_too_large_to_ground_for_the_scene_is_refused_before_grounding(tmp_path):
    # 12 free locations over 16 blocks: about 17**12 instances per step; the rule is fine in form
    wide = ("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)"
            + "".join(f", loc(V{k}), V{k} != X" for k in range(12)) + ".")
    out = plan_cli(scenario(tmp_path / "wide.toml", 16, known=[wide]))
    assert_refused(out, "wide.toml: rule", "too large to ground", "for 16 blocks")
    (rule,) = parse_rules(wide, source="t")
    assert ground_estimate(rule, 16, 33) * 33 > MAX_GROUND_INSTANCES
    assert ground_estimate(rule, 1, 3) * 3 <= MAX_GROUND_INSTANCES  # the bound depends on the scene
    KnowledgeBase([Block("b1", "red", "square")], [rule])


THREE_HIGH = "-occurs(put(X,Y),I) :- block(X), holds(on(Y,Z),I), holds(on(Z,W),I), block(W), step(I)."


def test_rules_of_the_vocabulary_ground_cheaply():
    for text in (TRIANGLE, BIGGER_ON_SMALLER, OFF_BLUE):
        (rule,) = parse_rules(text, source="t")
        assert ground_estimate(rule, 16, 33) < 10_000
    (rule,) = parse_rules(THREE_HIGH, source="t")  # towers at most three high: two fluents, four blocks
    assert ground_estimate(rule, 16, 33) == 16 ** 4
    blocks = [Block(f"b{i}", "red", "square") for i in range(1, 17)]
    # every horizon to 32 ground and solved: about 3 s alone, so the default 10 s limit holds on a quiet
    # machine; the test allows more, as a loaded one (a benchmark beside the suite) took longer
    kb = KnowledgeBase(blocks, [rule], time_limit_s=60)
    result = kb.plan(State.all_on_table([b.name for b in blocks]), Goal("stack_all"))
    assert not result.reachable and result.horizon == 32  # every horizon searched (a time-out raises SolveTimeout)


def test_a_knowledge_base_holds_at_most_max_rules(monkeypatch):
    monkeypatch.setattr(kb.rules, "MAX_RULES", 3)
    texts = [f"-occurs(put(X,Y),I) :- block(X), block(Y), step(I), I > {k}." for k in range(4)]
    assert len(validate_rules([Rule(t) for t in texts[:3]] * 2)) == 3  # duplicates do not count
    with pytest.raises(InputError, match="more than 3 rules"):
        validate_rules([Rule(t) for t in texts])


# --- reproducer 6: integers beyond clingo's range -------------------------------------------------


@pytest.mark.parametrize("number", ["99999999999999999999999999999", "2147483648", str(MAX_RULE_INTEGER + 1)])
def test_integers_out_of_range_are_refused_at_parse_time(tmp_path, number):
    text = f"-occurs(put(X,Y),I) :- block(X), block(Y), step(I), I > {number}.\n"
    out = plan_cli("seed-triangle", "--kb", rule_file(tmp_path / "int.lp", text))
    assert_refused(out, "int.lp: line 1", "out of range", f"-{MAX_RULE_INTEGER}..{MAX_RULE_INTEGER}")
    ok = parse_rules(f"-occurs(put(X,Y),I) :- block(X), block(Y), step(I), I > {MAX_RULE_INTEGER}, "
                     "b12 != b3, J = I-1, step(J).", source="t")
    assert len(ok) == 1  # digits inside names are no integers


# --- arithmetic beyond clingo's range: operators the vocabulary has no use for, long sums -------------

STEP_RULE = "-occurs(put(X,Y),I) :- block(X), block(Y), step(I), "
# J = I+I+..., K = J+J+...: ten times I in each of ten equations, 10**10 * I, past 32 bits at step 1
CHAIN = STEP_RULE + ", ".join(f"{v} = {'+'.join([u] * 10)}" for u, v in zip("IJKLMNOPQR", "JKLMNOPQRS")) + ", S < 0."


@pytest.mark.parametrize("body, fragment", [
    ("1000 ** 1000 = I", "power (**) is not allowed"),  # wrapped to 0: accepted, and the plan took 3 steps, not 2
    ("I > 1000*1000*1000*1000", "multiplication (*) is not allowed"),  # wrapped negative: ground to the 10 s limit
    (CHAIN.removeprefix(STEP_RULE).removesuffix("."), "a term may add to or subtract from one variable only"),
    ("I > " + "+".join(["1000"] * 100), "add up to 100000 in absolute value"),
])
def test_arithmetic_beyond_the_integer_bound_is_refused_with_file_and_line(tmp_path, body, fragment):
    text = f"% a comment line first\n{TRIANGLE}\n{STEP_RULE}{body}.\n"
    out = plan_cli("seed-triangle", "--kb", rule_file(tmp_path / "arith.lp", text))
    assert_refused(out, "arith.lp: line 3", fragment)


@pytest.mark.parametrize("term, fragment", [
    ("7/2", "division (/)"), ("7\\2", "modulo (\\)"), ("2**3", "power (**)"), ("2*3", "multiplication (*)"),
    ("(1&2)", "bitwise and (&)"), ("(1?2)", "bitwise or (?)"), ("(1^2)", "bitwise exclusive or (^)"),
    ("~2", "bitwise negation (~)"), ("|-2|", "absolute value (|...|)"), ("1+2*3", "multiplication (*)"),
])
def test_operators_the_vocabulary_has_no_use_for_are_refused(term, fragment):
    for text in (f"{STEP_RULE}I > {term}.", f"{STEP_RULE}X != f({term}).",
                 f"p_success(put(X,Y),40,I) :- block(X), block(Y), step(I), I != {term}.",
                 f"holds(on(X,table),I+1) :- occurs(put(X,Y),I), step(I), I > {term}."):
        with pytest.raises(InputError, match=re.escape(fragment) + " is not allowed: arithmetic in rules is"):
            parse_rules(text, source="t")
    with pytest.raises(InputError, match="holds\\(on\\(X,L\\),I\\+1\\)"):  # a law's head stays I+1
        parse_rules(f"holds(on(X,table),I+{term}) :- occurs(put(X,Y),I), step(I).", source="t")


def test_a_term_holds_one_variable_and_integers_within_the_bound(tmp_path):
    for term in ("I-J", "I+I", "-I-J", "(I+1)+(J+1)", "f(I+I)"):
        with pytest.raises(InputError, match="one variable only"):
            parse_rules(f"{STEP_RULE}step(J), X != {term}.", source="t")
    for term in ("500+501", "1000-1000", "I+1000+1", "-(1000+1)"):
        with pytest.raises(InputError, match=f"in absolute value: the integers of one term together lie in "
                                             f"-{MAX_RULE_INTEGER}..{MAX_RULE_INTEGER}"):
            parse_rules(f"{STEP_RULE}X != {term}.", source="t")
    # what the vocabulary writes: a step counted on or back, compared; names apart; classical negation
    ok = [f"{STEP_RULE}J = I-1, step(J).", f"{STEP_RULE}I > J+2, step(J).", f"{STEP_RULE}I+1 > 3.",
          f"{STEP_RULE}I != -5, I > 500+500, I < {MAX_RULE_INTEGER - 1}+1, X != -f(I+1,I-1).",
          f"{STEP_RULE}holds(on(X,Z),I-1), block(Z).", f"{STEP_RULE}I > " + "+".join(["1"] * 900) + ".",
          "holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(Y,L),I), block_shape(Y,ball), step(I).",
          "p_success(put(X,Y),40,I) :- block(X), block_shape(Y,cylinder), block_size(Y,small), step(I)."]
    assert len(parse_rules("\n".join(ok), source="t")) == len(ok)
    # an integer out of range is named as such, not as the sum clingo's parser made of it
    with pytest.raises(InputError, match="the integer 4294967297 is out of range"):
        parse_rules(f"{STEP_RULE}I > 4294967297+1.", source="t")


def test_arithmetic_in_a_scenario_rule_is_refused_by_name(tmp_path):
    out = plan_cli(scenario(tmp_path / "power.toml", 3, known=[f"{STEP_RULE}1000 ** 1000 = I."]))
    assert_refused(out, "power.toml: rules.known[0]", "power (**) is not allowed")


def test_max_horizon_has_a_range():
    out = plan_cli("seed-triangle", "--max-horizon", str(MAX_HORIZON + 1))
    assert_refused(out, "--max-horizon", f"more than {MAX_HORIZON}")
    with pytest.raises(ValueError, match="max_horizon"):
        KnowledgeBase([Block("b1", "red", "square")]).plan(State.all_on_table(["b1"]), Goal("stack_all"),
                                                           max_horizon=MAX_HORIZON + 1)


# --- reproducer 7: identical blocks and stack_all -------------------------------------------------


@pytest.mark.parametrize("n", [15, 16])
def test_identical_blocks_stack_well_within_the_time_limit(tmp_path, n):
    out = plan_cli(scenario(tmp_path / f"same-{n}.toml", n), "--json")
    assert out.returncode == 0, out.stderr
    assert f'"horizon": {n - 1}' in out.stdout and '"reachable": true' in out.stdout
    # before: no answer within the 10 s solve limit (exit 1); the timing is in docs/limits.md


def test_sixteen_identical_blocks_with_rules_and_two_colours_plan_fast():
    for colours, texts in ((("red",), (TRIANGLE,)), (("red", "blue"), ()), (("red", "blue"), (OFF_BLUE,))):
        blocks = [Block(f"b{i}", colours[i % len(colours)], "square") for i in range(1, 17)]
        kb_ = KnowledgeBase(blocks, rules(*texts))
        result = kb_.plan(State.all_on_table([b.name for b in blocks]), Goal("stack_all"))
        assert result.reachable and result.horizon == 15, (colours, texts)
        assert Goal("stack_all").satisfied(replay(State.all_on_table([b.name for b in blocks]), result.actions))
        # within the KB's own 10 s limit, or plan() raises SolveTimeout


def without_symmetry_breaking(monkeypatch) -> None:
    monkeypatch.setattr(planner, "_interchangeable", lambda blocks, rules, state: [])


def test_symmetry_breaking_keeps_the_shortest_horizon(monkeypatch):
    """Identical blocks (one or two classes, some stacked at the start), with and without rules (of
    attributes, of the state, of the step): the horizon and the number of puts are the same with and
    without symmetry breaking, and the horizon is the breadth-first one."""
    rng = np.random.default_rng(17)
    cases = active = 0
    for n in (4, 5, 6, 7, 8):
        for texts in ((), (TRIANGLE,), (OFF_BLUE,), (EARLY_TABLE,)):
            if texts == (EARLY_TABLE,) and n > 6:
                continue  # a rule that reads the step: plans may wait, the fewest puts are asked for
            for _ in range(3 if n < 8 else 1):
                shapes = ("square", "triangle") if texts == (TRIANGLE,) else ("square",)
                blocks = [Block(f"b{i}", str(rng.choice(("red", "blue"))), str(rng.choice(shapes)))
                          for i in range(1, n + 1)]
                names = [b.name for b in blocks]
                start = random_state(names, rng) if rng.random() < 0.5 else State.all_on_table(names)
                active += bool(planner._interchangeable(tuple(blocks), tuple(rules(*texts)), start))
                with_sym = KnowledgeBase(blocks, rules(*texts), time_limit_s=60).plan(start, Goal("stack_all"))
                with monkeypatch.context() as patch:
                    without_symmetry_breaking(patch)
                    plain = KnowledgeBase(blocks, rules(*texts), time_limit_s=60).plan(start, Goal("stack_all"))
                assert (with_sym.reachable, with_sym.horizon) == (plain.reachable, plain.horizon), (blocks, start)
                assert len(with_sym.actions) == len(plain.actions)
                if with_sym.reachable:
                    allowed = allowed_by(texts, blocks)
                    assert Goal("stack_all").satisfied(replay(start, with_sym.actions, allowed))
                    if n <= 6:
                        assert with_sym.horizon == shortest_horizon(start, Goal("stack_all"), 2 * n, allowed)
                cases += 1
    assert cases >= 30 and active >= cases // 2, (cases, active)


def test_blocks_told_apart_are_not_interchangeable():
    blocks = tuple(Block(f"b{i}", "red", "square") for i in range(1, 5))
    names = [b.name for b in blocks]
    on_table = State.all_on_table(names)
    pairs = planner._interchangeable
    assert pairs(blocks, (), on_table) == [("b1", "b2"), ("b2", "b3"), ("b3", "b4")]
    stacked = State.from_mapping({"b1": TABLE, "b2": "b1", "b3": TABLE, "b4": TABLE})
    assert pairs(blocks, (), stacked) == [("b3", "b4")]  # b1 is covered and b2 is not on the table
    named = tuple(rules("-occurs(put(X,Y),I) :- block(X), block(Y), Y = b3, step(I)."))
    assert pairs(blocks, named, on_table) == [("b1", "b2"), ("b2", "b4")]
    ordered = tuple(rules("-occurs(put(X,Y),I) :- block(X), block(Y), X < Y, step(I)."))
    assert pairs(blocks, ordered, on_table) == []
    steps = tuple(rules("-occurs(put(X,table),I) :- block(X), step(I), I < 2."))
    assert len(pairs(blocks, steps, on_table)) == 3  # comparing steps names no block
    distinct = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
    assert pairs(distinct, (), State.all_on_table(["b1", "b2", "b3"])) == []  # the seed scene plans as before
