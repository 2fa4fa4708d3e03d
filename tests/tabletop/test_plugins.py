"""A researcher's own trainer, combiner, learner and rules in a scored run (``tabletop.plugins``)."""

from __future__ import annotations

from typing import ClassVar

import pytest

import tabletop
from feedback import Combiner, FeedbackEvent
from kb.errors import InputError
from learner.qlearning import learn_policy

FAST = {"episodes": 30, "variations": 0}
TRIANGLE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."


class Echo:
    """A trainer that says -1 after every failed put and nothing else."""

    made: ClassVar[list[tuple]] = []

    def __init__(self, blocks) -> None:
        Echo.made.append(blocks)
        self.signals_given = 0

    def observe(self, transition):
        if transition.succeeded:
            return []
        self.signals_given += 1
        return [FeedbackEvent(delivered_step=transition.step, step=transition.step, state=transition.state,
                              action=transition.action, value=-1.0)]

    def end_episode(self):
        return []


class Shaping(Combiner):
    name = "my-shaping"
    targets = 0

    def target_reward(self, env_reward: float, h: float) -> float:
        Shaping.targets += 1
        return env_reward + 50.0 * h


class Unnamed(Combiner):
    pass


@pytest.mark.physics
def test_a_trainer_and_a_combiner_of_ones_own_are_heard_and_scored():
    Echo.made.clear()
    Shaping.targets = 0
    summary = tabletop.run("seed-triangle", seed=0, learning_params=FAST, trainer=Echo, combiner=Shaping()).summary
    assert summary["trainer"] == "custom" and summary["combiner"] == "my-shaping"
    assert Echo.made and all(isinstance(blocks, tuple) for blocks in Echo.made)
    assert summary["feedback_signals"] > 0 and Shaping.targets > 0  # heard, and its rewards used
    assert summary["rule_f1"] == 1.0  # scored against the probe as a named run is


@pytest.mark.physics
def test_a_learner_of_ones_own_and_known_rules_given_as_kb():
    calls = []

    def learn(*args, **kwargs):
        calls.append(1)
        return learn_policy(*args, **kwargs)

    summary = tabletop.run("seed-triangle", seed=0, learning_params=FAST, learner=learn, kb=TRIANGLE).summary
    assert calls and summary["learner"] == "custom"
    assert summary["known_rules"] == [TRIANGLE]
    assert TRIANGLE not in summary["learned_rules"]  # known already, so never learned
    assert summary["combiner"] == "env-only" and summary["trainer"] is None


def test_a_combiner_class_without_a_name_is_named_by_its_class():
    from tabletop.plugins import combiner_name

    assert combiner_name(Unnamed()) == "Unnamed" and combiner_name(Shaping()) == "my-shaping"
    from feedback.combiners import PolicyShaping

    class MyPolicyShaping(PolicyShaping):  # a variant of a bundled combiner is not taken for it
        pass

    assert combiner_name(MyPolicyShaping()) == "MyPolicyShaping" and combiner_name(PolicyShaping()) == "policy-shaping"


class Silent:
    """A trainer missing signals_given."""

    def __init__(self, blocks) -> None:
        pass

    def observe(self, transition):
        return []

    def end_episode(self):
        return []


class Garbled(Echo):
    def observe(self, transition):
        return ["x"]


class Shouting(Echo):
    """A trainer whose events are out of range: a list, but of events H cannot learn from."""

    def observe(self, transition):
        return [FeedbackEvent(delivered_step=transition.step, step=transition.step, state=transition.state,
                              action=transition.action, value=5.0)]


class Miscounting(Echo):
    def end_episode(self):
        self.signals_given = -1
        return []


class Locked(Combiner):
    name = "locked"

    def __init__(self) -> None:
        import threading

        self.lock = threading.Lock()


def _goals_garbled(*args, **kwargs):
    policy = learn_policy(*args, **kwargs)
    policy.episode_goals = ["yes"] * policy.episodes
    return policy


class OneProbability(Combiner):
    name = "one-probability"

    def action_probabilities(self, q, h, delta, epsilon, explore=None):
        import numpy as np

        return np.array([1.0])


