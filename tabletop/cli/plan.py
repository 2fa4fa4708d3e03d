"""``tabletop plan SCENARIO [--kb FILE ...] [--json] [--max-horizon N] [--reliability-slack N]``
(CONTRACT section 3).

The one command that answers in well under a second, so it starts without typer: typer
and the pydantic it loads take longer to import than clingo needs to plan a
small scene. ``tabletop.__main__`` sends ``plan`` here directly; the typer app lists it
and forwards to :func:`run` as well, so there is one definition of its options.
Imports: the standard library, ``kb`` and ``tabletop.scenario``, nothing else.

With outcome probabilities among the rules (CONTRACT section 2d, ``p_success``), the plan is the most
reliable one within ``--reliability-slack`` steps of the shortest, and the answer gives its success
probability (``success_probability``, ``reliability_proven`` in ``--json``); without them the answer is
as it always was.

Exit codes as every command: 0 done, 2 bad input (one ``error:`` line), 1 solve timeout.
"""

from __future__ import annotations

import getopt
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NoReturn

from tabletop.cli.exits import fail, interrupted

HELP = "Plan with the scenario's known rules plus any --kb files (no physics)."
# getopt, not argparse: argparse and the shutil it loads for help formatting would be a visible
# share of a `tabletop plan`, for four options (measured: docs/performance.md).
USAGE = f"""usage: tabletop plan [-h] SCENARIO [--kb FILE ...] [--json] [--max-horizon N] [--reliability-slack N]

{HELP}

arguments:
  SCENARIO         Scenario TOML file or bundled scenario name.

options:
  -h, --help       Show this message and exit.
  --kb FILE ...    Extra rule files to load (repeat --kb, or list the files after it).
  --json           Print JSON.
  --max-horizon N  Longest plan to look for (default: 2 x blocks, a complete bound).
  --reliability-slack N
                   With p_success rules: how many steps longer than the shortest the most
                   reliable plan may be (default: 1).
"""


@dataclass(frozen=True)
class PlanArgs:
    scenario: str
    kb: tuple[str, ...] = ()  # rule files as given
    as_json: bool = False
    max_horizon: int | None = None
    reliability_slack: int | None = None


def _usage_error(message: str) -> NoReturn:  # one line and exit 2, as typer's usage errors
    fail(f"tabletop plan: {message}", 2)


def _horizon(text: str, option: str = "--max-horizon") -> int:
    try:
        value = int(text)
    except ValueError:
        _usage_error(f"{option}: {text!r} is not an integer")
    if value < 0:
        _usage_error(f"{option}: {value} is not >= 0")
    from kb.limits import MAX_HORIZON  # constants only

    if value > MAX_HORIZON:
        _usage_error(f"{option}: {value} is more than {MAX_HORIZON}, the longest plan the planner looks for")
    return value


_LONG = ["help", "kb=", "json", "max-horizon=", "reliability-slack="]


def _options_and_rest(words: list[str]) -> tuple[list[str], list[str]]:
    """The words before a bare ``--`` (options may be among them) and the positional ones after it."""
    if "--" in words:
        cut = words.index("--")
        return words[:cut], words[cut + 1:]
    return words, []


def _words(head: list[str]) -> tuple[list[tuple[str, str]], list[str]]:
    """Options and positional words, options anywhere (as GNU tools and argparse take them):
    ``getopt.getopt`` stops at the first positional word, so it resumes after each one
    (``gnu_getopt`` would too, but not when ``POSIXLY_CORRECT`` is set). ``--kb FILE ...``:
    once SCENARIO is given, the words that follow a ``--kb FILE`` up to the next option are
    rule files too (``plan SCENARIO --kb a.lp b.lp``)."""
    options: list[tuple[str, str]] = []
    positional: list[str] = []
    listing_kb = False
    while head:
        found, head = getopt.getopt(head, "h", _LONG)
        options += found
        if found:
            listing_kb = found[-1][0] == "--kb"
        if head:
            word = head.pop(0)
            if listing_kb and positional:
                options.append(("--kb", word))
            else:
                positional.append(word)
    return options, positional


def _asks_help(word: str) -> bool:
    return word == "-h" or (len(word) > 2 and "--help".startswith(word))


