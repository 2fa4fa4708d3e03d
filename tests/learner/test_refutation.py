"""A newly induced rule is tried in physics where it could be wrong before the KB adopts it."""

from __future__ import annotations

import numpy as np

from kb.features import put_features
from kb.types import Action, Block, Cell, Goal, State
from learner import refutation
from learner.config import LearningConfig
from learner.induction import Literal
from learner.loop import ClosedLoop
from learner.memory import Observed
from learner.outcomes import OutcomeModel
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_relational import red_on_blue_or_triangle, wide_scene

RED = "-occurs(put(X,Y),I) :- block(X), block(Y), block_color(X,red), step(I)."
RED_ON_BLUE = "-occurs(put(X,Y),I) :- block(X), block_color(Y,blue), block_color(X,red), step(I)."
# b1 is the only red block (b2, b4 blue; b3 a triangle): red was never moved but onto blue
TRIED = [("b1", "b2"), ("b1", "b4"), ("b5", "b2"), ("b6", "b4"), ("b4", "b1"), ("b5", "b6"), ("b2", "b5")]


def loop_after(puts, learner_kind="relational"):
    """A closed loop on wide_scene(6) whose physics ran ``puts`` from the table, then induced once."""
    scene = wide_scene(6)
    loop = ClosedLoop(scene, make_env=lambda blocks: SymbolicEnv(blocks, scene.goal, red_on_blue_or_triangle),
                      config=LearningConfig(rule_source="physics", learner=learner_kind),
                      rng=np.random.default_rng(0))
    blocks, start = tuple(scene.blocks), State.all_on_table([b.name for b in scene.blocks])
    env = loop._env(blocks)
    for move in puts:
        env.reset(start)
        loop._store(blocks, start, Action(*move), Observed.from_outcome(env.execute(Action(*move))))
    loop._induce(1)
    return loop


def test_an_over_general_rule_is_refuted_by_one_put_and_the_narrower_rule_adopted():
    loop = loop_after(TRIED)
    assert RED in loop._tried_rules  # induced first ("nothing red moves" contradicts no success) ...
    assert [r.text for r in loop.learned] == [RED_ON_BLUE]  # ... refuted, and the right rule tried and kept
    refuted = loop._tried_rules - {RED_ON_BLUE}
    # a success is repeated until the majority of verify_trials (3) is decided; a failure settles at once
    assert loop._refutation_trials == 2 * len(refuted) + 1 == loop.budget.spent
    # learned.lp says how the adopted rule was tried
    assert loop._trial_notes[RED_ON_BLUE].startswith("tried before adoption: put(")
    assert loop._trial_notes[RED_ON_BLUE].endswith("failed 1 of 1 trials")


def test_the_tabular_learner_adopts_its_rules_untried():
    loop = loop_after(TRIED, learner_kind="tabular")
    assert loop._refutation_trials == 0 and not loop._tried_rules


def test_a_cell_physics_met_is_not_tried_again():
    met, new = Cell(("red", "square", "medium"), ("blue", "rectangle", "large")), Cell(("red",) * 3, ("blue",) * 3)
    on_tower = Cell(met.moved, met.target, ("green", "square", "small"), 2)
    examples = {met: [()], new: [()], on_tower: [()]}
    assert set(refutation.untried(examples, [met])) == {new, on_tower}
    # a put onto a block on the table is what a rule about attributes alone reads: met by the same attributes
    # anywhere; a put onto a tower is met only there
    assert set(refutation.untried(examples, [on_tower])) == {new}


def test_the_put_least_like_the_failures_is_tried_first_and_ties_follow_the_seed():
    cells = [Cell(("red", "square", s), ("blue", "square", "large")) for s in ("small", "medium", "large")]
    examples = {c: [(c.moved[2],)] for c in cells}
    opened = {"small": (4, 0), "medium": (2, 1), "large": (2, 1)}
    orders = {tuple(refutation.testing_order(examples, lambda ex: opened[ex[0]], np.random.default_rng(s)))
              for s in range(8)}
    assert all(order[2] == cells[0] for order in orders)  # the most like a failure is tried last
    assert len(orders) == 2  # the tie between the others goes either way, by seed
    assert refutation.testing_order(examples, lambda ex: opened[ex[0]], np.random.default_rng(3)) == \
        refutation.testing_order(examples, lambda ex: opened[ex[0]], np.random.default_rng(3))


def test_a_put_like_the_failures_a_rule_explains_counts_as_more_like_them():
    blocks = {name: Block(name, color, "square", "medium")
              for name, color in (("r", "red"), ("b", "blue"), ("g", "green"), ("y", "yellow"))}
    model, state, goal = OutcomeModel(max_literals=2), State.all_on_table(blocks), Goal("stack_all")

    def record(move, succeeded):
        model.record(put_features(blocks, state, Action(*move), goal), succeeded=succeeded, role=None if succeeded
                     else "table", physical=True, reward=-1.0, goal_reached=False)

    record(("r", "b"), False)  # red onto blue failed; "nothing red moves" explains it as well as "red onto blue"
    for move in (("b", "g"), ("g", "y"), ("y", "b"), ("g", "r")):
        record(move, True)
    red = Literal("x", "color", "red")

    def like(move, explains=lambda lits: red in lits):
        return model.likeness_to_failures(put_features(blocks, state, Action(*move), goal), explains, frozenset([red]))

    def rivals(likeness):  # by length: rivals, then unknown
        return sum(likeness[0::2])

    onto_blue, onto_green = like(("r", "b")), like(("r", "g"))
    # "red onto blue" explains the failure too and describes the put onto blue, not the one onto green:
    # only the put onto green tells "nothing red moves" from "red onto blue"
    assert rivals(onto_green) < rivals(onto_blue) and onto_green < onto_blue
    assert onto_blue[:2] == (0, 0)  # no conjunction of one literal but "X red" itself is free of successes
    assert rivals(like(("r", "g"), explains=lambda lits: False)) == 0  # no failure selected: no rival
    assert like(("b", "g")) == (0, 0, 0, 0)  # an observed success is certified