@pytest.mark.physics
@pytest.mark.parametrize(("options", "error", "match"), [
    ({"trainer": Silent, "combiner": "adaptive"}, TypeError, r"^trainer Silent: has no signals_given"),
    ({"trainer": Garbled, "combiner": "adaptive"}, TypeError,
     r"^trainer Garbled\.observe returned a list holding 'x': expected"),
    ({"trainer": Shouting, "combiner": "adaptive"}, TypeError,
     r"^trainer Shouting\.observe returned a list holding FeedbackEvent\(.*value=5\.0\): expected .* in \[-1, 1\]"),
    ({"combiner": OneProbability(), "trainer": Echo}, ValueError,
     r"^combiner OneProbability\.action_probabilities: 1 probabilities for \d+ actions"),
    ({"learner": lambda *a, **k: None}, TypeError, r"^learner <lambda> returned NoneType: expected an object with q"),
    ({"trainer": Miscounting, "combiner": "adaptive"}, TypeError,
     r"^trainer Miscounting: signals_given must be a count \(a whole number >= 0\), got -1"),
    ({"learner": _goals_garbled}, TypeError,
     r"^learner _goals_garbled returned episode_goals \['yes', .*: expected a list of \d+ booleans"),
])
def test_a_misbehaving_piece_is_named_where_it_misbehaves(options, error, match):
    with pytest.raises(error, match=match):
        tabletop.run("seed-triangle", seed=0, learning_params=FAST, **options)


def test_plugins_are_checked_when_made():
    from tabletop.plugins import Plugins

    for kwargs, match in (({"learner": 5}, r"^Plugins\.learner must be a function, not int"),
                          ({"trainer": "noisy"}, r"^Plugins\.trainer must be a function, not str"),
                          ({"combiner": "adaptive"}, r"^Plugins\.combiner must be a feedback\.Combiner, not str")):
        with pytest.raises(TypeError, match=match):
            Plugins(**kwargs)


@pytest.mark.physics
def test_a_learner_that_never_calls_on_episode_has_its_returned_rewards_counted():
    def quiet(*args, on_episode, **kwargs):
        return learn_policy(*args, on_episode=lambda episode, reward: None, **kwargs)

    def noisy(*args, on_episode, **kwargs):
        on_episode(0, float("nan"))

    summary = tabletop.run("seed-triangle", seed=0, learning_params=FAST, learner=quiet).summary
    assert summary["episodes"] > 0 and len(summary["learning_curve"]) > 0
    with pytest.raises(ValueError, match=r"^on_episode: an episode's reward must be a finite number, got nan"):
        tabletop.run("seed-triangle", seed=0, learning_params=FAST, learner=noisy)


def _no_keywords(initial, goal, legal, source, config, rng):
    return learn_policy(initial, goal, legal, source, config, rng, n_blocks=3)


def _wants_progress(*args, on_progress, **kwargs):
    return learn_policy(*args, on_progress=on_progress, **kwargs)


class _NoBlocks(Echo):
    def __init__(self) -> None:
        self.signals_given = 0


@pytest.mark.parametrize(("options", "error", "match"), [
    ({"trainer": _NoBlocks, "combiner": Shaping()}, TypeError,
     (r"^trainer=_NoBlocks cannot take the loop's call trainer\(blocks\), made once per scene variation \(blocks: "
      r"a tuple of kb\.types\.Block; a class whose constructor takes them will do\): too many positional arguments$")),
    ({"learner": _no_keywords}, TypeError,
     (r"^learner _no_keywords cannot take the loop's call learn\(initial, goal, legal, source, config, rng, \*, "
     r"n_blocks, combiner, human, on_episode\): got an unexpected keyword argument 'n_blocks'$")),
    ({"learner": _wants_progress}, TypeError,
     (r"^learner _wants_progress cannot take .*: missing a required argument: 'on_progress' \(on_progress is "
     r"passed to learner\.qlearning\.learn_policy only\)$")),
    ({"trainer": 3}, TypeError, "trainer must be a preset name or a function"),
    ({"combiner": object()}, TypeError, "combiner must be a combiner name or a feedback.Combiner"),
    ({"learner": 1.5}, TypeError, "learner must be relational, tabular or a learning function"),
    ({"trainer": Echo}, InputError, "heard only by a combiner that uses feedback, and env-only does not"),
    ({"combiner": Shaping(), "combiner_params": {"beta": 2}}, InputError, "not with a combiner object"),
    ({"trainer": Echo, "combiner": Shaping(), "trainer_params": {"consistency": 0.5}}, InputError,
     r"^tabletop\.run\.trainer_params: not with a trainer of your own \(it is used as it is\)$"),
    ({"combiner": Locked()}, TypeError, r"^combiner Locked: each run takes a copy .*cannot pickle '_thread\.lock' object"),
    ({"kb": "-occurs(put(X,Y),I) :- nonsense(X)."}, InputError, "kb="),
])
def test_bad_pieces_are_refused_before_anything_runs(options, error, match):
    with pytest.raises(error, match=match):
        tabletop.run("seed-triangle", **options)


