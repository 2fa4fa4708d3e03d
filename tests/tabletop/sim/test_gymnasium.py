"""The Gymnasium surface (CONTRACT section 7): registered ids, make, the two masks, kb=, the time limit."""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tabletop  # registers the ids
from kb.errors import InputError
from kb.knowledge_base import KnowledgeBase
from kb.rules import parse_rules
from kb.types import Action
from tabletop.cli.plan import plan_payload
from tabletop.gym_registration import ENTRY_POINT, MAX_EPISODE_STEPS, env_id
from tabletop.scenario import bundled_scenarios, load_scene, resolve_scene_path

ROOT = Path(__file__).resolve().parents[3]
SEED_ID = "tabletop/seed-triangle-v0"
SEED = load_scene(resolve_scene_path("seed-triangle"))
ACTIONS = [str(a) for a in SEED.actions()]
# CONTRACT section 2: "no block can be placed on a triangle" (b2 is seed-triangle's triangle)
NOTHING_ON_TRIANGLES = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."


def index(text: str) -> int:
    return ACTIONS.index(str(Action.parse(text)))


def kb_mask_of(env, rules) -> list[int]:
    """The mask computed from the KB directly, for the simulator's current state."""
    scene = env.unwrapped.scene
    legal = set(KnowledgeBase(scene.blocks, rules).legal_actions(env.unwrapped.simulator.state))
    return [int(a in legal) for a in scene.actions()]


def make(**kwargs):
    return gymnasium.make(SEED_ID, **kwargs)


# --- registration (no physics) ------------------------------------------------------------------


def test_every_bundled_scenario_is_registered():
    names = sorted(bundled_scenarios())
    assert len(names) >= 10
    for name in names:
        spec = gymnasium.spec(env_id(name))
        assert spec.id == f"tabletop/{name}-v0"
        assert spec.entry_point == ENTRY_POINT  # a string: MuJoCo is imported by make, not by import tabletop
        assert spec.kwargs == {"scene": name, "max_puts": None}
        assert spec.max_episode_steps == MAX_EPISODE_STEPS


