"""``tabletop plan --kb FILE`` with causal laws (CONTRACT section 2c) in the file."""

from __future__ import annotations

import json

import pytest

from tests.kb.rulebook import TRIANGLE
from tests.kb.test_kb_plan_cli import tabletop, write

TO_TABLE = "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block(X), block_shape(Y,triangle), step(I)."
LEARNED = f"""% learned in round 1: target shape triangle
{TRIANGLE}

% causal law: where a put ends that this rule forbids: {TRIANGLE}
% support 5 observed failures (5 puts), all ending on the table
{TO_TABLE}
"""


def test_a_learned_file_with_a_rule_and_its_law_plans_as_the_rule_alone(tmp_path):
    both = write(tmp_path / "learned.lp", LEARNED)
    rule = write(tmp_path / "rule.lp", f"{TRIANGLE}\n")
    out = tabletop("plan", "seed-triangle", "--kb", both, "--json")
    alone = tabletop("plan", "seed-triangle", "--kb", rule, "--json")
    assert out.returncode == 0 and alone.returncode == 0, out.stderr + alone.stderr
    payload, expected = json.loads(out.stdout), json.loads(alone.stdout)
    assert payload["plan"] == expected["plan"] and payload["horizon"] == 2 and payload["reachable"] is True
    assert payload["plan"][-1].startswith("put(b2,")  # the triangle goes on top


def test_a_law_alone_is_planned_with_and_its_puts_onto_the_triangle_land_on_the_table(tmp_path):
    law = write(tmp_path / "law.lp", f"% causal law\n{TO_TABLE}\n")
    out = tabletop("plan", "seed-triangle", "--kb", law, "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    # the KB no longer believes that a block stays on the triangle, so the tower puts the triangle on top
    assert payload["horizon"] == 2 and payload["plan"][-1].startswith("put(b2,")
    assert not any(a.endswith(",b2)") for a in payload["plan"])


def test_a_law_that_leaves_the_goal_out_of_reach_is_proven_so_by_search_on_small_scenes(tmp_path):
    scenario = write(tmp_path / "three.toml", """name = "three-triangles"
[[block]]
name = "t1"
color = "red"
shape = "triangle"
[[block]]
name = "t2"
color = "red"
shape = "triangle"
[[block]]
name = "t3"
color = "blue"
shape = "triangle"
[goal]
stack_all = true
""")
    law = write(tmp_path / "law.lp", f"{TO_TABLE}\n")
    out = tabletop("plan", scenario, "--kb", law, "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["reachable"] is False  # a law that can fire: the bound is no proof, the search is
    both = write(tmp_path / "both.lp", LEARNED)
    out = tabletop("plan", scenario, "--kb", both, "--json")
    assert json.loads(out.stdout)["reachable"] is False  # dormant beside its rule: the bound's proof stands
    six = "".join(f'[[block]]\nname = "t{i}"\ncolor = "red"\nshape = "triangle"\n' for i in range(1, 7))
    scenario = write(tmp_path / "six.toml", f'name = "six-triangles"\n{six}[goal]\nstack_all = true\n')
    out = tabletop("plan", scenario, "--kb", law, "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["reachable"] is None  # beyond kb.limits.SEARCH_BLOCKS: no proof


@pytest.mark.parametrize("content, fragment", [
    (f"{TRIANGLE}\nholds(on(Y,table),I+1) :- occurs(put(X,Y),I), block(X), step(I).\n",
     "line 2: a causal law says where the put's own block X lands"),
    ("holds(on(X,table),I+2) :- occurs(put(X,Y),I), block(X), step(I).\n", "line 1: a causal law's head is the step"),
    ("% a law\n\nholds(on(X,L),I+1) :- occurs(put(X,Y),I), block(X), step(I).\n",
     "line 3: the location L in holds(on(X,L),(I+1)) is bound by no body atom"),
    (f"{TO_TABLE}\n#script (python)\nimport os\n#end.\n", "line 2: #script is not allowed"),
])
def test_bad_laws_exit_2_with_one_error_line(tmp_path, content, fragment):
    bad = write(tmp_path / "bad.lp", content)
    out = tabletop("plan", "seed-triangle", "--kb", bad)
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {bad}: ") and fragment in lines[0], lines
    assert "Traceback" not in out.stderr
