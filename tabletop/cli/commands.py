"""The ``tabletop`` command line (CONTRACT section 3). The one module that owns typer.

Each command only parses options and calls the Python API; heavy imports
(MuJoCo, Rerun, the learner) happen inside the commands that need them.
``tabletop plan`` does not come here at all: ``tabletop.__main__`` sends it to the
typer-free ``tabletop.cli.plan``; the ``plan`` entry below only lists it and forwards.

Exit codes (``tabletop.cli.exits``, docs/commands.md): 0 done, 2 bad input (one ``error:`` line on
stderr), 1 internal failure or a failed write (one ``error:`` line), 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP.
"""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from kb.errors import InputError, SolveTimeout, toml_value
from tabletop.cli.exits import (
    fail,
    flush_streams,
    handle_signals,
    interrupted,
    signalled,
    write_failed,
    written,
)
from tabletop.out_folder import check_out
from tabletop.settings import MAX_PROBE_TRIALS, MAX_SEED  # the ranges of numbers: docs/limits.md

# rich_markup_mode=None: help texts are plain (a "[space]" table name is no markup tag)
app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="A tabletop benchmark: ASP knowledge, MuJoCo physics, Q-learning and rule discovery.")

RERUN_HELP = "Rerun telemetry: off, save (DIR/run.rrd), spawn a viewer, or connect to one."


def _scene(path: str, *, whole: bool = False):
    """The scenario; with ``whole``, its tables that this command does not use ([learning],
    [trainer], [combiner]) are checked as ``tabletop run`` checks them, so every command that
    reads a file judges it alike (``plan`` skips this: its start-up is the point)."""
    from tabletop.scenario import load_scene, resolve_scene_path

    scene = load_scene(resolve_scene_path(path))
    if whole:
        from tabletop.settings import RunOptions, resolve

        resolve(scene, RunOptions())
    return scene


def _out(text: str) -> Path:
    """``--out``, judged before anything is written (``tabletop.out_folder.check_out``, which
    ``tabletop.run``'s ``out=`` shares). Docs: limits.md."""
    return check_out(text)


def _parse_params(items: list[str] | None, option: str) -> dict[str, str]:
    params: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(option, item, "expected NAME=VALUE")
        key, value = item.split("=", 1)
        params[key.strip()] = value.strip()
    return params


@app.command()
def run(
    scenario: str = typer.Argument(..., help="Scenario TOML file or bundled scenario name."),
    out: str = typer.Option(..., "--out", help="Output folder.", metavar="DIR"),
    seed: int = typer.Option(0, "--seed", min=0, max=MAX_SEED),
    trainer: str | None = typer.Option(None, "--trainer", help="Trainer preset (feedback.trainer_params.PRESETS)."),
    combiner: str = typer.Option("env-only", "--combiner", help="Reward combiner name."),
    physics: str | None = typer.Option(None, "--physics",
                                          help="cached | every-step (default: the scenario's [learning], else cached)"),
    trainer_param: list[str] | None = typer.Option(None, "--trainer-param", help="NAME=VALUE override."),
    combiner_param: list[str] | None = typer.Option(None, "--combiner-param", help="NAME=VALUE override."),
    learn: str | None = typer.Option(None, "--learn",
                                        help="always | after-failure (default: the scenario's [learning], else always)"),
    rerun: str = typer.Option("save", "--rerun", help=RERUN_HELP),
    learner: str | None = typer.Option(None, "--learner",
                                       help="relational | tabular (default: the scenario's [learning], else relational)"),
    rule_source: str | None = typer.Option(None, "--rule-source",
                                           help="gated | physics | utility: what rules are learned from "
                                                "(default: the scenario's [learning], else gated)"),
    rule_language: str | None = typer.Option(None, "--rule-language",
                                             help="state | attributes: what learned rules may read (default: "
                                                  "the scenario's [learning], else state: where the target stands too)"),
    physics_budget: int | None = typer.Option(None, "--physics-budget",
                                              help="MuJoCo puts learning may spend, then it stops (0: no limit; "
                                                   "default: the scenario's [learning], else 0)"),
    success_rates: str | None = typer.Option(None, "--success-rates",
                                             help="auto | on | off: learn success rates of uncertain puts and plan "
                                                  "for reliability (default: the scenario's [learning], else auto: "
                                                  "on when its [physics] varies outcomes)"),
    kb: list[str] | None = typer.Option(None, "--kb", metavar="FILE",
                                        help="A rule file known from the start too, after the scenario's "
                                             "[rules] known (repeatable; a learned.lp will do)."),
) -> None:
    """Run the closed loop on one scenario; write summary.json, learned.lp, run.rrd."""
    from kb.rules import read_kb_files
    from tabletop.closed_loop import run_to_dir
    from tabletop.settings import NO_TRAINER, RunOptions, resolve

    rules, revised = read_kb_files(kb or ())
    # a learned.lp's revised known rules are left out of the scenario's, as its run left them out
    scene = _scene(scenario).with_known_rules(rules, revised)
    if trainer is not None and trainer.lower() == NO_TRAINER:
        trainer = None
    options = RunOptions(seed=seed, physics=physics, trainer=trainer, combiner=combiner,
                         trainer_params=_parse_params(trainer_param, "--trainer-param"),
                         combiner_params=_parse_params(combiner_param, "--combiner-param"),
                         learn=learn, rerun=rerun, learner=learner, rule_source=rule_source,
                         rule_language=rule_language, physics_budget=physics_budget,
                         success_rates=success_rates)
    folder = _out(out)
    settings = resolve(scene, options)  # bad input exits here, with its one line, before anything is written
    if settings.unheard is not None:  # a trainer named (--trainer, or the scenario's [trainer] preset) unheard
        typer.echo(f"warning: {settings.unheard} takes no part: --combiner {combiner} ignores feedback "
                   f"(choose one that uses it, e.g. --combiner policy-shaping)", err=True)
    summary = run_to_dir(scene, folder, settings, then=lambda: written(folder))  # a Ctrl-C in the renames says so
    _print_summary(summary, folder)