@pytest.mark.parametrize("order", ["tabletop first", "gymnasium first"])
def test_import_tabletop_registers_without_importing_gymnasium(order):
    code = {
        "tabletop first": (
            "import sys, tabletop\n"
            "assert not {'gymnasium', 'mujoco', 'dm_control', 'clingo', 'numpy'} & set(sys.modules), sorted(sys.modules)\n"
            "import gymnasium\n"),
        "gymnasium first": "import gymnasium, tabletop, sys\n",
    }[order] + (
        "ids = sorted(k for k in gymnasium.registry if k.startswith('tabletop/'))\n"
        "print(' '.join(ids))\n"
        "from importlib.machinery import SourceFileLoader\n"
        "assert type(gymnasium.__loader__) is SourceFileLoader and gymnasium.__spec__.loader is gymnasium.__loader__\n"
        "assert not any(type(f).__name__ == '_RegisterAfterImport' for f in sys.meta_path)\n"
        "assert 'mujoco' not in sys.modules\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == sorted(env_id(name) for name in bundled_scenarios())


# --- make, spaces and masks (physics) -----------------------------------------------------------


@pytest.mark.physics
def test_make_gives_the_tabletop_with_one_put_per_step():
    from tabletop.sim.gym_env import TabletopGymEnv

    env = make()
    assert isinstance(env.unwrapped, TabletopGymEnv) and env.unwrapped.scene.name == "seed-triangle"
    assert env.action_space.n == len(ACTIONS) == 9
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for key in ("action_mask", "kb_action_mask"):
        assert info[key].dtype == np.int8 and info[key].shape == (len(ACTIONS),)
    obs, reward, terminated, truncated, info = env.step(index("put(b3,b1)"))
    assert info["succeeded"] and info["action"] == "put(b3,b1)" and obs["on"].tolist() == [0, 0, 1]
    assert reward == -1.0 and not terminated and not truncated


@pytest.mark.physics
@pytest.mark.parametrize("action", [-1, -9, 9, "1", 1.0, True, np.array([1])])
def test_an_action_outside_the_space_is_refused_before_anything_moves(action):
    env = make()
    env.reset(seed=0)
    before = env.unwrapped.simulator.state
    with pytest.raises(ValueError, match=r"^action .* is not in the action space Discrete\(9\)"):
        env.step(action)  # -1 used to put b3 on b2 (the last put of the list)
    assert env.unwrapped.simulator.state == before
    assert env.step(np.int64(index("put(b3,b1)")))[4]["action"] == "put(b3,b1)"  # numpy integers are in it


@pytest.mark.physics
@pytest.mark.parametrize("action", [np.uint64(5), np.array(5), np.int8(5), 5])
def test_every_integer_in_range_is_an_action(action):
    env = make()
    env.reset(seed=0)
    assert env.step(action)[4]["action"] == ACTIONS[5]


@pytest.mark.physics
def test_kb_action_mask_is_the_kbs_answer_and_within_the_physical_mask():
    """seed-triangle knows no rules: the mask is the domain's executability conditions, state by state."""
    env = make()
    _, info = env.reset(seed=0)
    # every block on the table: the KB refuses only the puts onto the table (where they already are)
    assert info["kb_action_mask"].tolist() == [int(not a.endswith(",table)")) for a in ACTIONS]
    for text in ["put(b3,b1)", "put(b2,b3)", "put(b1,b2)", "put(b3,table)"]:
        assert info["kb_action_mask"].tolist() == kb_mask_of(env, SEED.known_rules)
        assert np.all(info["kb_action_mask"] <= info["action_mask"])
        info = env.step(index(text))[4]
    assert info["kb_action_mask"].tolist() == kb_mask_of(env, SEED.known_rules)


@pytest.mark.physics
def test_the_scenarios_known_rules_shape_the_mask(tmp_path):
    text = resolve_scene_path("seed-triangle").read_text(encoding="utf-8")
    known = text.replace("known = []", f"known = [{NOTHING_ON_TRIANGLES!r}]")
    assert known != text
    path = tmp_path / "known-triangle.toml"
    path.write_text(known.replace('name = "seed-triangle"', 'name = "known-triangle"'), encoding="utf-8")
    env = make(scene=str(path))
    _, info = env.reset(seed=0)
    rules = env.unwrapped.scene.known_rules
    assert [r.text for r in rules] == [NOTHING_ON_TRIANGLES]
    assert info["kb_action_mask"].tolist() == kb_mask_of(env, rules)
    assert info["kb_action_mask"][index("put(b1,b2)")] == 0 and info["kb_action_mask"][index("put(b3,b2)")] == 0
    assert info["kb_action_mask"][index("put(b2,b1)")] == 1 and info["action_mask"][index("put(b1,b2)")] == 1


@pytest.mark.physics
def test_kb_rule_text_removes_the_puts_onto_the_triangle():
    plain = make().reset(seed=0)[1]["kb_action_mask"]
    env = make(kb=NOTHING_ON_TRIANGLES)
    _, info = env.reset(seed=0)
    onto_triangle = [index("put(b1,b2)"), index("put(b3,b2)")]
    expected = plain.copy()
    expected[onto_triangle] = 0
    assert info["kb_action_mask"].tolist() == expected.tolist()
    rules = parse_rules(NOTHING_ON_TRIANGLES, source="test")
    assert [r.text for r in env.unwrapped.knowledge_base.rules] == [r.text for r in rules]
    _, _, _, _, info = env.step(index("put(b3,b1)"))  # b3 on b1: still nothing onto b2
    assert info["kb_action_mask"].tolist() == kb_mask_of(env, rules)
    assert info["kb_action_mask"][index("put(b3,b2)")] == 0 and info["action_mask"][index("put(b3,b2)")] == 1


@pytest.mark.physics
def test_kb_rule_files_as_str_path_or_list(tmp_path):
    path = tmp_path / "triangle.lp"
    path.write_text(f"% nothing on a triangle\n{NOTHING_ON_TRIANGLES}\n", encoding="utf-8")
    masks = [make(kb=kb).reset(seed=0)[1]["kb_action_mask"].tolist()
             for kb in (NOTHING_ON_TRIANGLES, str(path), path, [path, NOTHING_ON_TRIANGLES])]
    assert all(mask == masks[0] for mask in masks)


@pytest.mark.physics
@pytest.mark.parametrize("bad", [
    "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle)",  # no final period: clingo's syntax error
    "-occurs(put(X,Y),I) :- block_shape(Y,triangle), step(I).",   # X unsafe
    "#include \"x.lp\". -occurs(put(X,Y),I) :- block(X), loc(Y), step(I).",
    "occurs(put(X,Y),I) :- block(X), loc(Y), step(I).",
])
def test_bad_kb_text_is_an_input_error(bad):
    with pytest.raises(InputError) as raised:
        make(kb=bad)
    assert raised.value.source == "kb="


@pytest.mark.physics
def test_bad_kb_file_gives_the_plan_commands_error(tmp_path):
    bad = tmp_path / "bad.lp"
    bad.write_text("-occurs(put(X,Y),I) :- block_shape(Y,triangle), step(I).\n", encoding="utf-8")
    for path in (bad, tmp_path / "missing.lp"):
        with pytest.raises(InputError) as planned:
            plan_payload("seed-triangle", [str(path)])
        with pytest.raises(InputError) as made:
            make(kb=str(path))
        assert made.value.line() == planned.value.line()
        assert made.value.source == str(path)
    with pytest.raises(TypeError, match="kb must be"):
        make(kb=3)


@pytest.mark.parametrize(("kb", "line"), [
    ("\x00", '"\\u0000": no such file'),  # a raw ValueError (embedded null byte) from os.stat
    ("rules\x00.lp", '"rules\\u0000.lp": no such file'),
    ("", '"": no such file'),
    ("missing.lp", "missing.lp: no such file"),
])
def test_a_kb_str_that_is_no_rule_text_is_a_path_and_a_missing_one_is_the_plan_commands_error(kb, line):
    with pytest.raises(InputError) as raised:
        make(kb=kb)
    assert raised.value.line() == line
    if "\x00" not in kb:  # the command line cannot pass a NUL
        with pytest.raises(InputError) as planned:
            plan_payload("seed-triangle", [kb])
        assert planned.value.line() == line


@pytest.mark.parametrize("text", ["% no rules\n", "#const n = 3.", "a :- b."])
def test_a_kb_str_with_a_newline_or_a_directive_or_a_rule_arrow_is_rule_text(text):
    """Without ``(`` these were taken as file paths (``a :- b.: no such file``); they are rule text."""
    from tabletop.kb_mask import is_rule_text, read_kb

    assert is_rule_text(text) and not is_rule_text("rules.lp") and not is_rule_text("\x00")
    if text.startswith("%"):
        assert read_kb(text) == ([], [])
    else:
        with pytest.raises(InputError) as raised:
            make(kb=text)
        assert raised.value.source == "kb=" and raised.value.where == "line 1"


# --- the other keywords: refused as the command line and the scenario tables refuse them (no physics) ---


@pytest.mark.parametrize(("kwargs", "line"), [
    # jitter=1e6 hung the first put; inf overflowed in it; nan was taken
    ({"jitter": 1e6}, "gymnasium.make(...).jitter: 1000000.0 is outside [0.0, 0.05]"),
    ({"jitter": float("inf")}, "gymnasium.make(...).jitter: inf is outside [0.0, 0.05]"),
    ({"jitter": float("nan")}, "gymnasium.make(...).jitter: nan is outside [0.0, 0.05]"),
    ({"jitter": -0.01}, "gymnasium.make(...).jitter: -0.01 is outside [0.0, 0.05]"),
    ({"settle_cap_s": float("inf")}, "gymnasium.make(...).settle_cap_s: inf is outside (0.0, 10.0]"),
    ({"settle_cap_s": 0}, "gymnasium.make(...).settle_cap_s: 0 is outside (0.0, 10.0]"),
    ({"settle_cap_s": "1"}, 'gymnasium.make(...).settle_cap_s: must be a number, got "1"'),
    ({"early_settle": "no"}, 'gymnasium.make(...).early_settle: must be true or false, got "no"'),
    ({"max_puts": -1}, "gymnasium.make(...).max_puts: -1: must be a whole number in [1, 10000]"),
    ({"max_puts": 0}, "gymnasium.make(...).max_puts: 0: must be a whole number in [1, 10000]"),
    ({"max_puts": 2.5}, "gymnasium.make(...).max_puts: 2.5: must be a whole number in [1, 10000]"),
    ({"max_puts": 10**30}, f"gymnasium.make(...).max_puts: {10**30}: must be a whole number in [1, 10000]"),
    ({"seed": 2**70}, f"gymnasium.make(...).seed: {2**70}: must be a whole number in [0, 4294967295]"),
    ({"seed": -1}, "gymnasium.make(...).seed: -1: must be a whole number in [0, 4294967295]"),
    ({"seed": 1.0}, "gymnasium.make(...).seed: 1.0: must be a whole number in [0, 4294967295]"),
])
def test_bad_keywords_are_input_errors_naming_them_before_any_physics(kwargs, line):
    with pytest.raises(InputError) as raised:
        make(**kwargs)
    assert raised.value.line() == line


def test_numpy_scalars_are_taken_as_the_numbers_they_hold():
    from tabletop.sim.gym_env import TabletopGymEnv

    env = TabletopGymEnv("seed-triangle", jitter=np.float32(0.01), max_puts=np.int64(5), seed=np.int64(1),
                         early_settle=np.bool_(True))
    assert env.max_puts == 5 and type(env.max_puts) is int and env.simulator.jitter == pytest.approx(0.01)
    with pytest.raises(InputError, match=r"^gymnasium\.make\(\.\.\.\)\.jitter: "):
        TabletopGymEnv("seed-triangle", jitter=np.float64(1e6))


def test_the_keywords_take_the_scenario_tables_bounds():
    """The same values as a scenario's [physics] table: the bounds are ``tabletop.sim.params``'s."""
    from tabletop.sim.gym_env import TabletopGymEnv
    from tabletop.sim.params import MAX_JITTER, MAX_SETTLE_CAP_S, physics_params

    table = {"jitter": MAX_JITTER * 2, "settle_cap_s": MAX_SETTLE_CAP_S + 1, "early_settle": 1}
    for key, value in table.items():
        with pytest.raises(InputError) as scenario:
            physics_params({key: value}, "s.toml")
        with pytest.raises(InputError) as made:
            TabletopGymEnv("seed-triangle", **{key: value})
        assert made.value.message == scenario.value.message
        assert made.value.source == f"gymnasium.make(...).{key}"
    with pytest.raises(TypeError, match=r"^gymnasium\.make\(\.\.\.\)\.scene: a Scene, .* not int"):
        TabletopGymEnv(3)
    with pytest.raises(InputError, match=r"^gymnasium\.make\(\.\.\.\)\.render_mode: \"rgb\": must be one of"):
        TabletopGymEnv("seed-triangle", render_mode="rgb")  # make would warn of it first


# --- Gymnasium's checker and time limit (physics) -----------------------------------------------


@pytest.mark.physics
def test_check_env_passes_on_the_made_environment():
    env = make(kb=NOTHING_ON_TRIANGLES)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*alternative render modes.*")
        check_env(env.unwrapped, skip_render_check=True)
    with warnings.catch_warnings():  # the wrapped one too; Gymnasium warns that it checks the unwrapped
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


@pytest.mark.physics
def test_truncation_comes_from_max_episode_steps():
    env = make()
    assert env.spec.max_episode_steps == MAX_EPISODE_STEPS and env.unwrapped.max_puts is None
    env = make(max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(index(text))[2:4] for text in ["put(b1,b3)", "put(b1,table)", "put(b1,b3)"]]
    assert flags == [(False, False), (False, False), (False, True)]
    env.reset(seed=0)  # a new episode counts from zero
    assert env.step(index("put(b1,b3)"))[2:4] == (False, False)
    # the goal on the last allowed step terminates; Gymnasium's TimeLimit flags that step truncated too
    env = make(max_episode_steps=2)
    env.reset(seed=0)
    env.step(index("put(b3,b1)"))
    assert env.step(index("put(b2,b3)"))[2:4] == (True, True)


# --- the page and its example --------------------------------------------------------------------


def test_the_pages_excerpts_are_copied_from_the_example():
    page = (ROOT / "docs" / "gymnasium.md").read_text(encoding="utf-8")
    example = (ROOT / "examples" / "gym_tabular.py").read_text(encoding="utf-8")
    excerpts = re.findall(r"<!-- examples/gym_tabular.py -->\n```python\n(.*?)```", page, flags=re.DOTALL)
    assert len(excerpts) >= 1 and any("def episode(" in e for e in excerpts)
    for excerpt in excerpts:
        assert excerpt in example, f"docs/gymnasium.md differs from examples/gym_tabular.py:\n{excerpt}"


@pytest.mark.physics
def test_the_pages_first_snippet_runs():
    page = (ROOT / "docs" / "gymnasium.md").read_text(encoding="utf-8")
    snippet = re.search(r"```python\n(.*?)```", page, flags=re.DOTALL).group(1)
    namespace: dict = {}
    exec(compile(snippet, "docs/gymnasium.md", "exec"), namespace)  # noqa: S102  (our own page)
    assert namespace["info"]["succeeded"] and namespace["reward"] == -1.0


@pytest.mark.physics
def test_the_example_trains_for_a_few_episodes():
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "gym_tabular.py"), "--episodes", "3",
                           f"--kb={NOTHING_ON_TRIANGLES}"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr
    assert re.fullmatch(r"episodes 3  first-10 mean -?\d+\.\d  last-10 mean -?\d+\.\d  "
                        r"greedy return -?\d+\.\d  wall \d+\.\d s\n", done.stdout), done.stdout


def test_the_pages_table_of_ids_lists_every_bundled_scenario():
    from tabletop.scenario import bundled_scenarios

    page = (ROOT / "docs" / "gymnasium.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `tabletop/(.+)-v0` \| (\d+) \| (\d+) \|$", page, flags=re.MULTILINE)
    expected = []
    for name in bundled_scenarios():
        scene = tabletop.load(name)
        expected.append((name, str(len(scene.blocks)), str(len(tuple(scene.actions())))))
    assert sorted(rows) == sorted(expected)
