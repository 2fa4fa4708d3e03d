"""Solving with clingo: with a time limit, and over externals switched from query to query.

A search that runs past the deadline is cancelled and ends in ``SolveTimeout``
with a message that says what was being solved, instead of hanging the caller
(``solve_within``). A program ground once and asked of many states switches the
state in through its externals (``Externals``, ``external_literals``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence

import clingo

from kb.errors import SolveTimeout
from kb.types import TABLE

CLINGO_ARGS = ["--warn=none"]  # every Control of the knowledge base's programs


def solve_within(ctl: clingo.Control, deadline: float, what: str,
                 on_model: Callable[[clingo.Model], bool | None] | None = None,
                 assumptions: Sequence[int] = ()) -> clingo.SolveResult:
    """Solve ``ctl`` until ``deadline`` (a ``time.perf_counter()`` value) or raise ``SolveTimeout``."""
    remaining = deadline - time.perf_counter()
    if remaining <= 0:
        raise SolveTimeout(f"{what}: time limit reached before solving started")
    with ctl.solve(on_model=on_model, assumptions=list(assumptions), async_=True) as handle:
        if not handle.wait(remaining):
            handle.cancel()
            handle.wait()
            raise SolveTimeout(f"{what}: no answer within the time limit; the search was cancelled")
        return handle.get()


def location_pairs(names: Sequence[str]) -> list[tuple[str, str]]:
    """Every ``(block, location)`` of a put or an ``on`` among ``names``: the keys of the externals
    ``init(B,L)`` and ``kb_put(B,L)``."""
    return [(b, loc) for b in names for loc in [TABLE, *names] if b != loc]


def external_literals(ctl: clingo.Control, name: str,
                      pairs: Iterable[tuple[str, str]]) -> dict[tuple[str, str], int]:
    """The program literals of the ground externals ``name(a,b)`` for each ``(a, b)`` of ``pairs``:
    assigning an external by its literal skips a symbol lookup."""
    atoms = ctl.symbolic_atoms
    return {(a, b): atoms[clingo.Function(name, [clingo.Function(a), clingo.Function(b)])].literal
            for a, b in pairs}


class Externals:
    """Externals of one ground program switched to a set of keys: ``switch(keys)`` leaves exactly the
    externals of ``keys`` true (all start false), assigning only those that changed since the last
    switch. A state goes in as the keys ``state.on`` of its ``init(B,L)`` externals, a put as one key.
    ``literals`` gives each key's external: its program literal (``external_literals``) or its symbol."""

    def __init__(self, ctl: clingo.Control, literals: Mapping[Hashable, int | clingo.Symbol]) -> None:
        self._ctl = ctl
        self._literals = literals
        self._true: set = set()

    def switch(self, keys: Iterable[Hashable]) -> None:
        want = set(keys)
        for key in self._true - want:
            self._ctl.assign_external(self._literals[key], False)
        for key in want - self._true:
            self._ctl.assign_external(self._literals[key], True)
        self._true = want
