"""The output schema of one run, written once: ``RunSummary`` is ``summary.json``.

Each field carries its column kind in ``results.parquet``, whether CONTRACT section 4 names it,
its meaning and, for the fields the sweep report compares, its title and statistic there. Derived
from it: ``SUMMARY_FIELDS`` (the contract's fields, which a failed run's record has as null),
``SUMMARY_COLUMNS`` (the parquet kinds), ``METRICS`` (the report's columns) and the field table
of ``docs/loop.md`` (``python -m tabletop.summary`` prints it; a test keeps the page in step).

Kinds: ``str``, ``int`` (int64), ``float`` (double), ``bool``, ``strs`` (list<string>), ``floats``
(list<double>) and ``json`` (the value as JSON text: objects, lists of lists, irregular rows).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

KINDS = ("str", "int", "float", "bool", "strs", "floats", "json")


def _field(kind: str, meaning: str, *, contract: bool = False, metric: tuple[int, str, str] | None = None):
    """A summary field: its parquet ``kind``, its ``meaning``, whether CONTRACT section 4 names it, and
    ``metric = (rank, title, statistic)`` when the sweep report shows it (``mean`` or ``rate``)."""
    assert kind in KINDS, kind
    return field(metadata={"kind": kind, "meaning": meaning, "contract": contract, "metric": metric})


_FINAL_KB = "the final KB's rules (learned, and the known ones physics did not revise) against the probed truth"


@dataclass(frozen=True, kw_only=True)
class RunSummary:
    """``summary.json`` of one run: CONTRACT section 4's fields, then this implementation's extras."""

    scenario: str = _field("str", "the scenario's name", contract=True)
    seed: int = _field("int", "the run's seed", contract=True)
    physics: str = _field("str", "`cached` or `every-step`", contract=True)
    trainer: str | None = _field("str", "the trainer preset that took part; null: none, or its combiner "
                                        "ignores feedback", contract=True)
    combiner: str = _field("str", "the reward combiner", contract=True)
    first_plan: list[str] | None = _field("strs", "the first plan executed", contract=True)
    first_plan_succeeded: bool = _field("bool", "observed in physics", contract=True,
                                        metric=(4, "first plan ok", "rate"))
    failures: list[dict[str, Any]] = _field("json", "each observed failure: `{action, expected, observed}`",
                                            contract=True)
    learned_rules: list[str] = _field("strs", "the rules in `learned.lp`", contract=True)
    final_plan: list[str] | None = _field("strs", "the last plan executed; null when none exists", contract=True)
    final_plan_succeeded: bool = _field("bool", "observed in physics", contract=True,
                                        metric=(5, "final plan ok", "rate"))
    goal_reachable: bool = _field("bool", "false when the final KB proves that no plan exists", contract=True)
    rule_precision: float = _field("float", _FINAL_KB, contract=True)
    rule_recall: float = _field("float", _FINAL_KB, contract=True)
    rule_f1: float = _field("float", _FINAL_KB, contract=True,
                            metric=(1, "rule F1", "mean"))
    physics_trials: int = _field("int", "puts executed in MuJoCo during the run", contract=True,
                                 metric=(6, "physics trials", "mean"))
    episodes: int = _field("int", "Q-learning episodes, over every scene (the scenario's and its variations) and round",
                           contract=True, metric=(12, "episodes (every scene)", "mean"))
    feedback_signals: int = _field("int", "trainer feedback events used", contract=True,
                                   metric=(13, "feedback signals", "mean"))
    wall_time_s: float = _field("float", "the closed loop's time (the scoring probe apart)", contract=True,
                                metric=(14, "wall time s", "mean"))
    learner: str = _field("str", "`relational` or `tabular`", contract=True)
    physics_failures: int = _field("int", "of `physics_trials`, the puts that failed", contract=True,
                                   metric=(7, "physics failures", "mean"))
    transition_precision: float = _field("float", "the final KB's rules against the probed transitions "
                                                  "(CONTRACT 6b)", contract=True)
    transition_recall: float = _field("float", "the final KB's rules against the probed transitions "
                                               "(CONTRACT 6b)", contract=True)
    transition_f1: float = _field("float", "the final KB's rules against the probed transitions (CONTRACT 6b)",
                                  contract=True, metric=(2, "transition F1", "mean"))
    outcome_accuracy: float | None = _field("float", "share of the probed transitions whose outcome the causal "
                                                     "laws predict (CONTRACT 6c); null: no causal law learned",
                                            contract=True, metric=(3, "outcome accuracy", "mean"))
    calibration_error: float | None = _field("float", "the KB's success rates (0 for a put it forbids, else its "
                                                      "p_success) against the probed ones, "
                                                      "over the cells neither always nor never succeeding, "
                                                      "weighted by trials (CONTRACT 6d); null: none such",
                                             contract=True, metric=(10, "calibration error", "mean"))
    # the extras
    probe_time_s: float = _field("float", "time of the scoring probes, cells and transitions (cached per process)")
    exploration: str | None = _field("str", "the relational learner's exploration; null for tabular")
    rule_source: str = _field("str", "what rules were learned from: `gated` (Algorithm 1's rows that physics saw "
                                     "fail), `physics` (physics alone) or `utility` (the table alone)")
    rule_language: str = _field("str", "what learned rules may read: `state` (where the target stands too, once "
                                       "physics shows it matters) or `attributes` (the paper's language)")
    learning_trials: int = _field("int", "of `physics_trials`, those learning spent")
    physics_budget: int = _field("int", "MuJoCo puts learning could spend (0: no limit)")
    physics_budget_reached: bool = _field("bool", "learning stopped at the budget")
    predicted_puts: int = _field("int", "puts the relational outcome model settled without physics")
    advice_vetoes: int = _field("int", "puts the trainer's advice stopped before physics (counted in feedback_signals too)")
    trials_to_rules: int | None = _field("int", "physics trials until the rules first scored the final F1 (the rules "
                                                "induction gives, read after every physics trial up to 40, then every 10 "
                                                "or more, and after each scene, then the rules adopted at the end of "
                                                "each learning phase, after "
                                                "the trials that tried them); null: never, or learning never raised the F1 "
                                                "above the known rules' alone (below 1.0): learning nothing is no trial 0 "
                                                "(the report averages over the runs that got there)",
                                         metric=(8, "trials to rules", "mean"))
    rounds: int = _field("int", "learn-revise-replan rounds")
    faults: list[str] = _field("strs", "physics faults caught and recorded")
    plans: list[dict[str, Any]] = _field("json", "every plan executed, with its outcome")
    known_rules: list[str] = _field("strs", "the scenario's known rules")
    revised_rules: list[dict[str, str]] = _field("json", "known rules physics contradicted, which the KB dropped: "
                                                         "`{rule, reason, evidence}`")
    revision_trials: int = _field("int", "of `learning_trials`, those that tested known rules (0 with "
                                         "`revise_known = \"never\"`)")
    refutation_trials: int = _field("int", "of `learning_trials`, those that tried a newly induced rule where it "
                                           "could be wrong before the KB adopted it (relational learner only)")
    success_rates: bool = _field("bool", "outcomes read as success rates (`[learning] success_rates`, `auto`: "
                                         "where `[physics]` varies them): `p_success` rules, reliable plans")
    rate_trials: int = _field("int", "of `learning_trials`, those spent on the least certain puts of the plans "
                                     "that reach the goal (0 with success rates off)")
    survey_trials: int = _field("int", "of `learning_trials`, those of the survey of the attribute space: two "
                                       "blocks on the table, where the rates are least known (`[learning] "
                                       "survey_trials`; 0 by default and with success rates off)")
    replans: int = _field("int", "replans from the observed state after a put the KB expected could fail failed "
                                 "(execution monitoring; 0 with success rates off)")
    transition_calibration_error: float | None = _field(
        "float", "`calibration_error` over the probed transitions (CONTRACT 6b) instead of the cells: the "
                 "puts of the scene's blocks and their variations, each in its state, against the run's "
                 "probe (2 trials by default and a third on a tie: one hold in two reads 1/3 or 2/3); "
                 "null: none uncertain",
        metric=(11, "calibration error (transitions)", "mean"))
    truly_forbidden_cells: int = _field("int", "attribute cells the probe found forbidden")
    cells: int = _field("int", "attribute cells the probe tried")
    truly_forbidden_transitions: int = _field("int", "transitions the transition probe found forbidden")
    transitions: int = _field("int", "transitions the transition probe tried (CONTRACT 6b)")
    learning_curve: list[float] = _field("floats", "reward per episode on the scenario's own scene "
                                                   "(at most 50 chunk means)")
    learning_curve_episodes: int = _field("int", "episodes behind `learning_curve`")
    episodes_to_goal: int | None = _field("int", "on the scenario's own scene, the first episode from which the "
                                                 "goal was reached 10 episodes in a row; null: never",
                                          metric=(9, "episodes to goal", "mean"))
    utility_table: list[list[Any]] = _field("json", "the 12 most negative rows of Algorithm 1's table")
    calibration_cells: list[list[float]] = _field("json", "the cells behind `calibration_error`: `[predicted, "
                                                          "probed, trials]` per uncertain cell, the KB's rate 0 "
                                                          "for a put it forbids; `[]`: none such")
    transition_calibration_cells: list[list[float]] = _field("json", "the transitions behind "
                                                                     "`transition_calibration_error`: "
                                                                     "`[predicted, probed, trials]` each; `[]`: none")

    def as_dict(self) -> dict[str, Any]:
        """The ``summary.json`` object, fields in this order."""
        return asdict(self)


SUMMARY_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(RunSummary) if f.metadata["contract"])
"""The ``summary.json`` fields of CONTRACT section 4 (a failed run has them as null, except what ran)."""

SUMMARY_COLUMNS: tuple[tuple[str, str], ...] = tuple((f.name, f.metadata["kind"]) for f in fields(RunSummary))
"""Every summary field and its parquet kind, in order."""

METRICS: tuple[tuple[str, str, str], ...] = tuple(
    (f.name, f.metadata["metric"][1], f.metadata["metric"][2])
    for f in sorted((f for f in fields(RunSummary) if f.metadata["metric"]), key=lambda f: f.metadata["metric"][0]))
"""The sweep report's columns: (summary field, column title, ``mean`` or ``rate``)."""


def markdown_table() -> str:
    """The field table of ``docs/loop.md``."""
    lines = ["| field | kind | CONTRACT | meaning |", "| --- | --- | --- | --- |"]
    lines += [f"| `{f.name}` | {f.metadata['kind']} | {'yes' if f.metadata['contract'] else ''} | "
              f"{f.metadata['meaning']} |" for f in fields(RunSummary)]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown_table(), end="")
