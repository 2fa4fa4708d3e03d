"""kb.types: the state and put checks shared by scenario files, the knowledge base and the simulator,
and goal pairs."""

from __future__ import annotations

import pytest

from kb.types import (
    TABLE,
    Action,
    Goal,
    State,
    check_put,
    check_state,
    placement_error,
    put_error,
    state_error,
)


@pytest.mark.parametrize("mapping, fault", [
    ({"a": TABLE, "b": "a"}, None),
    ({"a": "c"}, ("a", '"c" is neither "table" nor a block')),
    ({"a": "a"}, ("a", "a block cannot rest on itself")),
    ({"a": TABLE, "b": "a", "c": "a"}, ("c", "a already carries b")),
    ({"a": "b", "b": "a", "c": TABLE}, ("a", "cyclic: a, b never reach the table")),
])
def test_placement_error_names_the_first_fault(mapping, fault):
    assert placement_error(mapping) == fault


def test_state_error_wants_exactly_the_blocks_then_a_placement():
    blocks = ("a", "b", "c")
    assert state_error(State.from_mapping({"a": TABLE, "b": "a", "c": TABLE}), blocks) is None
    assert "must place exactly the blocks a, b, c" in state_error(State.all_on_table(["a", "b"]), blocks)
    twice = State((("a", TABLE), ("a", "b"), ("b", TABLE), ("c", TABLE)))
    assert "must place exactly" in state_error(twice, blocks)
    cyclic = State.from_mapping({"a": "b", "b": "a", "c": TABLE})
    assert state_error(cyclic, blocks).endswith("a: cyclic: a, b never reach the table")
    with pytest.raises(ValueError, match="cyclic"):
        check_state(cyclic, blocks)


@pytest.mark.parametrize("action, reason", [
    ("put(c,b)", None),
    ("put(b,table)", None),
    ("put(b,a)", None),  # already there: the gripper can still attempt it
    ("put(x,a)", "put(x,a): unknown block 'x' (blocks: a, b, c)"),
    ("put(c,y)", "put(c,y): unknown location 'y' (table or a block)"),
    ("put(c,c)", "put(c,c): a block cannot be put on itself"),
    ("put(a,c)", "put(a,c): a carries b; move that first"),
    ("put(c,a)", "put(c,a): a already carries b"),
])
def test_put_error_names_first_what_is_wrong(action, reason):
    state = State.from_mapping({"a": TABLE, "b": "a", "c": TABLE})
    assert put_error(state, Action.parse(action)) == reason
    if reason is not None:
        with pytest.raises(ValueError, match="put"):
            check_put(state, Action.parse(action))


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
