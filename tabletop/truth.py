"""What is really so: scoring rules against the probed truth (the trainer's world model built on it
is ``tabletop.trainer_world``).

Scoring (CONTRACT section 6): a cell is forbidden by rules R when R derives
``-occurs(put(x,y),0)`` for two blocks with the cell's attributes
(``kb.cells.forbidden_pairs``); truly forbidden when the physics probe found
that the put does not leave x on y. Precision and recall are over forbidden
cells; with none on either side both are 1.0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from kb.cells import forbidden_pairs
from kb.types import Attributes, Rule

Combo = Attributes  # the name earlier releases used here
_key = Attributes.from_dict


def truth_cells(truth: dict) -> set[tuple[Combo, Combo]]:
    return {(_key(c["moved"]), _key(c["target"])) for c in truth["cells"] if c["forbidden"]}


def rule_cells(rules: Iterable[Rule], combos: Sequence[dict[str, str]]) -> set[tuple[Combo, Combo]]:
    rules = list(rules)
    if not rules:
        return set()
    return {(_key(combos[i]), _key(combos[j])) for i, j in forbidden_pairs(rules, list(combos))}


def precision_recall_f1(predicted: set, actual: set) -> tuple[float, float, float]:
    if not predicted and not actual:
        return 1.0, 1.0, 1.0
    hits = len(predicted & actual)
    precision = hits / len(predicted) if predicted else 1.0
    recall = hits / len(actual) if actual else 1.0
    f1 = 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)
    return round(precision, 4), round(recall, 4), round(f1, 4)


def score_rules(rules: Iterable[Rule], scene, truth: dict) -> tuple[float, float, float]:
    """Precision, recall, F1 of ``rules`` over the scene's space against the probe."""
    predicted = rule_cells(rules, scene.space.combinations())
    return precision_recall_f1(predicted, truth_cells(truth))


def __getattr__(name: str):
    if name == "TrainerWorld":  # moved to tabletop.trainer_world; this name is kept for one release
        from tabletop.trainer_world import TrainerWorld

        return TrainerWorld
    raise AttributeError(f"module 'tabletop.truth' has no attribute {name!r}")
