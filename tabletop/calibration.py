"""Calibration of learned outcome probabilities against the probe (CONTRACT section 6d).

Over the probed cells (``truth["cells"]``, ``tabletop.probe``) whose ``success_rate`` is neither 0
nor 1 (physics made the put succeed only sometimes), the mean absolute difference between the
success rate the KB believes of the cell's put and the probed one, each cell weighted by its trials.
The KB's belief is read as the cells of section 6 read executability: two blocks with the cell's
attributes on the table at step 0 and

* 0 when the rules forbid the put (they derive ``-occurs(put(x,y),0)``, ``kb.cells.forbidden_pairs``):
  the KB believes it never succeeds, so a deterministic rule against a put that the probe saw
  succeed 5 % of the time is off by 0.05, not by 0.95;
* else the lowest ``P`` of the rules ``p_success(put(x,y),P,0)`` they derive, in percent
  (``kb.cells.success_rate_pairs``);
* else 100 %.

Causal laws are not read. ``calibration_cells`` gives the per-cell ``[predicted, probed, trials]``
behind the error (the points of the sweep report's reliability diagram); ``calibration`` both at
once from one pair of solves. ``None`` (and no cells) when no probed outcome is uncertain
(nothing to calibrate).

``transition_calibration`` takes the same measure over the probed *transitions* of section 6b
instead of the cells: the puts of the scenario's own blocks (and of its attribute variations) in the
states they meet, each read in its state (rules that read the state count). It says how well the KB
knows the puts the robot can actually make; the cells' error also counts every uncertain pair of the
space that the run never met.
"""

from __future__ import annotations

from collections.abc import Iterable

from kb.types import Action, Attributes, Rule

DIGITS = 4
"""``calibration_cells`` rounds the predicted and the probed rate to this many digits."""


def _uncertain_cells(rules: Iterable[Rule], truth: dict) -> list[tuple[float, float, int]]:
    """``(predicted, probed, trials)`` of each uncertain probed cell, in the probe's order, unrounded."""
    uncertain = [c for c in truth.get("cells", ()) if 0 < float(c["success_rate"]) < 1]
    if not uncertain:
        return []
    combos = sorted({Attributes.from_dict(c[side]) for c in uncertain for side in ("moved", "target")})
    index = {attrs: i for i, attrs in enumerate(combos)}
    rules = list(rules)
    rates: dict[tuple[int, int], int] = {}
    forbidden: set[tuple[int, int]] = set()
    if rules:
        from kb.cells import forbidden_pairs, success_rate_pairs

        as_dicts = [a.as_dict() for a in combos]
        forbidden = forbidden_pairs(rules, as_dicts)
        rates = success_rate_pairs(rules, as_dicts)
    out = []
    for cell in uncertain:
        pair = (index[Attributes.from_dict(cell["moved"])], index[Attributes.from_dict(cell["target"])])
        predicted = 0.0 if pair in forbidden else rates.get(pair, 100) / 100
        out.append((predicted, float(cell["success_rate"]), int(cell.get("trials", 1))))
    return out


def _error(cells: list[tuple[float, float, int]]) -> float | None:
    weight = sum(trials for _, _, trials in cells)
    if not weight:
        return None
    return round(sum(trials * abs(predicted - probed) for predicted, probed, trials in cells) / weight, 6)


def _rounded(cells: list[tuple[float, float, int]]) -> list[list[float | int]]:
    return [[round(predicted, DIGITS), round(probed, DIGITS), trials] for predicted, probed, trials in cells]


def calibration(rules: Iterable[Rule], truth: dict) -> tuple[float | None, list[list[float | int]]]:
    """``(calibration_error(...), calibration_cells(...))`` from one reading of the rules (two clingo
    solves), as the run's summary needs both."""
    cells = _uncertain_cells(rules, truth)
    return _error(cells), _rounded(cells)


def calibration_error(rules: Iterable[Rule], truth: dict) -> float | None:
    """The trial-weighted mean absolute difference between the success rates the KB believes (0 for a
    put the rules forbid, else the lowest ``p_success``, else 100 %) and the probed ones over the
    probe's uncertain cells, in 0..1 and rounded to 6 digits (see the module docstring); None without
    any. It is the trial-weighted mean of ``|predicted - probed|`` over ``calibration_cells``, taken
    before their rounding to 4 digits. ``truth`` is the probe's result (``tabletop.probe``): the cells
    are its ``cells``, and the rates are asked for the attribute combinations of the uncertain ones only."""
    return _error(_uncertain_cells(rules, truth))


def calibration_cells(rules: Iterable[Rule], truth: dict) -> list[list[float | int]]:
    """The cells behind ``calibration_error``: ``[predicted, probed, trials]`` for each probed cell whose
    success rate is neither 0 nor 1, in the probe's order, the rates in 0..1 rounded to 4 digits
    (``DIGITS``); ``[]`` without any."""
    return _rounded(_uncertain_cells(rules, truth))


def _transition_cells(rules: Iterable[Rule], transitions: dict) -> list[tuple[float, float, int]]:
    """``(predicted, probed, trials)`` of each probed transition whose success rate is neither 0 nor 1,
    in the probe's order: 0 when the executability rules forbid the put in its state, else the
    ``p_success`` the rules give it there (``KnowledgeBase.success_rate``), else 100 %."""
    rows = [r for r in transitions.get("rows", ()) if 0 < float(r["success_rate"]) < 1]
    if not rows:
        return []
    from kb.knowledge_base import KnowledgeBase
    from kb.rule_kinds import split_rules
    from tabletop.transition_probe import parse_state, truth_block_sets

    executability, _laws, rates = split_rules(rules)
    read = executability + rates  # causal laws are not read
    sets = truth_block_sets(transitions)
    kbs: dict[int, KnowledgeBase] = {}  # one per block set: executability and rates, ground once
    out = []
    for row in rows:
        index = row["blocks"]
        if index not in kbs:
            kbs[index] = KnowledgeBase(sets[index], read)
        kb = kbs[index]
        state, action = parse_state(row["state"]), Action.parse(row["action"])
        predicted = 0.0 if kb.rules_forbid(action, state) else kb.success_rate(state, action) / 100
        out.append((predicted, float(row["success_rate"]), int(row.get("trials", 1))))
    return out


def transition_calibration(rules: Iterable[Rule], transitions: dict) -> tuple[float | None, list[list[float | int]]]:
    """Section 6d over the probed transitions (``tabletop.transition_probe.probe_transitions``): the
    trial-weighted mean absolute difference between the success rate the KB believes of each uncertain
    transition in its state and the probed one, and the ``[predicted, probed, trials]`` behind it; (None,
    []) when no probed transition is uncertain."""
    cells = _transition_cells(rules, transitions)
    return _error(cells), _rounded(cells)