@app.command()
def demo(
    out: str = typer.Option("runs/demo", "--out", metavar="DIR"),
    seed: int = typer.Option(0, "--seed", min=0, max=MAX_SEED),
    rerun: str = typer.Option("save", "--rerun", help=RERUN_HELP),
) -> None:
    """``tabletop run`` on the bundled seed scenario (CONTRACT section 5)."""
    from tabletop.closed_loop import RunOptions, run_to_dir

    folder = _out(out)
    summary = run_to_dir(_scene("seed-triangle"), folder, RunOptions(seed=seed, rerun=rerun),
                         then=lambda: written(folder))
    _print_summary(summary, folder)


@app.command()
def execute(
    scenario: str = typer.Argument(...),
    actions: str = typer.Option(..., "--actions", help='e.g. "put(b3,b2);put(b1,b3)"'),
    out: str = typer.Option(..., "--out", metavar="DIR"),
    seed: int = typer.Option(0, "--seed", min=0, max=MAX_SEED),
    jitter: float | None = typer.Option(None, "--jitter", help="Placement jitter in metres (default: scenario or 0)."),
    rerun: str = typer.Option("off", "--rerun", help=RERUN_HELP),
) -> None:
    """Execute actions in MuJoCo from the scenario's initial state; write trace.json."""
    from kb.types import Action
    from tabletop.execute import execute_to_dir

    scene = _scene(scenario, whole=True)
    parsed = []
    for i, text in enumerate(a for a in actions.split(";") if a.strip()):
        try:
            parsed.append(Action.parse(text))
        except ValueError as exc:
            raise InputError("--actions", f"action {i + 1}", str(exc)) from None
    if not parsed:  # an empty trace is no experiment; a typo in the shell is likelier
        raise InputError("--actions", toml_value(actions), 'no action given, e.g. "put(b3,b2);put(b1,b3)"')
    folder = _out(out)
    trace = execute_to_dir(scene, parsed, folder, seed=seed, jitter=jitter, rerun=rerun)
    written(folder)
    for step in trace["steps"]:
        mark = "ok  " if step["succeeded"] else "FAIL"
        typer.echo(f"{mark} {step['action']:<14} -> {' '.join(step['state_after'])}")
    typer.echo(f"wrote {folder / 'trace.json'}")


@app.command()
def probe(
    scenario: str = typer.Argument(...),
    out: str = typer.Option(..., "--out", metavar="DIR"),
    trials: int = typer.Option(3, "--trials", min=1, max=MAX_PROBE_TRIALS),
    seed: int = typer.Option(0, "--seed", min=0, max=MAX_SEED),
) -> None:
    """Find the truly forbidden puts over the scenario's [space] in physics; write truth.json."""
    from tabletop.probe import probe_to_dir

    scene = _scene(scenario, whole=True)
    folder = _out(out)
    truth = probe_to_dir(scene, folder, trials=trials, seed=seed)
    written(folder)
    forbidden = sum(c["forbidden"] for c in truth["cells"])
    typer.echo(f"{forbidden} of {len(truth['cells'])} cells forbidden; wrote {folder / 'truth.json'}")


@app.command(context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
             add_help_option=False)
