"""Rule scoring (tabletop.truth.precision_recall_f1, CONTRACT section 6): the conventions for empty
sides, and precision and recall not swapped."""
from __future__ import annotations

from tabletop.truth import precision_recall_f1


def test_conventions_and_an_asymmetric_case():
    assert precision_recall_f1(set(), set()) == (1.0, 1.0, 1.0)
    assert precision_recall_f1(set(), {1, 2}) == (1.0, 0.0, 0.0)  # forbids nothing: nothing wrong, all missed
    assert precision_recall_f1({1, 2}, set()) == (0.0, 1.0, 0.0)
    assert precision_recall_f1({1, 2}, {2, 3, 4}) == (0.5, 0.3333, 0.4)
