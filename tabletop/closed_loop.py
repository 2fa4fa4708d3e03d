"""One benchmark run: wire scenario, simulator, KB, trainer and learner; score and write the outputs.

``run_scene(scene, options)`` is the Python API (``options`` a ``RunOptions``, or the
``RunSettings`` that ``tabletop.settings.resolve`` made of them): it returns a ``RunResult``, whose
``summary`` is the dict of CONTRACT section 4 (plus a few extra fields), beside ``learned_rules`` and
the ``loop``'s own result.
``run_to_dir`` also writes ``summary.json``, ``learned.lp``, ``run.rrd`` and
``learning_curve.png``, each atomically, so a crash never leaves a half file.
The CLI and the bench runner call only these.
"""

from __future__ import annotations

import io
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from kb.files import atomic_paths, write_synced
from kb.rules import format_rules, revised_header
from kb.types import Block, Rule
from learner.loop import ClosedLoop, LoopResult
from learner.transitions import FeedbackHooks
from tabletop.calibration import calibration, transition_calibration
from tabletop.plugins import NO_PLUGINS, OWN_COMBINER, OWN_TRAINER, Plugins, combiner_name
from tabletop.plugins import check as check_plugins
from tabletop.recording import Recording
from tabletop.scenario import Scene
from tabletop.seeding import next_seed
from tabletop.settings import RunOptions, RunSettings, blame, resolve, with_learner
from tabletop.summary import RunSummary
from tabletop.trainer_world import TrainerWorld
from tabletop.transition_probe import score_transitions
from tabletop.truth import score_rules


@dataclass
class RunResult:
    summary: dict[str, Any]
    learned_rules: list[Rule]
    loop: LoopResult


def _settings(scene: Scene, run: RunOptions | RunSettings, plugins: Plugins = NO_PLUGINS) -> RunSettings:
    if isinstance(run, RunSettings):
        if plugins.combiner is not None and run.origins.get("combiner") != OWN_COMBINER:
            raise TypeError("a combiner object goes in resolve(scene, options, combiner=...), or with RunOptions")
        if plugins.trainer is not None and run.origins.get("trainer") != OWN_TRAINER:
            raise TypeError("a trainer of your own goes in resolve(scene, options, trainer=...), or with RunOptions")
        settings = run
    else:
        settings = resolve(scene, run, combiner=plugins.combiner, trainer=plugins.trainer)
        if plugins.learner is not None:
            settings = with_learner(settings, plugins.learner)
    check_plugins(plugins, settings.combiner_spec)
    return settings


def recording_id(scene: Scene, run: RunOptions | RunSettings) -> str:
    """The recording id of a run (``RunSettings.recording_id``)."""
    return _settings(scene, run).recording_id()


def check_run(scene: Scene, options: RunOptions) -> dict[str, Any]:
    """Raise the ``InputError`` that ``run_scene`` would raise for these options, without running;
    else what would run: ``{"physics": mode, "trainer": preset or None}`` as ``summary.json`` says."""
    return resolve(scene, options).what_ran()


