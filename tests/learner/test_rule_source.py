"""The rule learner's ablations (``[learning] rule_source``): gated, physics outcomes alone, utility table alone."""

from __future__ import annotations

import numpy as np
import pytest

from kb.errors import InputError
from learner.config import RULE_SOURCES, LearningConfig, learning_config
from learner.evidence import BLOCKED_BY, rule_evidence
from learner.induction import Literal, induce
from learner.loop import ClosedLoop
from learner.utility import Cell, UtilityTable
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_loop import SEED, TRIANGLE_RULE, on_triangle

COLORS = ("red", "blue")
SHAPES = ("square", "rectangle", "triangle")
ALL = [Cell((c1, s1, "medium"), (c2, s2, "medium")) for c1 in COLORS for s1 in SHAPES for c2 in COLORS for s2 in SHAPES]
ONTO_TRIANGLE = Literal("y", "shape", "triangle")
ONTO_RED = Literal("y", "color", "red")


def learned(source: str, successes, failures, utility, threshold: float = 0.25) -> list[tuple[Literal, ...]]:
    """The conjunctions induction gives from hand-built evidence under ``source``."""
    table = UtilityTable()
    table.utility.update(utility)
    candidates, blockers, failing = rule_evidence(source, successes, failures, table.utility,
                                                  table.candidates(threshold))
    return [r.literals for r in induce(candidates, blockers, table.utility, failing, blocked_by=BLOCKED_BY[source])]


def test_the_sources_are_named_once_and_gated_is_the_default():
    from tabletop import settings

    assert RULE_SOURCES == ("gated", "physics", "utility") and settings.RULE_SOURCES is RULE_SOURCES
    assert LearningConfig().rule_source == "gated"
    assert learning_config({"rule_source": "utility"}).rule_source == "utility"
    assert set(BLOCKED_BY) == set(RULE_SOURCES)


@pytest.mark.parametrize("value", ["paper", "", 3])
def test_a_bad_rule_source_names_the_key(value):
    with pytest.raises(InputError) as err:
        learning_config({"rule_source": value}, source="x.toml: learning")
    assert err.value.where == "rule_source" and err.value.source == "x.toml: learning"


def test_an_unknown_source_is_refused_by_the_evidence_function():
    with pytest.raises(ValueError, match="unknown rule source"):
        rule_evidence("paper", {}, {}, {}, [])


def test_agreeing_evidence_gives_every_source_the_triangle_rule():
    # triangles fail in physics and Algorithm 1 ranks exactly them strongly negative
    successes = {c: 2 for c in ALL if c.target[1] != "triangle"}
    failures = {c: 2 for c in ALL if c.target[1] == "triangle"}
    utility = {c: (-3.0 if c.target[1] == "triangle" else 1.0) for c in ALL}
    for source in RULE_SOURCES:
        assert learned(source, successes, failures, utility) == [(ONTO_TRIANGLE,)], source


def test_the_utility_source_adopts_a_rule_physics_contradicts():
    # the table (say, a biased trainer's) ranks every put onto a red block strongly negative, but
    # physics saw only the puts onto triangles fail: the puts onto red squares and rectangles succeeded
    successes = {c: 2 for c in ALL if c.target[1] != "triangle"}
    failures = {c: 2 for c in ALL if c.target[1] == "triangle"}
    utility = {c: (-3.0 if c.target[0] == "red" else 1.0) for c in ALL}
    assert learned("utility", successes, failures, utility) == [(ONTO_RED,)]
    red_successes = [c for c in successes if ONTO_RED.holds(c)]
    assert red_successes  # the rule forbids puts physics saw succeed
    # the gate keeps the red triangles (the ranked rows physics saw fail) and generalises within the
    # successes physics saw; physics alone takes every triangle
    assert learned("gated", successes, failures, utility) == [(ONTO_TRIANGLE,)]
    assert learned("physics", successes, failures, utility) == [(ONTO_TRIANGLE,)]


