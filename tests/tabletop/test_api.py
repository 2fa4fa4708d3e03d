"""CONTRACT section 7's Python surface: ``tabletop.run`` and ``tabletop.load``; the old import paths."""

from __future__ import annotations

import importlib
import json
import warnings

import pytest

import tabletop
from kb.errors import InputError
from tabletop.scenario import Scene

FAST = {"episodes": 30, "variations": 0}


def test_load_gives_the_scene_of_a_name_or_a_file():
    scene = tabletop.load("seed-triangle")
    assert isinstance(scene, Scene) and scene.name == "seed-triangle"
    assert tabletop.load(scene.source).blocks == scene.blocks
    with pytest.raises(InputError):
        tabletop.load("no-such-scenario")


@pytest.mark.physics
def test_run_returns_the_summary_json_content_and_writes_only_with_out(tmp_path):
    result = tabletop.run("seed-triangle", seed=0, learning_params=FAST)
    assert result.summary["scenario"] == "seed-triangle" and result.summary["rule_f1"] == 1.0
    assert [r.text for r in result.learned_rules] == result.summary["learned_rules"]
    # CONTRACT 4: every learned rule, a causal law as an executability rule, says its utility, support, scenes
    assert any(r.text.startswith("holds(") for r in result.learned_rules)
    for rule in result.learned_rules:
        said = " ".join(rule.comments)
        assert all(word in said for word in ("utility", "support", "scenes")), rule
    written = tabletop.run("seed-triangle", seed=0, learning_params=FAST, out=tmp_path / "o", rerun="off")
    on_disk = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert on_disk["learned_rules"] == written.summary["learned_rules"] == result.summary["learned_rules"]
    assert not (tmp_path / "o" / "run.rrd").exists()


@pytest.mark.physics
def test_a_trainer_the_combiner_ignores_is_warned_of_as_the_command_line_does():
    with pytest.warns(UserWarning, match=r"^tabletop\.run\.trainer noisy takes no part: the combiner ignores feedback"):
        result = tabletop.run("seed-triangle", seed=0, learning_params=FAST, trainer="noisy")
    assert result.summary["trainer"] is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # heard: no warning
        heard = tabletop.run("seed-triangle", seed=0, learning_params=FAST, trainer="noisy", combiner="policy-shaping")
    assert heard.summary["trainer"] == "noisy"


def test_run_refuses_unknown_options_and_bad_values_before_running():
    with pytest.raises(TypeError, match="tabletop.run takes: .*seed"):
        tabletop.run("seed-triangle", sede=1)
    with pytest.raises(InputError, match=r"^tabletop\.run\.physics: sometimes: must be cached or every-step"):
        tabletop.run("seed-triangle", physics="sometimes")  # named by its keyword, not by a flag


@pytest.mark.parametrize(("kwargs", "line"), [
    # these were unpacking errors from inside the settings (cannot unpack non-iterable int object)
    ({"learning_params": [1]}, "tabletop.run.learning_params: [1]: must be a table of NAME = VALUE (a dict), not list"),
    ({"trainer_params": "x"}, 'tabletop.run.trainer_params: "x": must be a table of NAME = VALUE (a dict), not str'),
    ({"combiner_params": 5}, "tabletop.run.combiner_params: 5: must be a table of NAME = VALUE (a dict), not int"),
    ({"combiner_params": {1: 2, "a": 3}},
     "tabletop.run.combiner_params: 1: a parameter's name must be a str (a dict of NAME = VALUE)"),
])
def test_parameter_tables_that_are_no_tables_are_input_errors_naming_the_keyword(kwargs, line):
    with pytest.raises(InputError) as raised:
        tabletop.run("seed-triangle", **kwargs)
    assert raised.value.line() == line


def test_a_kb_path_that_names_no_file_is_the_command_lines_error_before_running():
    """``kb="\\x00"`` was a raw ValueError (embedded null byte) from ``os.stat``."""
    with pytest.raises(InputError) as raised:
        tabletop.run("seed-triangle", kb="\x00")
    assert raised.value.line() == '"\\u0000": no such file'
    with pytest.raises(InputError, match=r"^missing\.lp: no such file$"):
        tabletop.run("seed-triangle", kb="missing.lp")