@pytest.mark.physics
def test_the_loop_pages_plug_in_example_runs():
    import re
    from pathlib import Path

    page = (Path(__file__).parents[2] / "docs" / "loop.md").read_text(encoding="utf-8")
    snippet = re.search(r"## Plugging in your own pieces.*?```python\n(.*?)```", page, flags=re.DOTALL).group(1)
    namespace: dict = {}
    exec(compile(snippet, "docs/loop.md", "exec"), namespace)  # noqa: S102  (our own page)
    summary = namespace["result"].summary
    assert (summary["trainer"], summary["combiner"]) == ("custom", "my-shaping") and summary["feedback_signals"] > 0


def test_run_options_take_names_and_say_where_objects_go():
    from tabletop.closed_loop import RunOptions, run_scene

    scene = tabletop.load("seed-triangle")
    with pytest.raises(InputError, match="--combiner: a combiner name, not Shaping .*plugins="):
        run_scene(scene, RunOptions(combiner=Shaping(), rerun="off"))
    with pytest.raises(InputError, match="--trainer: a trainer name, not type"):
        run_scene(scene, RunOptions(trainer=Echo, rerun="off"))


@pytest.mark.physics
def test_the_learning_curve_is_the_scenarios_own_scene_whatever_episodes_a_learner_runs():
    """learning_curve, learning_curve_episodes and episodes_to_goal read the first scene's own episodes,
    not config.episodes of the episodes of every scene."""
    from dataclasses import replace

    scenes = []

    def short(initial, goal, legal, source, config, rng, *, n_blocks, combiner, human, on_episode):
        policy = learn_policy(initial, goal, legal, source, replace(config, episodes=12), rng, n_blocks=n_blocks,
                              combiner=combiner, human=human)
        for i in range(policy.episodes):
            on_episode(i, float(len(scenes)))  # the reward says which scene it is
        scenes.append(1)
        return policy

    summary = tabletop.run("seed-triangle", seed=0, learning_params={"episodes": 30, "variations": 2},
                           learner=short).summary
    assert len(scenes) >= 3 and summary["episodes"] == 12 * len(scenes)
    assert summary["learning_curve_episodes"] == 12 and summary["learning_curve"] == [0.0] * 12


def test_a_type_error_inside_a_trainer_of_ones_own_is_its_own():
    """Only the call trainer(blocks) is checked (its signature): what a right trainer raises is left as it is."""
    from tabletop.plugins import Plugins

    class Broken(Echo):
        def __init__(self, blocks) -> None:
            raise TypeError("my own mistake")

    make_feedback = Plugins(trainer=Broken).make_feedback()
    with pytest.raises(TypeError, match=r"^my own mistake$"):
        make_feedback(tabletop.load("seed-triangle").blocks)