def test_the_physics_source_learns_from_failures_the_utility_table_does_not_rank():
    # physics saw the puts onto triangles fail; Algorithm 1 ranked no row negative (the policy learned
    # no preference there, e.g. too few episodes)
    successes = {c: 2 for c in ALL if c.target[1] != "triangle"}
    failures = {c: 2 for c in ALL if c.target[1] == "triangle"}
    utility = {c: 1.0 for c in ALL}
    assert learned("physics", successes, failures, utility) == [(ONTO_TRIANGLE,)]
    assert learned("gated", successes, failures, utility) == []
    assert learned("utility", successes, failures, utility) == []


def test_the_blockers_of_each_source():
    successes = {ALL[0]: 3, ALL[1]: 1}
    failures = {ALL[1]: 2, ALL[2]: 1}
    utility = {ALL[1]: -2.0, ALL[3]: -2.0, ALL[4]: 0.5, Cell(ALL[5].moved, None): -9.0}
    ranked = [ALL[1], ALL[3]]
    gated = rule_evidence("gated", successes, failures, utility, ranked)
    assert gated == ([ALL[1]], [ALL[0]], {ALL[1]: 2, ALL[2]: 1})
    physics = rule_evidence("physics", successes, failures, utility, ranked)
    assert physics == (sorted([ALL[1], ALL[2]], key=Cell.sort_key), [ALL[0]], {ALL[1]: 2, ALL[2]: 1})
    # the utility source reads no physics outcome: its blockers are the other rows onto a block
    assert rule_evidence("utility", successes, failures, utility, ranked) == ([ALL[1], ALL[3]], [ALL[4]], {})
    # an earlier candidate stays one under every source that still has grounds for it
    assert rule_evidence("gated", successes, failures, utility, [], sticky=[ALL[2]])[0] == [ALL[2]]
    blockers = sorted([ALL[1], ALL[3]], key=Cell.sort_key)
    assert rule_evidence("utility", successes, failures, utility, [], sticky=[ALL[4]])[:2] == ([ALL[4]], blockers)


def symbolic_run(source: str, seed: int = 0):
    config = LearningConfig(episodes=120, variations=6, rule_source=source)
    loop = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle), config=config,
                      rng=np.random.default_rng(seed))
    return loop.run()


@pytest.mark.parametrize("source", RULE_SOURCES)
def test_each_source_learns_the_triangle_rule_on_the_seed_scene_in_symbolic_dynamics(source):
    result = symbolic_run(source)
    assert [r.text for r in result.learned_rules if not r.is_law] == [TRIANGLE_RULE]
    assert result.final_plan_succeeded
    assert result.rule_history and result.rule_history[-1][1] == (TRIANGLE_RULE,)


def test_the_learned_rules_say_what_they_cover_none_of():
    gated, utility = symbolic_run("gated"), symbolic_run("utility")
    assert "covers no cell observed to succeed" in " ".join(gated.learned_rules[0].comments)
    assert "covers no row of the utility table above the threshold" in " ".join(utility.learned_rules[0].comments)


@pytest.mark.parametrize("source, verifies", [("gated", True), ("physics", True), ("utility", False)])
def test_only_the_physics_gated_sources_look_for_successes_to_verify(monkeypatch, source, verifies):
    import learner.loop

    asked: list[int] = []
    original = learner.loop.suspect_successes

    def spy(candidates, succeeding, *args):
        asked.append(len(candidates))
        return original(candidates, succeeding, *args)

    monkeypatch.setattr(learner.loop, "suspect_successes", spy)
    symbolic_run(source)
    assert bool(asked) is verifies


@pytest.mark.parametrize("source, expected", [("gated", ()), ("utility", ()), ("physics", (TRIANGLE_RULE,))])
def test_rules_now_honours_the_rule_source(source, expected):
    # the trials_to_rules history: failures onto triangles observed, no utility row ranked yet
    loop = ClosedLoop(SEED, make_env=lambda blocks: SymbolicEnv(blocks, SEED.goal, on_triangle),
                      config=LearningConfig(rule_source=source), rng=np.random.default_rng(0))
    successes = {c: 2 for c in ALL if c.target[1] != "triangle"}
    failures = {c: 2 for c in ALL if c.target[1] == "triangle"}
    loop._evidence = lambda: (successes, failures)
    assert loop._rules_now(UtilityTable()) == expected
