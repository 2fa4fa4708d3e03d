"""The preset, parameter and combiner tables of docs/feedback.md say what the code does."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

import pytest

from feedback.combiners import COMBINERS, make_combiner
from feedback.trainer import PRESETS
from feedback.trainer_params import ALIASES, COMPLEMENTS, TrainerParams

SECTION = Path(__file__).resolve().parents[2] / "docs" / "feedback.md"  # the feedback manual


def table_rows(header: str) -> dict[str, list[str]]:
    lines = SECTION.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0].strip("`")] = cells[1:]
    return rows


def test_preset_table_matches_presets() -> None:
    rows = table_rows("| preset |")
    assert set(rows) == set(PRESETS)
    for name, (l_, fatigue, c, delay, window, bias, myopia, equal, advice, knowledge) in rows.items():
        p = PRESETS[name]
        assert (float(l_), float(c), float(bias), float(myopia), int(window), float(equal)) == \
            (p.feedback_probability, p.consistency, p.bias, p.myopia, p.credit_window, p.equal), name
        shown_advice = "—" if p.advice == 0 else f"{p.advice:g} ({p.advice_consistency:g})"
        assert advice == shown_advice, name
        assert float(fatigue.split()[0]) == p.fatigue, name
        lo, _, hi = delay.partition("-")
        assert (int(lo), int(hi or lo)) == (p.delay_min, p.delay_max), name
        expected = p.knowledge if isinstance(p.knowledge, str) else ", ".join(map(str, p.knowledge)) or "none"
        assert knowledge == expected, name


@pytest.mark.parametrize("name", COMBINERS)
def test_combiner_table_lists_every_combiner_and_its_parameters(name: str) -> None:
    rows = table_rows("| combiner |")
    assert set(rows) == set(COMBINERS)
    documented = rows[name][3]
    combiner = make_combiner(name, {})
    for parameter in combiner.parameters():
        value = getattr(combiner, parameter)
        shown = str(value).lower() if isinstance(value, bool) else (f"`{value}`" if isinstance(value, str)
                                                                     else repr(value))
        assert f"`{parameter}` ({shown})" in documented, f"{name}: {parameter} = {shown} not documented"



def test_parameter_table_lists_every_trainer_parameter_and_alias() -> None:
    lines = SECTION.read_text().splitlines()
    start = lines.index(next(line for line in lines if line.startswith("| parameter |")))
    first_cells = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        first_cells.append(line.strip("|").split("|")[0])
    named = {cell: re.findall(r"`([^`]+)`", cell.split("(alias")[0]) for cell in first_cells}
    assert sorted(n for ns in named.values() for n in ns) == sorted(f.name for f in fields(TrainerParams))
    for alias, targets in ALIASES.items():
        cell = next(c for c, ns in named.items() if targets[0] in ns)
        assert f"(alias `{alias}`" in cell, (alias, cell)
    for name, target in COMPLEMENTS.items():
        cell = next(c for c, ns in named.items() if target in ns)
        assert f"`{name}` = 1 −" in cell, (name, cell)
