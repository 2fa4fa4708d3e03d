"""Calibration of learned outcome probabilities against the probe (CONTRACT section 6d).

Over the probed cells (``truth["cells"]``, ``tabletop.probe``) whose ``success_rate`` is neither 0
nor 1 (physics made the put succeed only sometimes), the mean absolute difference between the
success rate the rules give the cell and the probed one, each cell weighted by its trials. The
rules' rate is read as the cells of section 6 read executability: two blocks with the cell's
attributes on the table at step 0, the lowest ``P`` of the rules ``p_success(put(x,y),P,0)`` they
derive, 100 % when none does (``kb.cells.success_rate_pairs``). Executability rules and causal laws
are not read: a cell a rule forbids but no ``p_success`` rule speaks of counts as 100 %. ``None``
when no probed outcome is uncertain (nothing to calibrate).
"""

from __future__ import annotations

from collections.abc import Iterable

from kb.types import Attributes, Rule


def calibration_error(rules: Iterable[Rule], scene, truth: dict) -> float | None:
    """The trial-weighted mean absolute difference between the rules' success rates and the probed
    ones over the probe's uncertain cells, in 0..1 (see the module docstring); None without any.
    ``scene`` is the probed scenario (its cells are those of its ``[space]``; the rates are asked for
    the attribute combinations of the uncertain cells only)."""
    uncertain = [c for c in truth.get("cells", ()) if 0 < float(c["success_rate"]) < 1]
    if not uncertain:
        return None
    combos = sorted({Attributes.from_dict(c[side]) for c in uncertain for side in ("moved", "target")})
    index = {attrs: i for i, attrs in enumerate(combos)}
    rules = list(rules)
    rates: dict[tuple[int, int], int] = {}
    if rules:
        from kb.cells import success_rate_pairs

        rates = success_rate_pairs(rules, [a.as_dict() for a in combos])
    total = weight = 0.0
    for cell in uncertain:
        pair = (index[Attributes.from_dict(cell["moved"])], index[Attributes.from_dict(cell["target"])])
        trials = float(cell.get("trials", 1))
        total += trials * abs(rates.get(pair, 100) / 100 - float(cell["success_rate"]))
        weight += trials
    return round(total / weight, 6) if weight else None