def run_scene(scene: Scene, run: RunOptions | RunSettings, *, telemetry=None,
              plugins: Plugins = NO_PLUGINS) -> RunResult:
    """Run the closed loop on ``scene`` and score its rules against the probed truth: over cells
    (CONTRACT 6) and over transitions (6b, with the outcome accuracy of 6c). ``plugins``: a trainer,
    combiner or learner of one's own in place of the named ones (``tabletop.plugins``).

    ``wall_time_s`` is the closed loop's own time; the scoring probes (cached per
    process) are reported apart as ``probe_time_s``.
    """
    from tabletop.sim.simulator import Simulator  # MuJoCo only when a run really starts

    settings = _settings(scene, run, plugins)
    config, physics = settings.config, settings.physics
    loop_seed, trainer_seed, sim_seeds = seed_streams(settings.seed)

    probe_start = time.perf_counter()
    truth = probe_truth(scene, settings.probe_trials, settings.seed)
    transitions = transition_truth(scene, settings.probe_trials, settings.seed)
    probe_time = time.perf_counter() - probe_start
    start = time.perf_counter()
    make_feedback = plugins.make_feedback() or _feedback(scene, settings, truth, trainer_seed)
    recording = telemetry is not None and telemetry.enabled
    observer = _Recorder(telemetry) if recording else None

    def make_env(blocks: tuple[Block, ...]):
        # Only the scenario's own blocks are drawn in 3-D: the variations of Algorithm 1
        # have other attributes under the same names, so their poses would mislead.
        own = recording and blocks == scene.blocks
        seed = next_seed(sim_seeds)  # one stream per scene, in creation order
        sim = Simulator(scene.with_blocks(blocks), seed=seed,
                        frame_callback=observer.frame if own else None, **physics)
        return _RecordedEnv(sim, observer) if own else sim

    if recording:
        from tabletop.sim.geometry import TABLE_HALF_EXTENTS, TABLE_TOP_Z, block_geometry
        telemetry.log_scene([block_geometry(b) for b in scene.blocks], TABLE_HALF_EXTENTS, TABLE_TOP_Z)

    loop = ClosedLoop(scene, make_env=make_env, known_rules=scene.known_rules, config=config,
                      rng=np.random.default_rng(loop_seed),
                      make_feedback=make_feedback, combiner=settings.combiner(), observer=observer,
                      learn=plugins.learner)
    result = loop.run()

    # the final KB is scored: the known rules physics did not contradict (``learner.revision``), plus the learned
    final = list(result.final_known) + result.learned_rules
    precision, recall, f1 = score_rules(final, scene, truth)
    over_transitions = score_transitions(final, transitions, learned=result.learned_rules)
    calibration_error, calibration_cells = calibration(final, truth)
    over_transitions["transition_calibration_error"], transition_cells = transition_calibration(final, transitions)
    own = result.scene_episodes[0] if result.scene_episodes else 0  # the scenario's own scene, first phase
    summary = RunSummary(
        scenario=scene.name, seed=settings.seed, physics=config.physics,
        trainer="custom" if plugins.trainer is not None else settings.trainer,
        combiner=settings.options.combiner if plugins.combiner is None else combiner_name(settings.combiner_spec),
        first_plan=result.first_plan, first_plan_succeeded=result.first_plan_succeeded, failures=result.failures,
        learned_rules=[r.text for r in result.learned_rules],
        final_plan=result.final_plan, final_plan_succeeded=result.final_plan_succeeded,
        goal_reachable=result.goal_reachable, rule_precision=precision, rule_recall=recall, rule_f1=f1,
        physics_trials=result.physics_trials, episodes=result.episodes, feedback_signals=result.feedback_signals,
        wall_time_s=round(time.perf_counter() - start, 3), learner=result.learner,
        physics_failures=result.physics_failures, **over_transitions,
        calibration_error=calibration_error,
        probe_time_s=round(probe_time, 3),
        exploration=config.exploration if config.learner_kind == "relational" else None,
        rule_source=config.rule_source, rule_language=config.rule_language,
        learning_trials=result.learning_trials, physics_budget=result.physics_budget,
        physics_budget_reached=result.physics_budget_reached, predicted_puts=result.predicted_puts,
        advice_vetoes=result.advice_vetoes,
        trials_to_rules=trials_to_rules(result.rule_history, f1, scene, truth, known=result.final_known),
        rounds=result.rounds, faults=result.faults, plans=result.plans,
        known_rules=[r.text for r in scene.known_rules], revised_rules=result.revised_rules,
        revision_trials=result.revision_trials,
        refutation_trials=result.refutation_trials,
        success_rates=result.success_rates, rate_trials=result.rate_trials, replans=result.replans,
        survey_trials=result.survey_trials,
        truly_forbidden_cells=sum(c["forbidden"] for c in truth["cells"]), cells=len(truth["cells"]),
        truly_forbidden_transitions=sum(r["forbidden"] for r in transitions["rows"]),
        transitions=len(transitions["rows"]),
        # the scenario's own scene in the first learning phase (the paper's Figures 2 and 3),
        # comparable across seeds; the variations after it differ from seed to seed. Its episodes are
        # those the learner ran on it (a learning function of one's own may run other than config.episodes)
        learning_curve=downsample(result.episode_rewards[:own], 50),
        learning_curve_episodes=own,
        episodes_to_goal=episodes_to_goal(result.episode_goals[:own]),
        utility_table=[[label, value] for label, value in result.utility_rows[:12]],
        calibration_cells=calibration_cells, transition_calibration_cells=transition_cells,
    ).as_dict()
    return RunResult(summary, result.learned_rules, result)


