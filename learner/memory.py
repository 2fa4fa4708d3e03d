"""Transition memory: what physics did, keyed by state, action and the blocks' attributes.

In ``cached`` physics mode only transitions never seen are executed in MuJoCo;
the rest of learning replays this memory (the paper's "combination of
simulation and real-world trials"). The memory is also the evidence that
rule induction must respect: a rule may never forbid a put observed to succeed.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from kb.types import Action, Block, State

Signature = tuple[tuple[str, str, str, str], ...]


def signature(blocks: tuple[Block, ...]) -> Signature:
    """The blocks' attributes, hashable: ((name, color, shape, size), ...) sorted by name."""
    return tuple(sorted((b.name, b.color, b.shape, b.size) for b in blocks))


def blocks_of(sig: Signature) -> tuple[Block, ...]:
    """The blocks a ``signature`` describes, in its order (by name)."""
    return tuple(Block(name, color, shape, size) for name, color, shape, size in sig)


@dataclass(frozen=True)
class Observed:
    """One executed put, as physics answered it."""

    next_state: State
    reward: float
    succeeded: bool
    goal_reached: bool
    fault: str | None = None
    physical: bool = True   # False: not evidence (physics could not attempt it, or became unstable)
    vetoed: bool = False    # the trainer said "no" before the put: it was not made (never stored)

    @classmethod
    def from_outcome(cls, outcome) -> Observed:
        """What one executed put (a ``learner.protocol.Outcome``) tells; a MuJoCo fault is no evidence."""
        return cls(outcome.state_after, float(outcome.reward), bool(outcome.succeeded),
                   bool(outcome.goal_reached), outcome.fault, physical=outcome.fault is None)


@dataclass
class Record:
    observed: Observed                 # the latest outcome
    successes: int = 0                 # physics executions that had the intended effect
    failures: int = 0                  # ... and that did not
    unattempted: int = 0               # outcomes that are no evidence (a MuJoCo fault, an impossible layout)
    last_success: Observed | None = None
    last_failure: Observed | None = None

    @property
    def count(self) -> int:
        return self.successes + self.failures

    @property
    def replayed(self) -> Observed:
        """What a cached replay returns: the outcome physics gave most often (the latest on a tie),
        so a put verified as succeeding twice out of three is replayed as a success."""
        if self.successes > self.failures and self.last_success is not None:
            return self.last_success
        if self.failures > self.successes and self.last_failure is not None:
            return self.last_failure
        return self.observed


class TransitionMemory:
    def __init__(self) -> None:
        self._records: dict[tuple[Signature, State, Action], Record] = {}
        self.version = 0  # grows with every stored outcome (what reads the memory may cache by it)

    def get(self, sig: Signature, state: State, action: Action) -> Record | None:
        return self._records.get((sig, state, action))

    def store(self, sig: Signature, state: State, action: Action, observed: Observed) -> Record:
        key = (sig, state, action)
        self.version += 1
        record = self._records.get(key)
        if record is None:
            record = self._records[key] = Record(observed)
        else:  # executed again (every-step mode, verification, a retry): keep the latest, count every trial
            record.observed = observed
        if not observed.physical:
            record.unattempted += 1
        elif observed.succeeded:
            record.successes += 1
            record.last_success = observed
        else:
            record.failures += 1
            record.last_failure = observed
        return record

    def __len__(self) -> int:
        return len(self._records)

    def items(self) -> Iterator[tuple[tuple[Signature, State, Action], Record]]:
        return iter(self._records.items())
