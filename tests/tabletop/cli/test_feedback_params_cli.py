"""Issue 14's trainer and combiner parameters: bad values exit 2 with one ``error:`` line, from a flag
or from the scenario file."""

from __future__ import annotations

import pytest

from tabletop.scenario import resolve_scene_path
from tests.tabletop.cli.test_rule_source_cli import one_error_line, tabletop


@pytest.mark.parametrize(("flag", "value", "named"), [
    ("--trainer-param", "advice=1.5", ("--trainer-param", "advice", "[0, 1]")),
    ("--trainer-param", "advice_consistency=x", ("--trainer-param", "advice_consistency")),
    ("--trainer-param", "skip=2", ("--trainer-param", "skip", "[0, 1]")),
    ("--combiner-param", "beta_relative=perhaps", ("--combiner-param", "beta_relative", "true or false")),
])
def test_a_bad_new_parameter_on_the_command_line_exits_2(tmp_path, flag: str, value: str, named: tuple) -> None:
    out = tmp_path / "out"
    proc = tabletop("run", "seed-triangle", "--out", str(out), "--rerun", "off", "--combiner", "action-biasing",
                    flag, value)
    one_error_line(proc, *named)
    assert not out.exists() or not any(out.iterdir())


def test_a_bad_new_parameter_in_the_scenario_exits_2_naming_file_and_key(tmp_path) -> None:
    scenario = tmp_path / "bad.toml"
    scenario.write_text(resolve_scene_path("seed-triangle").read_text() + "\n[trainer]\nequal = 3\n")
    proc = tabletop("run", str(scenario), "--out", str(tmp_path / "out"), "--rerun", "off",
                    "--combiner", "policy-shaping")
    one_error_line(proc, "bad.toml", "equal")