def trials_to_rules(history: list[tuple[int, tuple[str, ...]]], final_f1: float, scene: Scene, truth: dict,
                    known: list[Rule] | None = None) -> int | None:
    """Physics trials until the rules induction would give (checked after each scene of learning, and
    the rules adopted at the end of each learning phase, after the trials that tried them), with
    the ``known`` rules (default: the scenario's; a run passes the known rules of its final KB), first
    scored the run's final rule F1; None when learning never got there (or never ran), and when the
    final F1 is below 1.0 and no higher than the scenario's known rules score alone: learning that
    raised nothing (learned nothing, say) reaches it at trial 0, which would read as the best score
    there is. (A run that only dropped a wrong known rule raised it.)"""
    if final_f1 < 1.0 and final_f1 <= score_rules(list(scene.known_rules), scene, truth)[2]:
        return None
    known = list(scene.known_rules) if known is None else list(known)
    scores: dict[tuple[str, ...], float] = {}
    for trials, texts in history:
        if texts not in scores:
            rules = [Rule(t, origin="learned") for t in texts]
            scores[texts] = score_rules(known + rules, scene, truth)[2]
        if scores[texts] >= final_f1:
            return trials
    return None


def run_to_dir(scene: Scene, out: Path, run: RunOptions | RunSettings, *, plugins: Plugins = NO_PLUGINS,
               then: Callable[[], object] | None = None) -> dict[str, Any]:
    """``run_scene`` plus the output files of CONTRACT section 4; returns the summary. ``plugins`` and
    ``then``: as ``write_run``'s."""
    return write_run(scene, out, run, plugins=plugins, then=then).summary


RUN_FILES = ("learned.lp", "learning_curve.png", "summary.json")  # and the recording


def write_run(scene: Scene, out: Path, run: RunOptions | RunSettings, *, plugins: Plugins = NO_PLUGINS,
              then: Callable[[], object] | None = None) -> RunResult:
    """``run_to_dir`` with the whole result.

    The folder is locked for the run (``kb.files.output_folder``: a second writer is refused) and
    cleared of the temporary files a killed run left. The outputs appear together at the end:
    written as temporary files, then renamed, ``summary.json`` last; a failed write (a full disk)
    or an interrupt (Ctrl-C, SIGTERM) before the renames leaves none of them, no temporary file, and
    the folder as it was (removed again when this run made it); one during the renames waits until
    they are done (``kb.files.atomic_paths``), so it leaves all of them, and ``then`` (the command's
    note that its outputs are in place) runs before it arrives."""
    out = Path(out)
    settings = _settings(scene, run, plugins)  # bad input fails here, before the folder exists
    # a viewer that cannot start is bad input too: found before the folder is made
    recording = Recording(settings.rerun, out, settings.recording_id(), blame=blame(settings.options, "rerun"))
    with recording.writing(RUN_FILES) as rec:
        result = run_scene(scene, settings, telemetry=rec.open(), plugins=plugins)
        rec.close()
        with atomic_paths(out / "learned.lp", out / "learning_curve.png", out / "summary.json",
                          first=rec.commit, then=then) as (rules_tmp, curve_tmp, summary_tmp):
            write_synced(rules_tmp, format_rules(result.learned_rules, revised_header(result.loop.revised_rules)))
            _plot_curve(result.loop.episode_rewards, scene.name, curve_tmp, scenes=result.loop.scene_episodes,
                        per_scene=settings.config.episodes)
            write_synced(summary_tmp, json.dumps(result.summary, indent=2) + "\n")
    return result


GOAL_WINDOW = 10  # episodes in a row that must all reach the goal for it to count as reached reliably


