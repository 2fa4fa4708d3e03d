"""Algorithm 1 of Sridharan & Rainge 2014: a table of relative utilities over block properties.

For every state of a learned policy, the best and the worst action by Q value
are taken; the row of the table that describes each action's moved block and
target (their colours, shapes and sizes, hence also their relations) is
incremented (best) or decremented (worst). Tables of several scenes are summed;
rows with large negative utility are candidate forbidden puts.

A row is a ``Cell``: the attributes of the moved block and of the target (or
the table), and where the target stands (its support and level, CONTRACT section 2b). Its relations (same or different colour, shape, size) are shown in the
table's labels; rule induction reads the attributes through ``Literal.holds``.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping

from kb.types import Action, Attributes, Block, Cell, State

Attrs = Attributes  # the name earlier releases used here
__all__ = ["Attrs", "Cell", "UtilityTable"]


class UtilityTable:
    """Relative utilities per cell, summed over scenes (Table 1 of the paper).

    Kept twice: ``utility`` by the paper's rows (the attributes alone) and ``by_context`` by rows that
    also tell where the target stands; ``view(state=True)`` is the table of the latter, for rules
    about the state (``learner.config.LearningConfig.rule_language``).
    """

    def __init__(self) -> None:
        self.utility: dict[Cell, float] = defaultdict(float)
        self.by_context: dict[Cell, float] = defaultdict(float)
        self.scenes = 0
        self.per_state = False  # whether scenes added per-state means (see add_policy)

    def add_policy(self, q_values: Mapping[State, Mapping[Action, float]], blocks: Iterable[Block], *,
                   per_state: bool = False) -> None:
        """Algorithm 1's inner loop for one scene's learned Q-table.

        ``per_state``: the scene adds each cell's mean over the states whose row holds it (in
        [-1, 1]) instead of its sum. The relational learner's policy has a row for every state it
        visited (its values generalise), so sums grow with how often a cell was met, and a relative
        threshold would then see only the most common cells.
        """
        by_name = {b.name: b for b in blocks}
        for table, context in ((self.utility, False), (self.by_context, True)):
            sums: dict[Cell, float] = defaultdict(float)
            rows: dict[Cell, int] = defaultdict(int)
            for state, row in q_values.items():
                if len(row) < 2:
                    continue
                cells = {action: Cell.of(action, by_name, state if context else None) for action in row}
                for cell in cells.values():
                    rows[cell] += 1
                high, low = max(row.values()), min(row.values())
                if high == low:
                    continue  # no preference learned in this state
                best = [a for a, v in row.items() if v == high]
                worst = [a for a, v in row.items() if v == low]
                for action in best:  # tied actions share the state's +1 (and -1): no bias by name
                    sums[cells[action]] += 1.0 / len(best)
                for action in worst:
                    sums[cells[action]] -= 1.0 / len(worst)
            for cell, value in sums.items():
                table[cell] += value / rows[cell] if per_state else value
        self.per_state = self.per_state or per_state
        self.scenes += 1

    def merge(self, other: UtilityTable) -> None:
        for cell, value in other.utility.items():
            self.utility[cell] += value
        for cell, value in other.by_context.items():
            self.by_context[cell] += value
        self.scenes += other.scenes
        self.per_state = self.per_state or other.per_state

    def view(self, state: bool) -> UtilityTable:
        """This table, by rows that tell where the target stands when ``state`` (else itself)."""
        if not state:
            return self
        view = UtilityTable()
        view.utility, view.scenes, view.per_state = self.by_context, self.scenes, self.per_state
        return view

    def candidates(self, threshold: float) -> list[Cell]:
        """Rows onto a block with utility <= -threshold x the largest absolute utility of such rows.

        Puts onto the table are left out of the scale: they are the worst action in
        every state where nothing fails (they undo progress), so they would drown
        the rows that matter for executability.

        A table of per-state means (the relational learner's) takes every negative row onto a
        block: a state has one worst action, so where a third of the puts fail each failing
        cell is the worst in only a few of its states, and its mean is small but negative,
        while a put that succeeds is never a state's worst while a failing one is legal.
        """
        rows = {c: v for c, v in self.utility.items() if c.target is not None}
        if self.per_state:
            return sorted((c for c, v in rows.items() if v < 0), key=Cell.sort_key)
        scale = max((abs(v) for v in rows.values()), default=0.0)
        if scale == 0:
            return []
        return sorted((c for c, v in rows.items() if v < 0 and v <= -threshold * scale), key=Cell.sort_key)

    def rows(self) -> list[tuple[str, float]]:
        """(label, utility) sorted from the most negative, for logs and telemetry."""
        return [(c.label(), v) for c, v in sorted(self.utility.items(),
                                                              key=lambda kv: (kv[1], kv[0].sort_key()))]
