"""Issue 17's reproducers for input files and numbers: each is refused with exit code 2, exactly one
``error:`` line naming the file (or flag) and the field, no traceback, and nothing written.

Commands run as a subprocess (``python -m tabletop ...``), as a user types them; file-level cases call
the Python API. No physics runs: every case is refused before a run starts (docs/limits.md, "Input
files and numbers").
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from kb.errors import InputError
from tabletop.bench.suite import MAX_CONDITION_NAME, MAX_SEEDS, load_suite
from tabletop.scenario import MAX_SCENARIO_NAME, load_scene
from tabletop.tomlfiles import MAX_TOML_BYTES, MAX_TOML_DEPTH, read_toml

SEED = (Path(__file__).parents[2] / "tabletop" / "scenarios" / "seed-triangle.toml").read_text()


def scenario(tmp_path: Path, extra: str = "", *, name: str = "scene.toml", text: str = SEED) -> Path:
    path = tmp_path / name
    path.write_text(text + "\n" + extra)
    return path


def suite(tmp_path: Path, body: str, name: str = "suite.toml") -> Path:
    path = tmp_path / name
    path.write_text('name = "s"\n' + body)
    return path


def refused(args: list[str], out: Path | None = None, cwd: Path | None = None) -> str:
    """Run ``python -m tabletop ARGS``; assert exit 2, one ``error:`` line, no traceback, nothing at
    ``out``; return the line."""
    proc = subprocess.run([sys.executable, "-m", "tabletop", *args], capture_output=True, text=True, timeout=60,
                          check=False, cwd=cwd, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    if out is not None:
        assert not out.exists(), sorted(p.name for p in out.iterdir())
    return lines[0]


def api_refused(call, *args) -> InputError:
    with pytest.raises(InputError) as caught:
        call(*args)
    assert len(caught.value.line().splitlines()) == 1
    return caught.value


# --- issue 17, item 2: deeply nested TOML ----------------------------------------------------------

def test_an_inline_table_2000_deep_in_a_scenario_is_refused(tmp_path):
    path = scenario(tmp_path, "[learning]\n", text='name = "deep"\nx = ' + "{a=" * 2000 + "1" + "}" * 2000 + "\n")
    line = refused(["plan", str(path), "--json"])
    assert line.startswith(f"error: {path}: toml: nested too deeply")


def test_an_array_5000_deep_in_known_rules_is_refused(tmp_path):
    path = scenario(tmp_path, text=SEED.replace("known = []", "known = " + "[" * 5000 + "]" * 5000))
    line = refused(["plan", str(path), "--json"])
    assert line.startswith(f"error: {path}: toml: nested too deeply")


def test_an_array_5000_deep_in_a_suite_is_refused(tmp_path):
    path = suite(tmp_path, "scenarios = " + "[" * 5000 + "]" * 5000 + "\n")
    out = tmp_path / "out"
    line = refused(["bench", "--suite", str(path), "--out", str(out)], out)
    assert line.startswith(f"error: {path}: toml: nested too deeply")


def test_nesting_the_toml_reader_takes_but_no_file_needs_is_refused(tmp_path):
    path = tmp_path / "headers.toml"
    path.write_text("[" + ".".join(["a"] * (MAX_TOML_DEPTH + 1)) + "]\nx = 1\n")  # 33 tables: tomllib parses it
    error = api_refused(read_toml, path)
    assert (error.source, error.where) == (str(path), "a") and "deeper than 32" in error.message
    path.write_text("[" + ".".join(["a"] * MAX_TOML_DEPTH) + "]\n")
    assert read_toml(path)  # 32 levels are allowed


# --- issue 17, item 3: inputs with no end ----------------------------------------------------------

def test_plan_of_dev_zero_is_refused_unread():
    line = refused(["plan", "/dev/zero", "--json"])
    assert line == "error: /dev/zero: is a character device, not a regular file"


def test_a_named_pipe_and_a_folder_are_refused_unread(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)  # nobody writes to it: reading it would wait for ever
    assert refused(["plan", str(fifo)]) == f"error: {fifo}: is a named pipe, not a regular file"
    assert api_refused(read_toml, tmp_path).message == "is a folder, not a regular file"


def test_a_suite_listing_dev_zero_is_refused(tmp_path):
    path = suite(tmp_path, 'scenarios = ["/dev/zero"]\n')
    out = tmp_path / "out"
    line = refused(["bench", "--suite", str(path), "--out", str(out)], out)
    assert line == f'error: {path}: scenarios[0]: "/dev/zero" is a character device, not a regular file'


def test_files_over_the_size_limit_or_not_utf8_are_refused(tmp_path):
    big = scenario(tmp_path, "# " + "x" * MAX_TOML_BYTES + "\n", name="big.toml")
    assert "more than the limit of 1 MiB" in api_refused(load_scene, big).message
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(SEED.encode() + b'\n[learning]\n# r\xf6\xdft\n')
    error = api_refused(load_scene, bad)
    assert error.where == f"line {SEED.count(chr(10)) + 3}" and error.message.startswith("not UTF-8 text (byte 0xf6")
    huge = tmp_path / "digits.toml"
    huge.write_text("name = " + "9" * 5000 + "\n")
    assert "an integer of more than" in api_refused(load_scene, huge).message


# --- issue 17, item 4: a billion seeds ------------------------------------------------------------

def test_a_suite_of_a_billion_seeds_is_refused_before_range(tmp_path):
    path = suite(tmp_path, 'scenarios = ["seed-triangle"]\nseeds = 1000000000\n')
    out = tmp_path / "out"
    line = refused(["bench", "--suite", str(path), "--out", str(out)], out)
    assert line == f"error: {path}: seeds: 1000000000: a count of seeds must be in [1, {MAX_SEEDS}]"


def test_bench_seeds_a_billion_is_refused(tmp_path):
    out = tmp_path / "out"
    line = refused(["bench", "--suite", "quick", "--seeds", "1000000000", "--out", str(out)], out)
    assert line == f"error: --seeds: 1000000000: must be a whole number in [1, {MAX_SEEDS}]"


# --- issue 17, item 8: no upper bounds on work -----------------------------------------------------

def test_learning_episodes_ten_to_the_thirty_is_refused(tmp_path):
    path = scenario(tmp_path, "[learning]\nepisodes = 1000000000000000000000000000000\n")
    out = tmp_path / "out"
    line = refused(["run", str(path), "--out", str(out), "--rerun", "off"], out)
    assert line == f"error: {path}: learning: episodes: 1000000000000000000000000000000 is outside [1, 1000000]"


def test_suite_probe_trials_ten_to_the_twelve_is_refused_before_anything_is_written(tmp_path):
    path = suite(tmp_path, 'scenarios = ["seed-triangle"]\nseeds = 1\n[defaults]\nprobe_trials = 1000000000000\n')
    out = tmp_path / "out"
    line = refused(["bench", "--suite", str(path), "--out", str(out)], out)  # no bench.json, no .bench.lock
    assert line == f"error: {path}: defaults.probe_trials: 1000000000000: must be a whole number in [1, 1000]"


def test_trainer_delay_ten_to_the_twenty_is_refused(tmp_path):
    path = scenario(tmp_path, "[trainer]\ndelay = 100000000000000000000\n")
    out = tmp_path / "out"
    line = refused(["run", str(path), "--out", str(out), "--rerun", "off"], out)
    assert line == f"error: {path}: trainer.delay: must be >= 0 and <= 1000, got 100000000000000000000"


# --- issue 17, item 9: over-long names ------------------------------------------------------------

def test_a_300_character_condition_name_is_refused_at_load(tmp_path):
    path = suite(tmp_path, f'scenarios = ["seed-triangle"]\nseeds = 1\n[[condition]]\nname = "{"c" * 300}"\n')
    out = tmp_path / "out"
    line = refused(["bench", "--suite", str(path), "--out", str(out)], out)
    assert line.startswith(f"error: {path}: condition[0].name: 300 characters, more than {MAX_CONDITION_NAME}")


def test_an_over_long_scenario_name_is_refused_and_the_longest_run_id_is_a_folder_name(tmp_path):
    long_name = "n" * (MAX_SCENARIO_NAME + 1)
    path = scenario(tmp_path, text=SEED.replace('name = "seed-triangle"', f'name = "{long_name}"'))
    assert api_refused(load_scene, path).where == "name"
    path = scenario(tmp_path, text=SEED.replace('name = "seed-triangle"', f'name = "{long_name[1:]}"'))
    grid = suite(tmp_path, f'scenarios = ["{path}"]\nseeds = [4294967295]\n[[condition]]\n'
                           f'name = "{"c" * MAX_CONDITION_NAME}"\n')
    (spec,) = load_suite(str(grid)).runs()
    assert len(spec.run_id.encode()) <= 255 - 32


# --- issue 17, item 12: blame, malformed lists, TOML spelling -------------------------------------

def test_knowledge_99_in_a_scenario_is_blamed_on_its_file(tmp_path):
    path = scenario(tmp_path, "[trainer]\nknowledge = [99]\n")
    out = tmp_path / "out"
    line = refused(["run", str(path), "--out", str(out), "--rerun", "off"], out)
    assert line.startswith(f"error: {path}: trainer.knowledge: rule index 99 out of range")


def test_an_unbalanced_knowledge_list_is_malformed(tmp_path):
    out = tmp_path / "out"
    line = refused(["run", "seed-triangle", "--trainer-param", "knowledge=[0,1", "--out", str(out),
                    "--rerun", "off"], out)
    assert line.startswith('error: --trainer-param: knowledge: malformed list of rule indices "[0,1"')


def test_values_are_shown_as_toml_spells_them(tmp_path):
    path = scenario(tmp_path, "[learning]\nepisodes = true\n")
    out = tmp_path / "out"
    line = refused(["run", str(path), "--out", str(out), "--rerun", "off"], out)
    assert line == f"error: {path}: learning: episodes: true is not a valid int"
    path = scenario(tmp_path, "[trainer]\nknowledge = true\n")
    line = refused(["run", str(path), "--out", str(out), "--rerun", "off"], out)
    assert line.endswith("got true") and "True" not in line


# --- the other numbers of a run and a sweep -------------------------------------------------------

def test_a_seed_beyond_32_bits_and_too_many_jobs_are_refused(tmp_path):
    out = tmp_path / "out"
    assert "--seed" in refused(["run", "seed-triangle", "--seed", str(2**32), "--out", str(out)], out)
    assert refused(["bench", "--suite", "quick", "--jobs", "100000", "--out", str(out)], out) == \
        "error: --jobs: 100000: must be a whole number in [1, 1024]"


def test_a_grid_too_large_is_refused_before_its_product_is_made(tmp_path):
    axes = "".join(f"k{i} = [{', '.join(str(v) for v in range(10))}]\n" for i in range(10))
    path = suite(tmp_path, f'scenarios = ["seed-triangle"]\nseeds = 1\n[grid.trainer_params]\n{axes}')
    error = api_refused(load_suite, str(path))
    assert error.where == "grid" and "more than 1000 conditions" in error.message


# --- issue 17, item 5: 10,000 entries in a scenario's known rules ----------------------------------
def test_ten_thousand_known_rule_entries_are_refused_before_they_are_parsed(tmp_path):
    from kb.limits import MAX_RULES

    rule = '"-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."'
    path = scenario(tmp_path, "[rules]\nknown = [" + ", ".join([rule] * 10_000) + "]\n",
                    text=SEED.split("[rules]")[0])
    line = refused(["plan", str(path)])
    assert "rules.known" in line and str(MAX_RULES) in line


# --- an audit of hostile input, 2026-12-25 ---------------------------------------------------------
def test_a_trainer_value_too_large_for_a_float_and_a_preset_that_is_a_list_are_refused(tmp_path):
    huge = scenario(tmp_path, "[trainer]\nconsistency = " + "9" * 400 + "\n")  # OverflowError, once a traceback
    out = tmp_path / "out"
    assert refused(["execute", str(huge), "--actions", "put(b1,b2)", "--out", str(out), "--rerun", "off"], out) == \
        f"error: {huge}: trainer.consistency: expected a finite number, got an integer too large for a float"
    listed = scenario(tmp_path, "[trainer]\npreset = []\n", name="listed.toml")  # unhashable, once a traceback
    assert refused(["probe", str(listed), "--out", str(out), "--trials", "1"], out) == \
        f"error: {listed}: trainer.preset: expected a preset name, got []"


def test_a_beta_that_would_overflow_is_refused_before_the_run(tmp_path):
    out = tmp_path / "out"  # beta = 1e308 was taken, and the first update's beta * 100 * H made nan
    assert refused(["run", "seed-triangle", "--out", str(out), "--rerun", "off", "--combiner", "adaptive",
                    "--combiner-param", "beta=1e308"], out) == \
        "error: --combiner-param: beta: must lie in [0, 10,000], got 1e+308"


def test_a_dangling_link_as_out_is_bad_input_naming_out(tmp_path):
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere" / "x")
    for out in (dangling, dangling / "sub"):  # once "error: dangling: File exists", exit 1
        assert refused(["execute", "seed-triangle", "--actions", "put(b1,b3)", "--out", str(out), "--rerun", "off"]) \
            == (f"error: --out: {out}: cannot be created: {dangling} is a symbolic link to "
                f"{tmp_path / 'nowhere' / 'x'}, which does not exist")


def test_a_link_where_the_recording_is_written_is_refused_and_what_it_names_kept(tmp_path):
    out, precious = tmp_path / "run", tmp_path / "precious.txt"
    out.mkdir()
    precious.write_text("keep me\n")
    (out / ".run.rrd.partial").symlink_to(precious)  # the recording was written through it
    line = refused(["run", "seed-triangle", "--out", str(out), "--rerun", "save"])
    assert line == (f"error: --out: {out / '.run.rrd.partial'}: is in the way: a symbolic link, where the command "
                    "writes a temporary file (the writes would go where it points)")
    assert precious.read_text() == "keep me\n" and [p.name for p in out.iterdir()] == [".run.rrd.partial"]


def test_flags_the_relational_learner_cannot_take_are_named_as_flags(tmp_path):
    out = tmp_path / "out"  # once "error: learning options: physics: ..."
    line = refused(["run", "seed-triangle", "--out", str(out), "--rerun", "off", "--learner", "relational",
                    "--physics", "every-step"], out)
    assert line.startswith("error: --physics: every-step physics is the tabular learner's mode")
    assert refused(["plan", ""]).startswith("error: '': is empty: name a file or a bundled scenario (bundled: ")