def test_a_scenarios_trainer_table_does_not_apply_to_a_trainer_of_ones_own():
    """As the [combiner] table does not apply to a combiner object: a trainer of one's own is used as it is."""
    from dataclasses import replace

    from tabletop.closed_loop import RunOptions
    from tabletop.plugins import OWN_TRAINER
    from tabletop.settings import resolve

    scene = tabletop.load("seed-triangle")
    scene = replace(scene, params={**scene.params, "trainer": {"preset": "noisy", "consistency": 0.5}})
    settings = resolve(scene, RunOptions(rerun="off"), combiner=Shaping(), trainer=Echo)
    assert settings.trainer is None and settings.trainer_params is None and settings.unheard is None
    assert settings.origins["trainer"] == OWN_TRAINER
    assert resolve(scene, RunOptions(rerun="off"), combiner=Shaping()).trainer == "noisy"  # a preset's run reads it
    with pytest.raises(InputError, match=r"^--trainer: not with a trainer of your own"):
        resolve(scene, RunOptions(trainer="noisy", rerun="off"), trainer=Echo)
    from tabletop.closed_loop import run_scene
    from tabletop.plugins import Plugins

    with pytest.raises(TypeError, match=r"^a trainer of your own goes in resolve\(scene, options, trainer=\.\.\.\)"):
        run_scene(scene, resolve(scene, RunOptions(rerun="off"), combiner=Shaping()), plugins=Plugins(trainer=Echo))


def test_the_loop_page_names_the_transition_sources_calls_as_the_code_has_them():
    """docs/loop.md tells a learning function how to use its source: start_episode, step -> Observed, end_episode."""
    import inspect
    import re
    from pathlib import Path

    from learner.memory import Observed
    from learner.transitions import TransitionSource

    page = " ".join((Path(__file__).parents[2] / "docs" / "loop.md").read_text(encoding="utf-8").split())
    for name, params in (("start_episode", ["initial"]), ("step", ["state", "action"]), ("end_episode", [])):
        assert f"`source.{name}({', '.join(params)})`" in page
        assert list(inspect.signature(getattr(TransitionSource, name)).parameters)[1:] == params
    fields = re.search(r"returns a `learner\.memory\.Observed` \(([^)]*)\)", page).group(1)
    assert set(re.findall(r"`(\w+)`", fields)) == set(Observed.__dataclass_fields__)
    assert "any `FeedbackEvent` it returns vetoes the put, whatever its value, a +1 too" in page


def test_a_closed_loop_given_rule_text_says_to_parse_it_and_a_spent_budget_says_who_catches_it():
    from learner.loop import ClosedLoop
    from learner.transitions import BudgetSpent

    scene = tabletop.load("seed-triangle")
    with pytest.raises(TypeError, match=r"^known_rules: expected kb\.types\.Rule objects; parse rule text with "
                                        r"kb\.rules\.parse_rules"):  # was an AttributeError about .text
        ClosedLoop(scene, make_env=lambda blocks: None,
                   known_rules=["-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."])
    assert "a learner catches learner.transitions.BudgetSpent and returns what it has learned" in str(BudgetSpent())


class Counting:
    """A wrapper of the bundled trainer that counts what it passes on, changing nothing."""

    def __init__(self, inner) -> None:
        self.inner, self.seen = inner, 0

    @property
    def signals_given(self) -> int:
        return self.inner.signals_given

    def observe(self, transition):
        self.seen += 1
        return self.inner.observe(transition)

    def end_episode(self):
        return self.inner.end_episode()

    def advise(self, step, state, action):
        return self.inner.advise(step, state, action)


@pytest.mark.physics
def test_the_bundled_trainer_wrapped_as_it_is_reproduces_the_bundled_run():
    from tabletop.plugins import bundled_trainer

    scene = tabletop.load("seed-triangle")
    make = bundled_trainer(scene, "non-expert", seed=3)
    made: list[Counting] = []

    def wrapped(blocks):
        made.append(Counting(make(blocks)))
        return made[-1]

    own = tabletop.run(scene, seed=3, learning_params=FAST, combiner="adaptive", trainer=wrapped).summary
    bundled = tabletop.run(scene, seed=3, learning_params=FAST, combiner="adaptive").summary
    assert own["trainer"] == "custom" and bundled["trainer"] == "non-expert"
    same = ("physics_trials", "physics_failures", "feedback_signals", "advice_vetoes", "learned_rules", "learning_curve",
            "utility_table")
    assert {k: own.get(k) for k in same} == {k: bundled.get(k) for k in same}
    assert bundled["feedback_signals"] > 0 and sum(t.seen for t in made) > 0
    with pytest.raises(InputError, match="consistency"):
        bundled_trainer(scene, "non-expert", consistency=2)  # checked as --trainer-param's
