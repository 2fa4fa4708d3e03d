"""Every bundled scenario under the default (relational) learner, in MuJoCo: its rules are learned
exactly (rule F1 1.0 against the probe) and the final plan succeeds wherever the goal is reachable."""

from __future__ import annotations

import pytest

from tabletop.closed_loop import RunOptions, run_scene
from tabletop.scenario import bundled_scenarios, load_scene

pytestmark = [pytest.mark.physics, pytest.mark.slow]

UNREACHABLE = {"fig3-triangles"}  # three triangles: once nothing may rest on one, no tower exists
# physical limits no rule of the scenario states, learned from MuJoCo alone (docs/physics.md)
FROM_PHYSICS = {"stability": ["-occurs(put(X,Y),I) :- block(X), block_shape(Y,ball), step(I)."]}
# stochastic physics: the run's 2-trial probe reads a put that holds 55-64 % of the time as 1 in 3 or 2 in 3,
# so its F1 is noise there (bench_noise.py measures against 200 trials); no wrong rule is still asked
NOISY = {"noisy-towers"}


@pytest.mark.parametrize("name", sorted(bundled_scenarios()))
def test_bundled_scenario_is_learned_exactly(name):
    summary = run_scene(load_scene(bundled_scenarios()[name]), RunOptions(seed=0, rerun="off")).summary
    assert summary["learner"] == "relational"
    if name in NOISY:
        assert summary["rule_precision"] == 1.0 and summary["rule_f1"] >= 0.95, summary["learned_rules"]
    else:
        assert summary["rule_f1"] == 1.0, summary["learned_rules"]
    if name in FROM_PHYSICS:
        executability = [r for r in summary["learned_rules"] if r.startswith("-occurs")]
        assert executability == FROM_PHYSICS[name] and summary["transition_f1"] >= 0.95
    if name in UNREACHABLE:
        assert summary["goal_reachable"] is False and summary["final_plan"] is None
    else:
        assert summary["final_plan_succeeded"] is True, summary["failures"]
    assert 0 <= summary["physics_failures"] <= summary["physics_trials"]
    assert summary["physics_budget_reached"] is False