def episodes_to_goal(goals: list[bool | None], window: int = GOAL_WINDOW) -> int | None:
    """The first episode (1-based) from which the goal was reached in ``window`` episodes in a row;
    None when that never happened, or when the learner did not say which episodes reached it."""
    run = 0
    for i, reached in enumerate(goals):
        if reached is None:
            return None
        run = run + 1 if reached else 0
        if run == window:
            return i - window + 2
    return None


def downsample(values: list[float], points: int) -> list[float]:
    """Means of ``points`` equal chunks (for compact learning curves in summaries)."""
    if len(values) <= points:
        return [round(v, 3) for v in values]
    chunks = np.array_split(np.asarray(values, dtype=float), points)
    return [round(float(c.mean()), 3) for c in chunks]


@lru_cache(maxsize=32)
def _probe_cached(scene: Scene, trials: int, seed: int, refine: int) -> str:
    from tabletop.probe import probe
    return json.dumps(probe(scene, trials=trials, seed=seed, refine=refine))


def probe_truth(scene: Scene, trials: int, seed: int, refine: int = 0) -> dict[str, Any]:
    """The probed truth for scoring; cached per scene so repeated runs in a process probe once.
    ``refine``: ``tabletop.probe.probe``'s (the uncertain cells tried again, that many trials in all)."""
    return json.loads(_probe_cached(scene, trials, seed, refine))


@lru_cache(maxsize=32)
def _transitions_cached(scene: Scene, trials: int, seed: int, refine: int) -> str:
    from tabletop.transition_probe import probe_transitions
    return json.dumps(probe_transitions(scene, trials=trials, seed=seed, refine=refine))


def transition_truth(scene: Scene, trials: int, seed: int, refine: int = 0) -> dict[str, Any]:
    """The probed transitions for scoring (CONTRACT 6b, 6c; ``tabletop.transition_probe``); cached per
    scene as ``probe_truth`` is, ``refine`` as there."""
    return json.loads(_transitions_cached(scene, trials, seed, refine))


def seed_streams(seed: int) -> list[np.random.SeedSequence]:
    """A run's three independent streams of ``seed``: the loop's, the trainers', the simulators'."""
    return np.random.SeedSequence(seed).spawn(3)


def _feedback(scene: Scene, settings: RunSettings, truth: dict, seed: np.random.SeedSequence
              ) -> Callable[[tuple[Block, ...]], FeedbackHooks] | None:
    """A factory of trainers per scene variation, when a trainer takes part."""
    from feedback import HumanModel, Transition

    if settings.trainer_params is None:  # nobody, or nobody listens: the trainer would only cost effort
        return None
    make_trainer = trainers(scene, settings, truth, seed)

    def make_feedback(blocks: tuple[Block, ...]) -> FeedbackHooks:
        return FeedbackHooks(trainer=make_trainer(blocks), human=HumanModel(), transition_type=Transition)

    return make_feedback


def trainers(scene: Scene, settings: RunSettings, truth: dict | None, seed: np.random.SeedSequence
             ) -> Callable[[tuple[Block, ...]], Any]:
    """The bundled ``feedback.Trainer`` of ``settings`` for each scene variation's blocks, each with its own
    stream of ``seed`` (in creation order). ``truth``: the scene's probe, reused when it has no hidden
    rules (None: probed here)."""
    from feedback import Trainer

    params = settings.trainer_params
    # What physics alone does (the hidden rules switched off): a person's commonsense
    # knows that, but not the hidden rules it was not told.
    physical = truth if truth is not None and not scene.hidden_rules else probe_truth(
        replace(scene, hidden_rules=()), settings.probe_trials, settings.seed)
    world = TrainerWorld(scene, physical, settings.trainer_knows)

    def make_trainer(blocks: tuple[Block, ...]) -> Trainer:
        view = world.for_blocks(blocks)
        rng = np.random.default_rng(seed.spawn(1)[0])  # one stream per scene, in creation order
        return Trainer(params, scene.goal, rng, distance=view.distance, forbidden=view.forbidden,
                       foresee=view.foresee)

    return make_trainer


