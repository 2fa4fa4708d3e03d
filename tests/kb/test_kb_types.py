"""kb.types: the state check shared by scenario files and the knowledge base, and goal pairs."""

from __future__ import annotations

import pytest

from kb.types import TABLE, Goal, State, placement_error


@pytest.mark.parametrize("mapping, fault", [
    ({"a": TABLE, "b": "a"}, None),
    ({"a": "c"}, ("a", "'c' is neither 'table' nor a block")),
    ({"a": "a"}, ("a", "a block cannot rest on itself")),
    ({"a": TABLE, "b": "a", "c": "a"}, ("c", "a already carries b")),
    ({"a": "b", "b": "a", "c": TABLE}, ("a", "cyclic: a, b never reach the table")),
])
def test_placement_error_names_the_first_fault(mapping, fault):
    assert placement_error(mapping) == fault


def test_goal_pairs_of_the_three_forms():
    assert Goal("tower", blocks=("a", "b", "c")).on_relations() == (("a", TABLE), ("b", "a"), ("c", "b"))
    assert Goal("on", relations=(("b", "a"),)).on_relations() == (("b", "a"),)
    assert Goal("stack_all").on_relations() == ()
    with pytest.raises(ValueError, match="at least one block"):
        Goal("tower", blocks=())
    state = State.from_mapping({"a": TABLE, "b": "a", "c": TABLE})
    assert Goal("tower", blocks=("a", "b")).satisfied(state)
    assert not Goal("tower", blocks=("a", "b", "c")).satisfied(state)
    assert not Goal("stack_all").satisfied(state)