def plan(ctx: typer.Context) -> None:
    """Plan with the scenario's known rules plus any --kb files (no physics). See: tabletop plan --help."""
    from tabletop.cli.plan import run as plan_run

    raise typer.Exit(plan_run(ctx.args))


@app.command()
def bench(
    suite: str = typer.Option("quick", "--suite", help="Bundled suite name or suite TOML file."),
    seeds: int | None = typer.Option(None, "--seeds", min=1, help="Seeds per cell (default: the suite's)."),
    jobs: int = typer.Option(1, "--jobs", min=1),
    executor: str = typer.Option("local", "--executor", help="local | ray"),
    address: str | None = typer.Option(None, "--address", help="Ray cluster address."),
    out: str = typer.Option(..., "--out", metavar="DIR"),
    resume: bool = typer.Option(False, "--resume", help="Skip runs already in DIR/results.jsonl."),
    rerun: str = typer.Option("save", "--rerun", help=RERUN_HELP),
    run_timeout: float | None = typer.Option(
        None, "--run-timeout", help="Stop a run after this many seconds and record it failed "
                                    "(default: the suite's run_timeout_s, else no limit)."),
) -> None:
    """Run a suite of scenarios x conditions x seeds; write results and plots."""
    from tabletop.bench.runner import BenchOptions, run_bench

    folder = _out(out)
    report = run_bench(BenchOptions(suite=suite, seeds=seeds, jobs=jobs, executor=executor,
                                    address=address, out=folder, resume=resume, rerun=rerun,
                                    run_timeout_s=run_timeout))
    written(folder)
    typer.echo(report)


def _print_summary(summary: dict, out: Path) -> None:
    first = "succeeded" if summary["first_plan_succeeded"] else "FAILED"
    typer.echo(f"first plan {' '.join(summary['first_plan']) or '(empty)'}: {first}")
    for revised in summary.get("revised_rules") or []:
        typer.echo(f"revised known rule: {revised['rule']} ({revised['reason']})")
    for rule in summary["learned_rules"]:
        typer.echo(f"learned: {rule}")
    if summary["final_plan"] is None:
        typer.echo("final plan: none (goal unreachable under the learned KB)" if not summary["goal_reachable"]
                   else "final plan: none")
    else:
        final = "succeeded" if summary["final_plan_succeeded"] else "FAILED"
        typer.echo(f"final plan {' '.join(summary['final_plan']) or '(empty)'}: {final}")
    budget = "  (physics budget reached)" if summary.get("physics_budget_reached") else ""
    vetoes = summary.get("advice_vetoes") or 0
    heard = (f"  feedback {summary['feedback_signals']} signals" + (f" ({vetoes} vetoes)" if vetoes else "")
             if summary.get("feedback_signals") else "")
    surveyed = summary.get("survey_trials") or 0
    typer.echo(f"rule F1 {summary['rule_f1']:.2f}  physics trials {summary['physics_trials']} "
               f"({summary['physics_failures']} failed" + (f"; {surveyed} by the survey" if surveyed else "")
               + f")  episodes {summary['episodes']}{heard}  "
               f"{summary['wall_time_s']:.1f} s  [{summary['learner']} learner]{budget}")
    typer.echo(f"wrote {out}")


def main() -> None:
    handle_signals()  # SIGTERM, SIGHUP as Ctrl-C (here too for `python -m tabletop.cli`)
    try:
        code = app(standalone_mode=False)  # typer returns 130 here for a Ctrl-C inside a command
    except InputError as exc:
        fail(exc.line(), 2)
    except SolveTimeout as exc:
        fail(str(exc), 1)
    except (typer.Abort, KeyboardInterrupt):
        interrupted()
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.TyperException as exc:  # typer's own click: usage errors (exit 2) and the like
        if type(exc).__name__ == "NoArgsIsHelpError":  # no command: the help on stdout, one error line
            try:
                exc.show(file=sys.stdout)
            except OSError:  # stdout full or closed: the error line still says what is wrong
                pass
            commands = ", ".join(exc.ctx.command.list_commands(exc.ctx))
            fail(f"no command given: choose one of {commands} (tabletop COMMAND --help)", 2)
        message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        fail(message, getattr(exc, "exit_code", 1) or 1)
    except OSError as exc:  # a write failed (a full disk, stdout to /dev/full): one line, as `plan` says it
        if signalled() is not None:
            interrupted()
        sys.exit(write_failed(exc))
    except Exception:
        if signalled() is not None:  # what an interrupt turned into on its way up (a library's own error)
            interrupted()
        raise
    if code == 130:
        interrupted()
    failed = flush_streams()  # what stdout still buffers fails here, not in the interpreter's teardown
    sys.exit(failed if failed is not None else code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