RESET_GAP_S = 0.04
"""Simulated time between a put's settled end and the layout after the next reset in a recording: more
than one pose frame (``tabletop.telemetry.POSE_RATE_HZ``), in whole milliseconds as MuJoCo's steps are."""


class _Recorder:
    """The loop's observer during a recorded run: the telemetry, plus what needs the simulator.

    ``sim_time`` stays monotonic across the simulator's resets, so the 3-D view
    plays every physics-executed put of the scenario's scene in order.
    """

    def __init__(self, telemetry) -> None:
        self.telemetry = telemetry
        self._offset = 0.0
        self._last_raw = 0.0
        self.sim_time = 0.0

    def __getattr__(self, name: str):
        return getattr(self.telemetry, name)

    def frame(self, sim_time: float, poses: dict[str, list[float]], *, force: bool = False) -> None:
        if sim_time < self._last_raw:  # the simulator was reset: continue the timeline
            self._offset = self.sim_time
        self._last_raw = sim_time
        self.sim_time = self._offset + sim_time
        self.telemetry.set_time(sim_time=self.sim_time)
        self.telemetry.log_poses(poses, force=force)

    def reset_frame(self, poses: dict[str, list[float]]) -> None:
        """The layout after a simulator reset, one pose frame after the last put's end: at the same time
        it hid the put's settled pose (a failure's highlight framed an empty table)."""
        self._offset, self._last_raw = self.sim_time + RESET_GAP_S, 0.0  # the physics clock restarts
        self.sim_time = self._offset
        self.telemetry.set_time(sim_time=self.sim_time)
        self.telemetry.log_poses(poses, force=True)

    def capture(self, env, label: str) -> None:
        render = getattr(env, "render", None)
        rgb = render() if render is not None else None
        if rgb is not None:
            self.telemetry.log_image("world/camera", rgb)


class _RecordedEnv:
    """A simulator whose settled poses after every put go to the recording."""

    recolour = None  # the recorded scene keeps its colours: no survey may repaint it (learner.tabletops)

    def __init__(self, sim, recorder: _Recorder) -> None:
        self._sim = sim
        self._recorder = recorder

    def __getattr__(self, name: str):
        return getattr(self._sim, name)

    def reset(self, state=None):
        result = self._sim.reset(state)
        self._recorder.reset_frame({**self._sim.poses(), "gripper": self._sim.gripper_pose()})
        return result

    def execute(self, action):
        outcome = self._sim.execute(action)
        self._recorder.frame(self._recorder._last_raw, {**outcome.poses, "gripper": self._sim.gripper_pose()},
                             force=True)
        return outcome


def _plot_curve(rewards: list[float], title: str, path: Path, *, scenes: list[int], per_scene: int) -> None:
    """Reward per episode with a moving average, as the paper's Figures 2 and 3.

    Dotted lines separate the scenes Q-learning ran on (the scenario's own scene first,
    then Algorithm 1's variations; ``scenes``: the episodes of each), where the curve starts again from scratch;
    the axis says how many episodes a scene had when all had as many (``per_scene`` when none ran).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    if rewards:
        x = np.arange(1, len(rewards) + 1)
        ax.plot(x, rewards, lw=0.6, alpha=0.4, label="reward per episode")
        window = max(1, min(50, len(rewards) // 10))
        smooth = np.convolve(rewards, np.ones(window) / window, mode="valid")
        ax.plot(x[window - 1:], smooth, lw=1.6, label=f"moving average ({window})")
        for start in np.cumsum(scenes[:-1]):
            if 0 < start < len(rewards):
                ax.axvline(int(start) + 0.5, color="grey", lw=0.6, ls=":")
        ax.legend(loc="lower right", fontsize=8)
    counts = set(scenes) or {per_scene}
    each = f"{counts.pop()} per scene; " if len(counts) == 1 else ""
    ax.set_xlabel(f"episode ({each}scenario's scene first, then its variations)")
    ax.set_ylabel("reward")
    ax.set_title(f"learning curve: {title}")
    fig.tight_layout()
    image = io.BytesIO()
    try:
        fig.savefig(image, format="png")
    finally:
        plt.close(fig)
    write_synced(path, image.getvalue())  # a temporary name of write_run's: renamed with the others
