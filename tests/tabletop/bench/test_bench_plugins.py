"""A researcher's own trainer, combiner and learner in a sweep: a condition's ``plugins`` table names
them as ``"module:attribute"``; the sweep and each spawned worker import them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from kb.errors import InputError
from tabletop.bench.suite import load_suite

PIECES = '''
from feedback import Combiner, FeedbackEvent
from feedback.combiners import ActionBiasing
from learner.qlearning import learn_policy

CALLS = []


class Echo:
    """Says -1 after every failed put."""

    def __init__(self, blocks):
        self.signals_given = 0

    def observe(self, transition):
        if transition.succeeded:
            return []
        self.signals_given += 1
        return [FeedbackEvent(delivered_step=transition.step, step=transition.step, state=transition.state,
                              action=transition.action, value=-1.0)]

    def end_episode(self):
        return []


class Mine(ActionBiasing):
    name = "mine"


def learn(*args, **kwargs):
    return learn_policy(*args, **kwargs)


NOT_A_COMBINER = 5
'''

SUITE = '''
name = "own"
scenarios = ["seed-triangle"]
seeds = 1

[defaults]
probe_trials = 1
learning = { episodes = 30, variations = 0, max_rounds = 2 }

[[condition]]
name = "baseline"

[[condition]]
name = "mine"
plugins = { combiner = "my_pieces:Mine", trainer = "my_pieces:Echo", learner = "my_pieces:learn" }
'''


def write(tmp_path: Path, suite: str = SUITE) -> Path:
    (tmp_path / "my_pieces.py").write_text(PIECES, encoding="utf-8")
    path = tmp_path / "own.toml"
    path.write_text(suite, encoding="utf-8")
    return path


@pytest.fixture
def importable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


@pytest.mark.physics
@pytest.mark.slow
def test_a_sweep_runs_plug_ins_in_its_workers_and_records_them(tmp_path: Path):
    suite, out = write(tmp_path), tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tabletop", "bench", "--suite", str(suite), "--out", str(out),
                           "--jobs", "2", "--rerun", "off"], capture_output=True, text=True, timeout=600,
                          check=False, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    records = {r["condition"]["name"]: r for r in map(json.loads, (out / "results.jsonl").read_text().splitlines())}
    assert {r["status"] for r in records.values()} == {"ok"}, [r["error"] for r in records.values()]
    mine, baseline = records["mine"], records["baseline"]
    assert (mine["combiner"], mine["trainer"], mine["learner"]) == ("mine", "custom", "custom")
    assert mine["feedback_signals"] > 0 and baseline["feedback_signals"] == 0
    assert mine["condition"]["plugins"] == {"combiner": "my_pieces:Mine", "learner": "my_pieces:learn",
                                            "trainer": "my_pieces:Echo"}
    assert "plugins" not in baseline["condition"]  # the run ids of conditions without them stay as they were
    assert mine["run_id"] != baseline["run_id"]


@pytest.mark.parametrize(("plugins", "where", "fragment"), [
    ('{ combiner = "no_such_module:X" }', "plugins", "cannot import no_such_module"),
    ('{ combiner = "my_pieces:Missing" }', "plugins", "my_pieces has no Missing"),
    ('{ combiner = "my_pieces" }', "plugins", 'expected "package.module:attribute"'),
    ('{ combiner = "my_pieces:NOT_A_COMBINER" }', "plugins", "Plugins.combiner must be a feedback.Combiner"),
    ('{ trainer = "my_pieces:NOT_A_COMBINER" }', "plugins", "Plugins.trainer must be a function"),
    ('{ critic = "my_pieces:Mine" }', "plugins.critic", "not a plug-in (known: trainer, combiner, learner)"),
    ('{ combiner = 5 }', "plugins.combiner", "must be a \"package.module:attribute\" text"),
    ('{ trainer = "my_pieces:Echo" }', "plugins.trainer", "heard only by a combiner that uses feedback"),
])
def test_a_bad_plug_in_is_refused_when_the_suite_loads(importable: Path, plugins: str, where: str, fragment: str):
    suite = write(importable, SUITE.replace(SUITE.split("plugins = ")[1].splitlines()[0], plugins))
    with pytest.raises(InputError) as caught:
        load_suite(str(suite))
    assert caught.value.where == f"condition[1].{where}" and fragment in caught.value.message


def test_a_plug_in_beside_the_choice_it_replaces_is_refused(importable: Path):
    suite = write(importable, SUITE.replace('name = "mine"', 'name = "mine"\ncombiner = "adaptive"'))
    with pytest.raises(InputError) as caught:
        load_suite(str(suite))
    assert (caught.value.where, caught.value.message) == (
        "condition[1].plugins.combiner", "not with combiner (a plug-in of your own is used as it is)")


def test_each_plug_in_records_apart_and_the_report_names_it(importable: Path):
    from tabletop.bench.report import describe_condition
    from tabletop.bench.runner import _resolve_runs

    suite = load_suite(str(write(importable)))
    settings, _ = _resolve_runs(suite.runs(), "off")
    baseline, mine = (settings[spec.run_id] for spec in suite.runs())
    assert baseline.recording_id() != mine.recording_id()
    assert mine.what_ran() == {"physics": "cached", "trainer": "custom", "combiner": "mine", "learner": "custom"}
    record = {"condition": suite.conditions[1].as_dict(), "combiner": "mine", "trainer": "custom", "status": "ok"}
    assert "plugins combiner=my_pieces:Mine, learner=my_pieces:learn, trainer=my_pieces:Echo" in \
        describe_condition([record])
    learner_only = load_suite(str(write(importable, SUITE.replace(
        'plugins = { combiner = "my_pieces:Mine", trainer = "my_pieces:Echo", learner = "my_pieces:learn" }',
        'plugins = { learner = "my_pieces:learn" }'))))
    settings, _ = _resolve_runs(learner_only.runs(), "off")
    assert len({s.recording_id() for s in settings.values()}) == 2  # the learner alone tells them apart


def test_a_plug_in_module_that_raises_or_does_not_parse_is_one_error(importable: Path):
    (importable / "broken_pieces.py").write_text("raise RuntimeError('no GPU here')\n", encoding="utf-8")
    (importable / "garbled_pieces.py").write_text("def f(:\n", encoding="utf-8")
    for module, fragment in (("broken_pieces", "RuntimeError: no GPU here"), ("garbled_pieces", "SyntaxError")):
        suite = write(importable, SUITE.replace(SUITE.split("plugins = ")[1].splitlines()[0],
                                                f'{{ combiner = "{module}:X" }}'))
        with pytest.raises(InputError) as caught:  # a traceback, exit 1, before
            load_suite(str(suite))
        assert caught.value.where == "condition[1].plugins" and fragment in caught.value.message
