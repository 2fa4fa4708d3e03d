"""What physics did, remembered by relational features: the relational learner's outcome model.

Every put that runs in MuJoCo is filed under its abstract transition
(``kb.features.PutFeatures.key``: the moved block's and the target's attributes and the
target's context). A later put with the same key, in any concrete state, is answered from
this evidence instead of physics once the evidence is *settled*: every trial agreed, or
``verify_trials`` trials have been made and the majority decides.

A put with a key never tried is answered without physics only when the rule language
itself settles it. Its literals are the rule language's (``learner.induction.Literal``: the
attributes of X and Y and their relations, and where Y stands: on the table or a block, the
block below it, its level); a conjunction of at most ``max_literals`` of them is a rule the learner could induce.
The model reads conjunctions of at most ``literal_bound`` literals, two at first and one more whenever
an observed failure has no shorter explanation (``OutcomeModel._lengthen``), up to ``max_literals``.

* *certified to succeed*: every conjunction that describes the put also describes a put
  observed to succeed, so no rule the learner could induce forbids it without contradicting
  an observation;
* *certified to fail*: the same literals failed in another context (a failure carries over
  the target's support attributes and level until a success there says otherwise); or some
  put observed to fail has *explanations*, its shortest
  conjunctions that describe no observed success (the most general rules induction could
  learn from it), each of them is *confirmed* (for every attribute of X and Y it leaves
  free, the failed puts it is one of the shortest explanations of show two different values:
  one block's failures say nothing about which of its attributes matter), and every one of
  them describes this put too. Under the rule language's bias (the shortest consistent rule is the true
  one), whichever rule explains that failure forbids this put as well.

Everything else runs in physics: a put no observation settles, one that tells the
explanations of a failure apart (``learner.exploration`` seeks those out), or one whose
trials disagree. Predictions are never evidence: rule induction reads physics trials only.

A failure is remembered by where the moved block ended, relative to the put (on the table,
where the target stands, back where it was): that is what lets one failure be replayed in
another state. A failure that moved other blocks too is not replayed; such puts always run
in physics (cached per concrete state by the caller, as the tabular memory does).

Rewards are learned too: the reward physics gave for each kind of outcome (failed,
succeeded, reached the goal); a prediction whose reward was never observed runs in physics.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import combinations

from kb.features import PutFeatures
from kb.types import TABLE, Action, State
from learner.evidence import contexts_differ
from learner.induction import MAX_LEVEL, Literal, candidate_literals, contradictory
from learner.utility import Cell


@dataclass
class Evidence:
    """Physics trials of one abstract transition."""

    successes: int = 0
    failures: int = 0
    unattempted: int = 0                              # outcomes that are no evidence (a MuJoCo fault)
    roles: dict[str, int] = field(default_factory=dict)  # failures by where the block ended
    example: tuple | None = None                      # (blocks signature, state, action): to repeat it

    @property
    def count(self) -> int:
        return self.successes + self.failures

    def settled(self, verify_trials: int) -> bool:
        if self.count == 0:
            return False
        agree = self.successes == 0 or self.failures == 0
        return (agree and None not in self.roles) or self.count >= verify_trials

    @property
    def succeeds(self) -> bool:
        """The majority outcome (a tie counts as success, as the probe counts it)."""
        return self.successes >= self.failures

    @property
    def role(self) -> str | None:
        """Where failures leave the block, when they agree on one role."""
        if len(self.roles) == 1:
            return next(iter(self.roles))
        return None


@dataclass(frozen=True)
class Prediction:
    succeeded: bool
    role: str | None   # for a failure: where the moved block ends
    source: str        # "evidence" (this transition was tried) or "certified" (the rule language settles it)


def failure_role(state: State, action: Action, after: State) -> str | None:
    """Where a failed put left the moved block, as a role; None when it ended elsewhere or moved
    other blocks (such an outcome cannot be carried to another state)."""
    before, now = state.as_dict(), after.as_dict()
    if any(now[b] != before[b] for b in before if b != action.block):
        return None
    ended = now[action.block]
    if ended == TABLE:
        return "table"
    if action.target != TABLE and ended == before[action.target]:
        return "support"
    if ended == before[action.block]:
        return "origin"
    return None


def apply_role(state: State, action: Action, role: str) -> State:
    """The state a failed put leaves, from its role (see ``failure_role``)."""
    where = {"table": TABLE, "origin": state.location(action.block),
             "support": state.location(action.target) if action.target != TABLE else TABLE}[role]
    return state.apply(Action(action.block, where))


def cell_of(features: PutFeatures, state: bool = True) -> Cell:
    """The put's cell, with where its target stands unless ``state`` is false (``kb.types.Cell``)."""
    if features.target is None or not state:
        return Cell(features.moved, features.target)
    return Cell(features.moved, features.target, features.context.support, features.context.level)