def parse_args(argv: Sequence[str]) -> PlanArgs:
    """The words after ``plan``; ``--help`` prints the usage and exits 0, a bad word exits 2."""
    head, tail = _options_and_rest(list(argv))
    if any(_asks_help(word) for word in head):
        sys.stdout.write(USAGE)  # before any other word is judged, as argparse does
        sys.exit(0)
    try:
        options, positional = _words(head)
    except getopt.GetoptError as exc:
        _usage_error(str(exc))
    positional += tail
    kb: list[str] = []
    as_json, max_horizon, slack = False, None, None
    for name, value in options:
        if name == "--kb":
            kb.append(value)
        elif name == "--json":
            as_json = True
        elif name == "--reliability-slack":
            slack = _horizon(value, name)
        else:
            max_horizon = _horizon(value)
    if len(positional) != 1:
        _usage_error("expected one SCENARIO" + (f", got {' '.join(positional)}" if positional else ""))
    return PlanArgs(positional[0], tuple(kb), as_json, max_horizon, slack)


def plan_payload(scenario: str, kb_files: Sequence[str | os.PathLike[str]] = (),
                 max_horizon: int | None = None, reliability_slack: int | None = None) -> dict:
    """Load, plan, and answer as ``tabletop plan --json`` prints it."""
    from kb.errors import InputError
    from kb.knowledge_base import KnowledgeBase
    from tabletop.scenario import load_scene, locate_scene

    scene_path = locate_scene(scenario)
    scene = load_scene(scene_path)
    dropped: list[str] = []
    if kb_files:
        from kb.rules import read_kb_files  # only with rule files (docs/performance.md)

        learned, revised = read_kb_files(kb_files)  # a run's learned.lp: the known rules physics contradicted
        dropped = [r.text for r in scene.known_rules if r.text in set(revised)]
        scene = scene.with_known_rules(learned, revised)
    try:
        knowledge = KnowledgeBase(scene.blocks, list(scene.known_rules))
    except InputError as exc:  # a rule set the KB refuses (kb.limits): a scenario's rules are named by its file
        if exc.source == "known":
            raise InputError(scene_path, f"rules.known: {exc.where}", exc.message) from None
        raise
    result = knowledge.plan(scene.initial, scene.goal, max_horizon=max_horizon, reliability_slack=reliability_slack)
    # reachable: true (a plan), false (the KB proves there is none), null (none found within a bound
    # that is no proof: a --max-horizon cap, or rules that read the state or the step)
    reachable = True if result.reachable else (False if result.complete else None)
    payload = {"scenario": scene.name, "plan": [str(a) for a in result.actions] if result.reachable else None,
               "reachable": reachable, "horizon": result.horizon, "solve_time_s": round(result.solve_time_s, 6)}
    if dropped:  # the known rules a --kb file says its run revised, left out as the run left them out
        payload["dropped_known"] = dropped
    if knowledge.success_rules:  # outcome probabilities (CONTRACT 2d): the plan's, null without a plan
        payload["success_probability"] = (None if result.success_probability is None
                                          else round(result.success_probability, 6))
        payload["reliability_proven"] = result.reliability_proven
    return payload


_JSON_CONSTANTS = {True: "true", False: "false", None: "null"}  # reachable, spelled as --json has it


def text_lines(payload: dict) -> list[str]:
    """The human-readable answer."""
    steps, reachable = payload["horizon"], payload["reachable"]
    if reachable:
        first = f"plan ({steps} steps): {' '.join(payload['plan']) or '(already at the goal)'}"
    elif reachable is False:
        first = f"no plan within {steps} steps: the goal is unreachable under this KB"
    else:
        first = f"no plan within {steps} steps (not a proof that none exists)"
    lines = [first, f"reachable: {_JSON_CONSTANTS[reachable]}"]
    lines += [f"known rule left out (revised by the run): {rule}" for rule in payload.get("dropped_known", ())]
    if payload.get("success_probability") is not None:
        proven = "" if payload.get("reliability_proven") else " (the most reliable found; not proven best)"
        lines.append(f"success probability: {payload['success_probability']:.3f}{proven}")
    return [*lines, f"solve time: {payload['solve_time_s'] * 1000:.1f} ms"]


def run(argv: Sequence[str]) -> int:
    """Parse ``argv`` (the words after ``plan``), plan, print; the exit code (errors exit here)."""
    from kb.errors import InputError, SolveTimeout

    args = parse_args(argv)
    try:
        payload = plan_payload(args.scenario, args.kb, args.max_horizon, args.reliability_slack)
    except InputError as exc:
        fail(exc.line(), 2)
    except SolveTimeout as exc:
        fail(str(exc), 1)
    except KeyboardInterrupt:
        interrupted()
    if args.as_json:
        import json  # only here (start-up: docs/performance.md)

        print(json.dumps(payload))
    else:
        print("\n".join(text_lines(payload)))
    return 0
