"""The closed loop's physics trials of rules: known rules held to physics, induced rules tried.

``ClosedLoop`` (``learner.loop``) takes these methods from ``RuleTrials``; they read the loop's
state (its config, rules, memory, outcome model, physics budget and tabletops: the annotations at the
top of ``RuleTrials`` list what) and keep their own:

* *Revising known rules* (``learner.revision``; docs/learner.md, "Revising known rules"): the puts a
  known executability rule forbids are tried in physics, cell by cell, until their trials settle; a
  rule most of whose trials succeeded at a cell is revised there. Known causal laws are checked
  against the trials of the puts they speak of.
* *Trying induced rules before adoption* (``learner.refutation``): one put of a cell that only the
  new rule forbids, the one least likely to fail were the rule wrong, until its trials settle.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import islice
from typing import TYPE_CHECKING

import numpy as np

from kb.errors import InputError
from kb.features import put_features
from kb.knowledge_base import KnowledgeBase
from kb.types import TABLE, Action, Block, Rule, State
from learner import refutation, revision
from learner.memory import Observed, Signature, blocks_of, signature
from learner.revision import Revision, Tally
from learner.utility import Cell

if TYPE_CHECKING:
    from kb.types import Attributes
    from learner.config import LearningConfig
    from learner.memory import TransitionMemory
    from learner.outcomes import OutcomeModel
    from learner.protocol import Environment, SceneLike
    from learner.transitions import PhysicsBudget


class RuleTrials:
    """The rule trials of ``learner.loop.ClosedLoop`` (see the module docstring)."""

    # What these methods read of ``ClosedLoop`` (set in its ``__init__`` or defined there), declared so a
    # reader of this class sees it; the class itself only sets what ``_init_rule_trials`` does.
    config: LearningConfig  # the run's learning settings (verify_trials, revise_known, rule_source)
    budget: PhysicsBudget  # the physics trials spent and allowed; every trial here counts
    memory: TransitionMemory  # every physics outcome, by signature, state and put
    model: OutcomeModel  # the relational learner's outcome model (likeness to failures)
    relational: bool  # the relational learner runs (only it tries induced rules before adoption)
    scene: SceneLike  # the scenario: its blocks, initial state and goal
    known: tuple[Rule, ...]  # the known rules given to the run
    learned: list[Rule]  # the rules learned so far
    state: bool  # whether rules may read where the target stands now (``ClosedLoop.state``)
    _combos: list[Attributes]  # the space's attribute combinations
    _scenes: list[tuple[Block, ...]]  # the last learning phase's scenes
    _rule_literals: dict[str, frozenset]  # an induced rule's text -> its body's literals
    _plan_failures: list[revision.Example]  # the puts at which an executed plan failed
    _env: Callable[[tuple[Block, ...]], Environment]  # the kept tabletop of these blocks
    _evidence: Callable[[], tuple[dict[Cell, int], dict[Cell, int]]]  # successes and failures per cell
    _file: Callable[[tuple[Block, ...], State, Action, Observed], None]  # an outcome to the outcome model
    _try: Callable[..., Observed | None]  # one physics trial of a put, filed (``ClosedLoop._try``)

    def _init_rule_trials(self, revision_rng: np.random.Generator, refutation_rng: np.random.Generator) -> None:
        """The trials' own state; each kind draws from its own stream, so testing leaves learning's
        draws alone."""
        # revising known rules: the contradicted ones by text, in order; per known rule, the tally of each
        # tested cell and the put that tested it
        self._revised: dict[str, Revision] = {}
        self._tests: dict[str, dict[Cell, Tally]] = {}
        self._tested: dict[str, dict[Cell, revision.Example]] = {}
        # the tests' outcomes, kept from the relational outcome model until their rule is revised (a failure a
        # known rule explains is no failure for exploration to explain), by the rule's text
        self._unfiled: dict[str, list[tuple[revision.Example, Observed]]] = {}
        self._revision_trials = 0
        self._revision_rng = revision_rng
        # trying learned rules before adoption: the texts tried (or with nothing to try)
        self._tried_rules: set[str] = set()
        self._trial_notes: dict[str, str] = {}  # a tried rule's text -> what its trial showed (learned.lp)
        self._refutation_trials = 0
        self._refutation_rng = refutation_rng

    # -- revising known rules ------------------------------------------------------------
    @property
    def _revising(self) -> bool:
        """Whether known rules are held to physics: ``revise_known = "physics"``, and not under the
        ``utility`` rule source, which reads no physics outcome (it runs no verification trials either)."""
        return self.config.revise_known == "physics" and self.config.rule_source != "utility"

    def _known_now(self) -> list[Rule]:
        """The known rules physics has not contradicted: those the KB plans and learns with."""
        return [r for r in self.known if r.text not in self._revised]

    def _test_known(self, scenes: list[tuple[Block, ...]]) -> None:
        """Try in physics the puts each known executability rule forbids (``revision.forbidden_examples``
        in ``scenes``), one cell after another in a seeded order, one put per cell, each until its trials
        settle (``revision.settled``), at most ``revision.CELLS_PER_PHASE`` cells per rule and call; they
        are learning trials, so the physics budget bounds them. A rule is revised at its first cell where
        most trials succeeded, and its testing stops there."""
        if not self._revising:
            return
        verify = self.config.verify_trials
        for rule in [r for r in self._known_now() if not r.is_law]:
            examples = revision.forbidden_examples(rule, self.learned, scenes, self.scene.initial)
            tallies = self._tests.setdefault(rule.text, {})
            tested = self._tested.setdefault(rule.text, {})
            todo = [c for c in examples if c not in tallies or not revision.settled(tallies[c], verify)]
            done = 0
            for cell in revision.trial_order(todo, self._revision_rng):
                if self.budget.reached:
                    return
                if done >= revision.CELLS_PER_PHASE:
                    break
                puts = [tested[cell]] if cell in tested else examples[cell]
                for i in self._revision_rng.permutation(len(puts)):
                    tally = self._trials(puts[int(i)], verify, tallies.get(cell), unfiled=rule.text)
                    if tally.count:
                        tallies[cell], tested[cell] = tally, puts[int(i)]
                        done += 1
                        break
                    if self.budget.reached:
                        return
                verdict = revision.executability_verdict(rule, tallies, verify)
                if verdict is not None:
                    self._revised[rule.text] = verdict
                    for (blocks, state, action), observed in self._unfiled.pop(rule.text, []):
                        self._file(blocks, state, action, observed)  # now the learner's evidence too
                    break

    # -- trying induced rules -------------------------------------------------------------
    def _refute_learned(self) -> bool:
        """Try in physics each newly induced executability rule where it could be wrong
        (``learner.refutation``): one put of a cell it alone forbids that no trial has met, the one
        least likely to fail were the rule wrong, until its trials settle. Whether a trial refuted a rule (most of
        its trials succeeded). Relational learner only (the tabular one is the paper's baseline), and
        not under the ``utility`` rule source, which reads no physics outcome."""
        if not self.relational or self.config.rule_source == "utility":
            return False
        verify = self.config.verify_trials
        for rule in [r for r in self.learned if not r.is_law and r.text not in self._tried_rules]:
            if self.budget.reached:
                break
            successes, failures = self._evidence()
            tried = [c for c in {*successes, *failures} if successes.get(c, 0) + failures.get(c, 0)]
            others = [r for r in self._known_now() + self.learned if r.text != rule.text]
            examples = {cell: [puts[int(i)] for i in self._refutation_rng.permutation(len(puts))]
                        for cell, puts in revision.forbidden_examples(rule, others, self._scenes,
                                                                      self.scene.initial).items()}
            for cell, puts in refutation.constructed_examples(rule, others, self.scene.blocks, self._combos).items():
                examples[cell] = examples.get(cell, []) + puts  # the scenes' own puts first
            examples = refutation.untried(examples, tried)
            order = refutation.testing_order(examples, self._likeness_to_failures(rule), self._refutation_rng)
            puts = (put for cell in order for put in examples[cell])
            tally = Tally()
            for put in islice(puts, refutation.MAX_PUTS):  # a put whose layout does not hold costs no trial
                if self.budget.reached:
                    break
                tally = self._trials(put, verify, counts="refutation")
                if tally.count:
                    break
            if tally.count or not self.budget.reached:
                self._tried_rules.add(rule.text)  # tried, or nothing left to try it on
            if tally.count:
                self._trial_notes[rule.text] = _trial_note(put, tally)
            if tally.contradicts:
                return True  # induction runs again, with this success as a blocker
        return False

    def _likeness_to_failures(self, rule: Rule) -> Callable[[revision.Example], tuple[int, ...]]:
        """``OutcomeModel.likeness_to_failures`` of a concrete put, against the failures ``rule`` explains
        and no other learned rule does (a put like them fails whether ``rule`` or a narrower rule that
        explains them is right, and so tells the two apart no better than they do)."""
        mine = self._rule_literals.get(rule.text)
        adopted = {r.text for r in self.learned}
        others = [lits for text, lits in self._rule_literals.items() if text != rule.text and text in adopted]

        def explains(lits: frozenset) -> bool:
            return mine is not None and mine <= lits and not any(other <= lits for other in others)

        def likeness(example: revision.Example) -> tuple[int, ...]:
            blocks, state, action = example
            features = put_features({b.name: b for b in blocks}, state, action, self.scene.goal)
            return self.model.likeness_to_failures(features, explains, mine or frozenset())

        return likeness

    def _trials(self, example: revision.Example, verify: int, tally: Tally | None = None,
                predicted: State | None = None, unfiled: str | None = None, counts: str = "revision") -> Tally:
        """Execute a put in physics until its tally settles (within the budget): a trial *holds* when the
        put fails (``predicted`` None: a test of an executability rule) or ends in ``predicted`` (a law).
        With ``unfiled`` (the tested rule's text), the outcomes go to the transition memory only, and
        to the relational outcome model once that rule is revised."""
        blocks, state, action = example
        tally = tally if tally is not None else Tally()
        env = self._env(blocks)

        def unfile(blocks: tuple[Block, ...], state: State, action: Action, observed: Observed) -> None:
            self.memory.store(signature(blocks), state, action, observed)
            self._unfiled.setdefault(unfiled, []).append((example, observed))

        while not revision.settled(tally, verify) and not self.budget.reached:
            observed = self._try(env, blocks, state, action, store=None if unfiled is None else unfile)
            if observed is None:
                break  # the layout does not hold in physics: no test there
            if counts == "refutation":
                self._refutation_trials += 1
            else:
                self._revision_trials += 1
            if not observed.physical:
                break  # a MuJoCo fault is no evidence
            tally.add(not observed.succeeded if predicted is None else observed.next_state == predicted)
        return tally

    def _check_known_laws(self) -> None:
        """Check each known causal law against the physics trials of the puts it speaks of (where its
        prediction is not the intended effect). A cell whose trials contradicted it is repeated until its
        trials settle (within the budget), one cell after another in a seeded order; the law is revised at
        the first cell where most trials ended elsewhere than it predicts."""
        laws = [r for r in self._known_now() if r.is_law]
        if not laws or not self._revising:
            return
        verify = self.config.verify_trials
        for law in laws:
            tallies, examples = self._law_tallies(law)
            verdict = revision.law_verdict(law, tallies, verify)
            doubtful = [c for c, t in tallies.items() if t.broke and not revision.settled(t, verify)]
            for cell in revision.trial_order(doubtful, self._revision_rng):
                if verdict is not None or self.budget.reached:
                    break
                *example, predicted = examples[cell]
                self._trials(tuple(example), verify, tallies[cell], predicted)
                verdict = revision.law_verdict(law, tallies, verify)
            if verdict is not None:
                self._revised[law.text] = verdict

    def _law_tallies(self, law: Rule) -> tuple[dict[Cell, Tally], dict[Cell, tuple]]:
        """Per cell, the physics trials of the puts ``law`` speaks of (``held``: the block ended where it
        predicts), and one such put with its prediction. The memory keeps a put's latest failure only:
        every failed trial of a put counts as ending where its latest failure did."""
        tallies: dict[Cell, Tally] = {}
        examples: dict[Cell, tuple] = {}
        judges: dict[Signature, KnowledgeBase | None] = {}
        for (sig, state, action), record in self.memory.items():
            if action.target == TABLE or record.count == 0:
                continue
            if sig not in judges:
                blocks = blocks_of(sig)
                try:
                    judges[sig] = KnowledgeBase(blocks, [law])
                except (InputError, ValueError):
                    judges[sig] = None
            judge = judges[sig]
            if judge is None:
                continue
            try:
                predicted = judge.predict(state, action)
            except ValueError:  # a state outside the vocabulary: no evidence
                continue
            if predicted == state.apply(action):
                continue  # the law does not speak of this put
            cell = Cell.of(action, {b.name: b for b in judge.blocks}, state)
            tally = tallies.setdefault(cell, Tally())
            landed = record.last_failure.next_state if record.last_failure is not None else None
            tally.broke += record.successes + (record.failures if landed != predicted else 0)
            tally.held += record.failures if landed == predicted else 0
            examples.setdefault(cell, (judge.blocks, state, action, predicted))
        return tallies, examples

    def _failed_tests(self) -> dict[str, list[revision.Example]]:
        """Per revised executability rule, the tested puts that failed, as it said."""
        verify = self.config.verify_trials
        return {text: [self._tested[text][c] for c, t in self._tests[text].items()
                       if t.held and not t.contradicts and revision.settled(t, verify)]
                for text in self._revised if text in self._tests}

    def _revision_candidates(self) -> set[Cell]:
        """The cells of a revised rule's puts that failed in its tests: candidates of rule induction, so
        what physics agreed with in the rule is learned again (in the evidence's language)."""
        return self._cells_of(example for examples in self._failed_tests().values() for example in examples)

    def _plan_failure_cells(self) -> set[Cell]:
        """Under the ``gated`` rule source, the cells of the puts at which an executed plan failed: the
        KB's own diagnosis of its failure (the paper's section 3.2) is a candidate of rule induction
        whatever its row of Algorithm 1's table reads (feedback that shifts the values of Q, as
        Q-augmentation's does, can keep that row above the threshold). Induction still needs physics
        to see the cell fail (``evidence.split_evidence``)."""
        return self._cells_of(self._plan_failures) if self.config.rule_source == "gated" else set()

    def _cells_of(self, examples: Iterable[revision.Example]) -> set[Cell]:
        """The cells of concrete puts, in the evidence's language."""
        return {Cell.of(action, {b.name: b for b in blocks}, state if self.state else None)
                for blocks, state, action in examples}


def _trial_note(example: revision.Example, tally: Tally) -> str:
    """The provenance line of a rule tried before adoption (``RuleTrials._refute_learned``)."""
    blocks, state, action = example
    described = {b.name: b for b in blocks}
    moved, target = described[action.block], described[action.target]
    return (f"tried before adoption: {action} ({moved.color} {moved.shape} {moved.size} onto {target.color} "
            f"{target.shape} {target.size}) in {' '.join(state.atoms())}: failed {tally.held} of {tally.count} trials")