def literals_of(features: PutFeatures, state: bool = True) -> frozenset:
    """The literals true of a put: the rule language's over its cell, where the target stands included
    unless ``state`` is false (then only whether it stands on the table or a block)."""
    if features.target is None:
        return _literals(features.moved, None, None, 0)
    if not state:
        return _literals(features.moved, features.target,
                         "table" if features.context.support == TABLE else "block", -1)
    return _literals(features.moved, features.target, features.context.support,
                     min(features.context.level, MAX_LEVEL))


@lru_cache(maxsize=65536)
def _literals(moved, target, support, level: int) -> frozenset:
    if target is None:
        lits = {Literal("x", a, v) for a, v in zip(("color", "shape", "size"), moved)}
        return frozenset(lits | {("target", "table")})
    if level < 0:  # the attribute language (``rule_language = "attributes"``), as earlier releases had it
        return frozenset([*candidate_literals([Cell(moved, target)], state=False), ("support", support)])
    return frozenset(candidate_literals([Cell(moved, target, support, level)]))


def _sized(literals: Iterable, n: int) -> Iterator[frozenset]:
    for combo in combinations(sorted(literals, key=repr), n):
        yield frozenset(combo)


def conjunctions(literals: Iterable, max_literals: int) -> Iterator[frozenset]:
    """Every conjunction of 1 to ``max_literals`` of ``literals``."""
    literals = list(literals)
    for n in range(1, max_literals + 1):
        yield from _sized(literals, n)


START_LITERALS = 2  # the conjunction length the outcome model starts from (``OutcomeModel.literal_bound``)
_SLOTS = tuple((side, i) for side in ("x", "y") for i in range(3))  # (moved or target, attribute index)
_ATTR_INDEX = {"color": 0, "shape": 1, "size": 2}


def _slot_value(cell: Cell, slot: tuple[str, int]) -> str:
    side, i = slot
    return (cell.moved if side == "x" else cell.target)[i]


def _confirmed(explanation: frozenset, cells: list[Cell], domains: dict[tuple[str, int], set[str]]) -> bool:
    """Whether failures show the explanation generalising over every attribute it leaves free.

    ``cells`` are the failed puts this explanation is one of the shortest explanations of. For
    each attribute of X or Y that the explanation does not mention (a relation such as ``same
    colour`` mentions that attribute of both), they must show two different values of it (or
    every value physics has shown of it, when fewer): one block's failures alone say nothing
    about which of its attributes matter, and two failures of red blocks on blue ones do not
    make "nothing red can be moved" a rule.

    A failure with competing explanations counts for each of them: a prediction from it still
    needs every one of its explanations to be confirmed and to describe the new put
    (``OutcomeModel.certified_failure``), so the competition keeps predictions to puts all of
    them describe. (Counting only failures with a single shortest explanation confirmed none on
    towers-two-high, where every failure onto a tower is explained as well by "Y stands on a
    block" as by each attribute of the block below, so every one of 108 such puts ran in MuJoCo.)
    """
    mentioned: set[tuple[str, int]] = set()
    for lit in explanation:
        if isinstance(lit, Literal) and not lit.reads_state:
            i = _ATTR_INDEX[lit.attr]
            mentioned.update([(lit.kind, i)] if lit.kind in ("x", "y") else [("x", i), ("y", i)])
    return all(len({_slot_value(c, slot) for c in cells}) >= min(2, len(domains[slot]))
               for slot in _SLOTS if slot not in mentioned)


def _explaining(literals: frozenset, n: int, succeeded: set[frozenset]) -> tuple[frozenset, ...]:
    """The conjunctions of ``n`` of ``literals`` that describe no observed success (and that
    induction would propose)."""
    return tuple(c for c in _sized(literals, n) if c not in succeeded and not _contradicts(c))


