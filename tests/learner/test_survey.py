"""The survey of the attribute space (learner.survey, ``[learning] survey_trials``): where its trials go,
what stops them, and the loop's survey with the rate tree. Seeded coins, no MuJoCo."""

from __future__ import annotations

import re

import numpy as np
import pytest

from kb.errors import InputError
from kb.types import Attributes, Cell
from learner.config import learning_config
from learner.survey import survey
from tests.learner.test_uncertain_outcomes import NOISY, coin, run

COMBOS = [Attributes(c, s, z) for c in ("red", "blue", "green") for s in ("square", "cylinder", "rectangle")
          for z in ("small", "large")]
CELLS = [Cell(m, t) for m in COMBOS for t in COMBOS]


def uncertain_region(cell: Cell) -> bool:
    return cell.moved.size == "large" and cell.target[1:] == ("cylinder", "small")


def coin_attempt(seed: int, log: list[Cell]):
    rng = np.random.default_rng(seed)

    def attempt(cell: Cell) -> bool:
        log.append(cell)
        return bool(rng.random() < (0.5 if uncertain_region(cell) else 1.0))

    return attempt


def test_after_screening_the_trials_go_where_outcomes_vary():
    log: list[Cell] = []
    counts: dict[Cell, tuple[int, int]] = {}
    made = survey(CELLS, counts, 600, coin_attempt(0, log), np.random.default_rng(0))
    assert made == len(log) == 600 and sum(s + f for s, f in counts.values()) == 600
    region = [c for c in CELLS if uncertain_region(c)]  # 27 of 324 cells
    screening = sum(uncertain_region(c) for c in log[:200])
    later = sum(uncertain_region(c) for c in log[200:])
    assert screening < 40  # in proportion: about 200 * 27 / 324 = 17
    assert later > 150  # most of the 400 after it
    assert len({c for c in log if uncertain_region(c)}) >= 0.9 * len(region)  # spread over the region's cells


def test_the_survey_is_seeded_and_ordering_changes_when_not_what():
    def drawn(order=None):
        log: list[Cell] = []
        survey(CELLS, {}, 400, coin_attempt(1, log), np.random.default_rng(3), order=order)
        return log

    assert drawn() == drawn()
    ordered = drawn(order=lambda c: (c.moved[1:], c.target[1:]))
    assert sorted(ordered[:200], key=Cell.sort_key) == sorted(drawn()[:200], key=Cell.sort_key)


def test_the_budget_stops_the_survey_and_a_put_that_cannot_be_made_drops_its_cell():
    log: list[Cell] = []
    assert survey(CELLS, {}, 500, coin_attempt(0, log), np.random.default_rng(0), more=lambda: len(log) < 37) == 37
    dropped = CELLS[:10]

    def attempt(cell: Cell) -> bool | None:
        log.append(cell)
        return None if cell in dropped else True

    log.clear()
    counts: dict[Cell, tuple[int, int]] = {}
    made = survey(CELLS, counts, 400, attempt, np.random.default_rng(0))
    assert made == 400 and not any(c in counts for c in dropped)
    assert all(log.count(c) <= 1 for c in dropped) and any(c in log for c in dropped)  # never tried again


def test_the_loop_surveys_the_space_and_the_tree_learns_its_rate():
    result = run(NOISY, coin(1), success_rates="on", survey_trials=300)  # rate_model auto: the tree
    assert result.survey_trials == 300
    assert result.physics_trials >= 300 + result.rate_trials
    rates = [r for r in result.learned_rules if r.text.startswith("p_success")]
    assert rates and all("block_color" not in r.text for r in rates)
    without = run(NOISY, coin(1), success_rates="on")
    assert without.survey_trials == 0 and without.physics_trials < result.physics_trials


def test_the_survey_ends_within_the_physics_budget():
    without = run(NOISY, coin(1), success_rates="on")
    budget = without.learning_trials + 50
    result = run(NOISY, coin(1), success_rates="on", survey_trials=300, physics_budget=budget)
    assert result.survey_trials == 50 and result.learning_trials == budget and result.physics_budget_reached


def test_no_survey_without_success_rates():
    assert run(NOISY, coin(1), success_rates="off", survey_trials=300).survey_trials == 0


@pytest.mark.parametrize("key, value, message", [
    ("rate_model", "forest", "is not one of auto, groups, tree"),
    ("survey_trials", -1, "is outside [0, 100000]"),
    ("survey_trials", 2.5, "is not a valid int"),
])
def test_bad_survey_parameters_name_the_parameter(key, value, message):
    with pytest.raises(InputError, match=re.escape(message)) as info:
        learning_config({key: value})
    assert key in str(info.value)