@pytest.mark.parametrize("case", ["empty", "a file", "proc", "long name"])
def test_run_judges_out_as_the_command_line_judges_out_before_running(case, tmp_path, monkeypatch):
    """``out=""`` wrote summary.json into the current folder; a file, /proc/x and a 300-character name
    were a FileExistsError, FileNotFoundError and OSError from inside the run."""
    from tabletop.cli.commands import _out

    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    out = {"empty": "", "a file": "afile", "proc": "/proc/x", "long name": "n" * 300}[case]
    with pytest.raises(InputError) as cli:
        _out(out)
    with pytest.raises(InputError) as api:
        tabletop.run("seed-triangle", out=out, learning_params=FAST)
    assert api.value.source == "tabletop.run.out" and cli.value.source == "--out"
    assert api.value.where == cli.value.where
    if case == "empty":
        assert api.value.line() == "tabletop.run.out: '': is empty: name a folder (out='.' for the current one)"
    else:
        assert api.value.message == cli.value.message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]  # nothing written
    with pytest.raises(TypeError, match=r"^tabletop\.run\.out: a folder's path"):
        tabletop.run("seed-triangle", out=3)


@pytest.mark.parametrize(("old", "new", "names"), [
    ("tabletop.executors", "tabletop.bench.executors", ("LocalExecutor", "RunTask", "RunTimeout", "_time_limit")),
    ("tabletop.suite", "tabletop.bench.suite", ("load_suite", "DEFAULT_SEEDS", "MAX_RUN_TIMEOUT_S", "run_timeout")),
    ("tabletop.results", "tabletop.bench.results", ("write_parquet", "JSON_COLUMNS", "SUMMARY_FIELDS")),
    ("tabletop.report", "tabletop.bench.report", ("summary_markdown", "METRICS")),
    ("tabletop.plan_command", "tabletop.cli.plan", ("plan_payload", "run")),
    ("tabletop.exits", "tabletop.cli.exits", ("fail", "interrupted")),
    ("tabletop.trace", "tabletop.execute", ("execute_to_dir", "execute")),
    ("tabletop.run", "tabletop.closed_loop", ("run_scene", "run_to_dir", "RunOptions", "check_run")),
    ("learner.executor", "learner.transitions", ("PhysicsBudget", "FeedbackHooks")),
    ("tabletop.sim.executor", "tabletop.sim.physics_loop", ("replay", "SettleConfig")),
])
def test_the_old_module_paths_still_import_and_say_where_things_moved(old, new, names):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.reload(importlib.import_module(old))
    for name in names:
        assert getattr(module, name) is getattr(importlib.import_module(new), name), name
    assert any(issubclass(w.category, DeprecationWarning) and new in str(w.message) for w in caught)


def test_the_names_that_were_renamed_or_folded_keep_their_old_spelling():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from learner.executor import Executor
        from tabletop.executors import run_options, what_ran
        from tabletop.sim.executor import Executor as SimExecutor
        from tabletop.trace import check_action
    from learner.transitions import TransitionSource
    from tabletop.bench.suite import load_suite
    from tabletop.sim.physics_loop import PhysicsLoop

    assert Executor is TransitionSource and SimExecutor is PhysicsLoop and callable(check_action)
    (spec,) = load_suite("quick").with_seed_count(1).runs()[:1]
    assert run_options(spec, "off") == spec.options("off")
    assert what_ran(spec) == {"physics": "cached", "trainer": None}


def test_the_old_package_names_load_lazily():
    from tabletop.bench import BenchOptions, run_bench
    from tabletop.bench.runner import BenchOptions as Options
    from tabletop.cli import app
    from tabletop.cli.commands import app as typer_app

    assert BenchOptions is Options and callable(run_bench) and app is typer_app


def test_tabletop_run_stays_callable_when_the_old_module_is_imported():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import tabletop.run
    assert callable(tabletop.run)
    with pytest.raises(TypeError, match="tabletop.run takes"):
        tabletop.run("seed-triangle", nope=1)