def _contradicts(conjunction: frozenset) -> bool:
    """A conjunction induction would never propose (``learner.induction.contradictory``)."""
    return contradictory([lit for lit in conjunction if isinstance(lit, Literal)])


class OutcomeModel:
    """Evidence per abstract transition, the conjunctions observed to succeed, the learned rewards."""

    def __init__(self, *, max_literals: int = 3, verify_trials: int = 3, state_literals: bool = True,
                 noisy: bool = False) -> None:
        self.max_literals = max(1, int(max_literals))  # the longest conjunction the language has ...
        # ... and the longest the model explains and certifies by now: the shorter first, a longer
        # one once a failure needs it (``_lengthen``)
        self.literal_bound = min(START_LITERALS, self.max_literals)
        self.noisy = noisy  # outcomes vary from trial to trial: contexts differ only beyond noise
        self.state_literals = state_literals  # rules may read where the target stands (CONTRACT 2b) ...
        self.state_active = False  # ... once physics showed that it matters (see ``record``)
        # the outcome of each put's attributes, by where its target stood: (successes, failures)
        self._by_context: dict[tuple, dict[tuple, list[int]]] = {}
        self.verify_trials = max(1, int(verify_trials))
        self._evidence: dict[tuple, Evidence] = {}
        self._features: dict[tuple, PutFeatures] = {}
        self._succeeded: set[frozenset] = set()    # conjunctions describing some observed success
        self._certified: set[frozenset] = set()      # literals certified to succeed (successes only grow)
        self._uncertified: dict[frozenset, int] = {}  # literals -> the model version they were not certified at
        self.rewards: dict[tuple[bool, bool], float] = {}  # (succeeded, goal reached) -> reward seen
        # physics trials by the put's literals: successes, failures, failures by role, the cell
        self._by_literals: dict[frozenset, tuple[int, int, dict[str, int], Cell]] = {}
        self._domains: dict[tuple[str, int], set[str]] = {slot: set() for slot in _SLOTS}  # values physics showed
        self._successes_seen = 0  # changes whenever the evidence explanations read changes
        self._explained: dict[frozenset, tuple[tuple[frozenset, ...], str]] = {}
        self._explained_version = -1
        self.version = 0  # grows with every change of the evidence
        self._failed_pairs: set[tuple] = set()  # (moved, target) attributes physics saw fail, any context

    # -- asking ------------------------------------------------------------------------------
    def literals(self, features: PutFeatures) -> frozenset:
        """The rule language's literals true of the put (``literals_of``, in this model's language)."""
        return literals_of(features, self.state_active)

    def predict(self, features: PutFeatures) -> Prediction | None:
        """The outcome without physics, or None when physics must answer."""
        evidence = self._evidence.get(features.key)
        if evidence is not None and evidence.count:
            if not evidence.settled(self.verify_trials):
                return None
            if evidence.succeeds:
                return Prediction(True, None, "evidence")
            role = evidence.role or max(evidence.roles, key=lambda r: (evidence.roles[r], str(r)), default=None)
            return Prediction(False, role, "evidence") if role is not None else None
        if self.certified(features):
            return Prediction(True, None, "certified")
        role = self.certified_failure(features)
        return None if role is None else Prediction(False, role, "certified")

    def certified(self, features: PutFeatures) -> bool:
        """No conjunction describing the put is free of observed successes."""
        lits = self.literals(features)
        if lits in self._certified:
            return True
        if self._uncertified.get(lits) == self.version:  # nothing observed since it was asked
            return False
        ok = all(c in self._succeeded for c in conjunctions(lits, self.literal_bound))
        if ok:
            self._certified.add(lits)  # successes only grow: once certified, always
        else:
            self._uncertified[lits] = self.version
        return ok

    def likeness_to_failures(self, features: PutFeatures, explains: Callable[[frozenset], bool] | None = None,
                             rule: frozenset = frozenset()) -> tuple[int, ...]:
        """How likely the put is to fail were ``rule`` wrong, from the conjunctions that describe it and
        no observed success (the rules that could forbid it without contradicting an observation; none:
        the put is certified to succeed), ``rule``'s own aside. The *rivals* among them describe an
        observed failure as well (of the failures ``explains`` selects by their literals: by default
        every one): a rival explains that failure as ``rule`` does, so the put's failure would not tell
        them apart. The *unknown* describe none and do not hold every literal of ``rule``: a cause no
        trial has shown. Returns the rivals and the unknown of one literal, then of two, and so on: the
        shortest rule is the likeliest (induction's bias), and of rules as short a rival, with a failure
        behind it, is likelier than an unknown one."""
        failed = [lits for lits, (successes, failures, _roles, _cell) in self._by_literals.items()
                  if failures > successes and (explains is None or explains(lits))]
        counts = [0] * (2 * self.max_literals)
        for c in conjunctions(self.literals(features), self.literal_bound):
            if c in self._succeeded or _contradicts(c) or c == rule:
                continue
            if any(c <= lits for lits in failed):
                counts[2 * (len(c) - 1)] += 1
            elif not (rule and rule <= c):
                counts[2 * (len(c) - 1) + 1] += 1
        return tuple(counts)

    def certified_failure(self, features: PutFeatures) -> str | None:
        """Where the put leaves the block when every explanation of some observed failure covers it
        (the role that failure's trials showed), else None."""
        if features.target is None:
            return None
        lits = self.literals(features)
        seen = self._by_literals.get(lits)
        if seen is not None and seen[0] == 0 and seen[1] >= 1:  # the same literals failed in another context
            return max(seen[2], key=lambda r: (seen[2][r], r)) if seen[2] else None
        for explained, role, confirmed in self.explanations().values():
            if confirmed and all(e <= lits for e in explained):
                return role
        return None

    def explanations(self) -> dict[frozenset, tuple[tuple[frozenset, ...], str, bool]]:
        """Every put observed to fail (its literals) -> its explanations, where it left the block,
        and whether every explanation is confirmed by another observed failure.

        A put's explanations are its shortest conjunctions of at most ``literal_bound`` literals
        that describe no observed success; none when every conjunction does (the failure is
        then no rule's doing: contact noise, or a cause the language cannot say).
        """
        if self._explained_version == self._successes_seen:
            return self._explained
        failed = [(lits, roles, cell) for lits, (successes, failures, roles, cell) in self._by_literals.items()
                  if failures > successes]
        shortest: dict[frozenset, tuple[frozenset, ...]] = {}
        for lits, _roles, _cell in failed:
            found: tuple[frozenset, ...] = ()
            for n in range(1, self.literal_bound + 1):
                found = _explaining(lits, n, self._succeeded)
                if found:
                    break
            shortest[lits] = found
        # the failures each explanation is one of the shortest explanations of
        covers: dict[frozenset, list[Cell]] = {}
        for lits, _roles, cell in failed:
            for e in shortest[lits]:
                covers.setdefault(e, []).append(cell)
        explained: dict[frozenset, tuple[tuple[frozenset, ...], str, bool]] = {}
        for lits, roles, _cell in failed:
            found = shortest[lits]
            confirmed = bool(found) and all(_confirmed(e, covers.get(e, []), self._domains) for e in found)
            role = max(roles, key=lambda r: (roles[r], r)) if roles else "table"
            explained[lits] = (found, role, confirmed)
        self._explained, self._explained_version = explained, self._successes_seen
        return explained

    def evidence(self, features: PutFeatures) -> Evidence | None:
        return self._evidence.get(features.key)

    # -- learning ----------------------------------------------------------------------------
    def record(self, features: PutFeatures, *, succeeded: bool, role: str | None, physical: bool,
               reward: float, goal_reached: bool, example: tuple | None = None) -> Evidence:
        evidence = self._evidence.setdefault(features.key, Evidence())
        self._features.setdefault(features.key, features)
        if example is not None and evidence.example is None:
            evidence.example = example
        if not physical:
            evidence.unattempted += 1
            return evidence
        self.rewards[(succeeded, goal_reached)] = float(reward)
        lits = self.literals(features)
        successes, failures, roles, _cell = self._by_literals.get(lits, (0, 0, {}, None))
        if succeeded:
            evidence.successes += 1
            self._succeeded.update(conjunctions(lits, self.max_literals))
            successes += 1
        else:
            evidence.failures += 1
            evidence.roles[role] = evidence.roles.get(role, 0) + 1
            failures += 1
            self._failed_pairs.add((features.moved, features.target))
            if role is not None:
                roles = {**roles, role: roles.get(role, 0) + 1}
        if features.target is not None:
            cell = cell_of(features, self.state_active)
            self._by_literals[lits] = (successes, failures, roles, cell)
            for slot in _SLOTS:
                self._domains[slot].add(_slot_value(cell, slot))
            self._successes_seen += 1
            if self.state_literals and not self.state_active and self._context_matters(features, succeeded):
                self._rebuild()
            self._lengthen()
        self.version += 1
        return evidence

    def _lengthen(self) -> None:
        """Let conjunctions one literal longer explain and certify once an observed failure has no
        explanation of ``literal_bound`` literals but has a longer one (a bias shift, as ``_rebuild``'s).

        With conjunctions of up to two literals a put is certified to succeed once every pair of its
        literals was seen in some success; with three, every triple must be, which at ten blocks costs
        two to three times the physics trials (``benchmarks/bench_scale.py``). Conjunctions up to
        ``max_literals`` are recorded from the start, so a longer bound needs no replay."""
        while self.literal_bound < self.max_literals:
            unexplained = [lits for lits, (found, _role, _confirmed) in self.explanations().items() if not found]
            if not any(_explaining(lits, self.literal_bound + 1, self._succeeded) for lits in unexplained):
                return
            self.literal_bound += 1
            self._certified = set()  # certified by shorter conjunctions only
            self._explained_version = -1

    def _context_matters(self, features: PutFeatures, succeeded: bool) -> bool:
        """Note the outcome by where the target stood; True once the same attributes were observed to
        fail in one context and to succeed in another (``learner.evidence.context_dependent``)."""
        counts = self._by_context.setdefault((features.moved, features.target), {})
        tally = counts.setdefault((features.context.support, min(features.context.level, MAX_LEVEL)), [0, 0])
        tally[0 if succeeded else 1] += 1
        return contexts_differ([tuple(t) for t in counts.values()], noisy=self.noisy)

    def _rebuild(self) -> None:
        """Turn on the literals about the state (a bias shift: the simpler language first, the richer one
        once the evidence needs it) and read every physics trial again in it."""
        self.state_active = True
        self._succeeded, self._certified, self._by_literals = set(), set(), {}
        self._domains = {slot: set() for slot in _SLOTS}
        self._explained_version = -1
        for key, evidence in self._evidence.items():
            features = self._features[key]
            if features.target is None:
                continue
            lits = self.literals(features)
            successes, failures, roles, _cell = self._by_literals.get(lits, (0, 0, {}, None))
            if evidence.successes:
                self._succeeded.update(conjunctions(lits, self.max_literals))
            known = {r: n for r, n in evidence.roles.items() if r is not None}
            roles = {**roles, **{r: roles.get(r, 0) + n for r, n in known.items()}}
            cell = cell_of(features, True)
            self._by_literals[lits] = (successes + evidence.successes, failures + evidence.failures, roles, cell)
            for slot in _SLOTS:
                self._domains[slot].add(_slot_value(cell, slot))
        self._successes_seen += 1

    def file(self, features: PutFeatures, blocks: Iterable, state: State, action: Action, observed) -> Evidence:
        """Record one physics outcome (a ``learner.memory.Observed``) of ``action`` in ``state`` among
        ``blocks``, with where a failure left the moved block and the example to repeat it by."""
        role = None if observed.succeeded else failure_role(state, action, observed.next_state)
        return self.record(features, succeeded=observed.succeeded, role=role, physical=observed.physical,
                           reward=observed.reward, goal_reached=observed.goal_reached,
                           example=(tuple(sorted(blocks)), state, action))

    # -- what rule induction reads -----------------------------------------------------------
    def cells(self) -> tuple[dict[Cell, int], dict[Cell, int]]:
        """Observed successes and failures per cell, over every physics-executed put onto a block."""
        successes: dict[Cell, int] = {}
        failures: dict[Cell, int] = {}
        for key, evidence in self._evidence.items():
            features = self._features[key]
            if features.target is None:
                continue
            cell = cell_of(features, self.state_active)
            successes[cell] = successes.get(cell, 0) + evidence.successes
            failures[cell] = failures.get(cell, 0) + evidence.failures
        return successes, failures

    def has_failed(self, features: PutFeatures) -> bool:
        """Whether physics saw a put of these moved and target attributes fail, in any context."""
        return (features.moved, features.target) in self._failed_pairs

    def items(self) -> Iterator[tuple[PutFeatures, Evidence]]:
        for key, evidence in self._evidence.items():
            yield self._features[key], evidence

    def __len__(self) -> int:
        return len(self._evidence)
