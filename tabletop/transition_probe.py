"""The ground truth over transitions (CONTRACT sections 6b, 6c): which puts physics and the hidden
rules really forbid in a state, and where the moved block really ends.

What is probed:

* block sets: the scenario's own blocks, then ``VARIATIONS`` attribute variations (every block
  keeps its name and gets a colour, shape and size drawn from the scene's ``[space]``, seeded;
  duplicates dropped), as Algorithm 1 draws them;
* states of each block set: every blocks-world state up to ``FULL_STATES_UP_TO`` blocks (13 of
  3 blocks, 73 of 4, 501 of 5), beyond that ``SAMPLED_STATES`` distinct ones drawn (seeded) so that
  every number of towers from 2 to n is as likely; only states with two towers or more (else no
  put onto a block exists), and only states whose towers physics can hold: each tower of two or
  more blocks is laid out alone on the table (``trials`` times, stopped once the majority is
  decided), each block up to the probe's jitter off the centre of the one below (as the puts that
  would build it release it), and stands when it reads back as laid out in a majority (a block on a
  triangle slides off, a cube balanced on a ball rolls off: states with one are dropped); the put
  trials below start from the state laid out exactly centred, so they measure the put, not the layout;
* transitions: in each state, every put of a clear block onto another clear block (not onto the
  table).

A transition is *truly forbidden* when x does not stay on y in a majority of ``trials`` puts
(``success_rate < 0.5``; a tie gets one trial more, as in ``tabletop.probe``); its ``outcome`` is
the state after the most frequent outcome (ties: one that left x on y first).

Physics is shared where it cannot differ: colour never changes the physics (only the hidden
rules' verdicts), so the physics of a put is keyed by the moved block's geometry (shape, size), the
geometries of the tower under and including the target (bottom to top) and the hidden rules'
verdict in that state (``kb.transitions.TransitionJudge``: one ground program per block set, one
solve per state). Each key is executed ``trials`` times in MuJoCo, seeded, with the probe's jitter
(``tabletop.sim.params.PROBE_JITTER``, or the scenario's when larger) and the scenario's friction and
mass variation: x on the table beside the target tower, every other block of the
model parked on the floor far from the table (as ``tabletop.probe`` does with cells). The model is
one with every geometry of the space as often as the scene has blocks when that is at most
``UNIVERSAL_MODEL_BLOCKS`` blocks (one compile hosts every key), else block sets' own (the first
set's whose state needs it, then another's where a key needs geometries no model has). The
outcome read back is mapped onto every transition of the key (where x and each tower block ended).
So x starts from the table even where it stands on a tower in the state (an assumption: lifting
the top block off a tower leaves the rest as it was), and the other towers of the state take no
part.

Up to ``FULL_STATES_UP_TO`` blocks every state of every block set is probed (CONTRACT 6b), whatever
it costs (measured in docs/loop.md: seconds). Beyond, the sample is capped (the cost of a run's
scoring): at most ``MAX_TRANSITIONS`` transitions, ``MAX_KEYS`` physics keys and ``MAX_MODELS``
compiled models. States are taken first in a seeded order (the own block set's, then the
variations' in turn) until ``SEEDED_SHARE`` of the keys are used, then those that need the fewest
new keys per transition (ties in the seeded order) until nothing more fits; a state that would pass
a cap is skipped whole. So a scene of more blocks costs at most ``MAX_KEYS * trials`` puts plus the
tower layouts, however many states it has. Caps passed to ``probe_transitions`` apply at any size. The figures of one probe (``physics_trials``,
``layouts``, ``keys``, ``models``, ``wall_time_s``, the states kept, dropped as unstable and skipped
by the caps) come with the result; docs/loop.md ("Scoring over transitions") has measured ones.
"""

from __future__ import annotations

import itertools
import sys
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from kb.transitions import OutcomePredictor, TransitionJudge, forbidden_transitions
from kb.types import TABLE, Action, Block, Goal, Rule, State
from tabletop.scenario import Scene
from tabletop.seeding import next_seed
from tabletop.sim.params import PROBE_JITTER, physics_params
from tabletop.truth import precision_recall_f1

FULL_STATES_UP_TO = 5   # every state of up to this many blocks
SAMPLED_STATES = 200    # states drawn per block set beyond that
VARIATIONS = 10         # attribute variations of the scene's blocks, besides the blocks themselves
# Caps of the sampled states (scenes of more than FULL_STATES_UP_TO blocks):
MAX_TRANSITIONS = 3000  # transitions probed at most
MAX_KEYS = 80           # distinct put physics at most (each executed `trials` times)
SEEDED_SHARE = 0.5      # of MAX_KEYS, spent in the seeded order before the states needing the fewest new keys
MAX_MODELS = 3          # simulators (compiled models) at most; a state whose physics none hosts is skipped
UNIVERSAL_MODEL_BLOCKS = 12  # a model with every geometry of the space as often as the scene has blocks, if this small
LAYOUT_ATTEMPTS = 3     # layouts tried per trial before a tower that fell as laid out counts as a failure

Geometry = tuple[str, str]  # shape, size


@dataclass(frozen=True)
class PutKey:
    """What decides a transition's physics: the moved geometry, the target tower's geometries
    (bottom to top, the target last) and the hidden rules' verdict in the state."""

    moved: Geometry
    tower: tuple[Geometry, ...]
    forbidden_by_rules: bool


@dataclass(frozen=True)
class _Candidate:
    index: int                                      # the block set
    state: State
    puts: list[tuple[Action, tuple[str, ...]]]      # with the target's tower
    shapes: frozenset[tuple[Geometry, tuple[Geometry, ...]]]  # the puts' geometries


@dataclass(frozen=True)
class _Transition:
    blocks: int            # index of the block set
    state: State
    action: Action
    tower: tuple[str, ...]  # the target's tower, bottom to top (the target last)
    key: PutKey


def all_states(names: Sequence[str]) -> Iterator[State]:
    """Every blocks-world state of ``names`` (towers on the table), each once."""
    for towers in _partitions(list(names)):
        yield _state(towers)


def _partitions(names: list[str]) -> Iterator[list[list[str]]]:
    if not names:
        yield []
        return
    first, rest = names[0], names[1:]
    for towers in _partitions(rest):
        yield [*towers, [first]]
        for i, tower in enumerate(towers):
            for at in range(len(tower) + 1):
                yield [*towers[:i], [*tower[:at], first, *tower[at:]], *towers[i + 1:]]


def _state(towers: Sequence[Sequence[str]]) -> State:
    return State(tuple((b, TABLE if i == 0 else tower[i - 1]) for tower in towers for i, b in enumerate(tower)))


def sample_states(names: Sequence[str], count: int, rng: np.random.Generator) -> list[State]:
    """``count`` distinct states of ``names`` with two towers or more (fewer if there are not that
    many), drawn so that every number of towers from 2 to n is as likely: then a random order of the
    blocks cut into that many towers at random. States with many towers hold the most transitions
    and their short towers share physics; a uniform draw over all states would mostly give a few
    tall towers (of 10 blocks, 3 or 4)."""
    n = len(names)
    found: dict[State, None] = {}
    if n < 2:
        return []
    for _ in range(count * 20):
        if len(found) >= count:
            break
        k = int(rng.integers(2, n + 1))
        order = [names[i] for i in rng.permutation(n)]
        cuts = sorted(int(c) + 1 for c in rng.choice(n - 1, size=k - 1, replace=False))
        bounds = [0, *cuts, n]
        found.setdefault(_state([order[a:b] for a, b in itertools.pairwise(bounds)]))
    return list(found)


def block_sets(scene: Scene, variations: int, rng: np.random.Generator) -> list[tuple[Block, ...]]:
    """The scene's blocks, then up to ``variations`` distinct attribute variations from ``[space]``."""
    combos = [(c["color"], c["shape"], c["size"]) for c in scene.space.combinations()]
    sets: dict[tuple[Block, ...], None] = {tuple(scene.blocks): None}
    for _ in range(variations):
        picks = rng.integers(len(combos), size=len(scene.blocks))
        sets.setdefault(tuple(Block(b.name, *combos[int(i)]) for b, i in zip(scene.blocks, picks)))
    return list(sets)


def _puts(state: State) -> list[tuple[Action, tuple[str, ...]]]:
    """Every put of a clear block onto another clear block, with the target's tower."""
    towers = state.towers()
    return [(Action(a[-1], b[-1]), tuple(b)) for a in towers for b in towers if a is not b]


def probe_transitions(scene: Scene, *, trials: int = 2, seed: int = 0, variations: int = VARIATIONS,
                      sampled_states: int = SAMPLED_STATES, max_transitions: int | None = None,
                      max_keys: int | None = None, refine: int = 0) -> dict:
    """The transition truth: ``{"block_sets": [[block, ...], ...], "rows": [...], ...figures}``.

    A row: ``blocks`` (index into ``block_sets``), ``state`` and ``outcome`` (sorted ``on(B,L)``
    atoms), ``action``, ``forbidden``, ``success_rate``, ``trials``. With ``refine`` above ``trials``,
    a put that neither always nor never succeeded is tried again, ``refine`` trials in all (after every
    put's first ``trials``, so the others are unchanged trial for trial; ``tabletop.probe.probe``'s
    ``refine`` for the cells). A put whose trials tie then gets one trial more. ``max_transitions`` and
    ``max_keys`` (None: ``MAX_TRANSITIONS`` and ``MAX_KEYS`` where states are sampled, else no cap) cap
    what is probed.
    """
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    if refine < 0:
        raise ValueError(f"refine must be >= 0, got {refine}")
    started = time.perf_counter()
    plan_seq, sim_seq = np.random.SeedSequence([seed, 6]).spawn(2)
    rng = np.random.default_rng(plan_seq)
    sets = block_sets(scene, variations, rng)
    sampled = len(scene.blocks) > FULL_STATES_UP_TO  # else every state of every set, uncapped
    if max_transitions is None:
        max_transitions = MAX_TRANSITIONS if sampled else sys.maxsize
    if max_keys is None:
        max_keys = MAX_KEYS if sampled else sys.maxsize
    bench = _Bench(scene, sets, sim_seq, trials, max_models=MAX_MODELS if sampled else sys.maxsize)
    selection = _Selection(scene, sets, bench, max_transitions)
    selection.choose(selection.candidates(sampled_states, rng), max_keys)
    results = _tally(bench, selection.keys, trials, refine)
    rows = []
    for t in selection.chosen:
        tally = results[t.key]
        rate = tally.successes / tally.trials
        rows.append({"blocks": t.blocks, "state": t.state.atoms(), "action": str(t.action),
                     "forbidden": rate < 0.5, "success_rate": rate, "trials": tally.trials,
                     "outcome": _apply_relative(t, tally.outcome()).atoms()})
    return {"block_sets": [[b.attributes() | {"name": b.name} for b in blocks] for blocks in sets],
            "rows": rows, "seed": seed, "jitter": bench.jitter, "states": selection.states,
            "states_dropped": selection.dropped, "states_skipped": selection.skipped, "keys": len(selection.keys),
            "physics_trials": sum(r.trials for r in results.values()),
            "layouts": bench.layouts, "models": len(bench.sims), "wall_time_s": round(time.perf_counter() - started, 3)}


class _Selection:
    """The states a probe takes, within its caps (the module's docstring): each state whole, with
    every put in it, and the physics keys those puts need."""

    def __init__(self, scene: Scene, sets: Sequence[tuple[Block, ...]], bench: _Bench, max_transitions: int) -> None:
        self.sets, self.bench, self.max_transitions = sets, bench, max_transitions
        self.geometry = [{b.name: (b.shape, b.size) for b in blocks} for blocks in sets]
        self.judges = [TransitionJudge(blocks, scene.hidden_rules) for blocks in sets]
        self.seen: set[tuple[Geometry, tuple[Geometry, ...]]] = set()  # the keys' geometries, either verdict
        self.chosen: list[_Transition] = []
        self.keys: dict[PutKey, _Transition] = {}
        self.dropped = 0  # states whose towers physics did not hold
        self.skipped = 0  # states left out by the caps

    @property
    def states(self) -> int:
        return len({(t.blocks, t.state) for t in self.chosen})

    def candidates(self, sampled_states: int, rng: np.random.Generator) -> list[list[_Candidate]]:
        """Every candidate state of each block set, in a seeded order: all of them up to
        ``FULL_STATES_UP_TO`` blocks, else ``sampled_states`` drawn; only those with two towers or more."""
        per_set = []
        for index, blocks in enumerate(self.sets):
            names = [b.name for b in blocks]
            states = (list(all_states(names)) if len(names) <= FULL_STATES_UP_TO
                      else sample_states(names, sampled_states, rng))
            states = [s for s in states if len(s.towers()) > 1]
            where = self.geometry[index]
            found = []
            for i in rng.permutation(len(states)):
                state = states[int(i)]
                puts = _puts(state)
                found.append(_Candidate(index, state, puts, frozenset(
                    (where[a.block], tuple(where[b] for b in tower)) for a, tower in puts)))
            per_set.append(found)
        return per_set

    def choose(self, per_set: list[list[_Candidate]], max_keys: int) -> None:
        """First in the seeded order (the own block set's, then the variations' in turn), up to a
        share of the keys; then the states that need the fewest new keys per transition first (ties
        in the seeded order), until nothing more fits."""
        remaining = [c for c in itertools.chain(per_set[0], _interleave([iter(x) for x in per_set[1:]]))
                     if self.take(c, int(max_keys * SEEDED_SHARE)) is None]
        progress = True
        while progress and remaining:
            remaining.sort(key=lambda c: len(c.shapes - self.seen) / len(c.puts))
            progress, left = False, []
            for c in remaining:
                taken = self.take(c, max_keys)
                if taken is None:
                    left.append(c)
                progress = progress or bool(taken)
            remaining = left
        self.skipped = len(remaining)

    def take(self, c: _Candidate, key_cap: int) -> bool | None:
        """Take the state if it fits the caps and stands: True taken, False dropped, None skipped."""
        if len(self.chosen) + len(c.puts) > self.max_transitions or len(self.keys) + len(c.shapes - self.seen) > key_cap:
            return None  # by its geometries alone, before the hidden rules' verdicts are asked
        where = self.geometry[c.index]
        group = [_Transition(c.index, c.state, action, tower, PutKey(
            where[action.block], tuple(where[b] for b in tower), self.judges[c.index].forbids(c.state, action)))
            for action, tower in c.puts]
        new = {t.key for t in group} - self.keys.keys()
        if len(self.keys) + len(new) > key_cap:
            return None
        if not self.bench.hostable(c.index, [[k.moved, *k.tower] for k in new]
                                   + [[where[b] for b in tower] for tower in c.state.towers()]):
            return None  # its physics would need one more model than the cap
        if not all(self.bench.stands(c.index, tuple(where[b] for b in tower)) for tower in c.state.towers()):
            self.dropped += 1
            return False
        self.chosen.extend(group)
        for t in group:
            self.keys.setdefault(t.key, t)
            self.seen.add((t.key.moved, t.key.tower))
        return True


def _tally(bench: _Bench, keys: dict[PutKey, _Transition], trials: int, refine: int) -> dict[PutKey, _Tally]:
    """Each key's trials: ``trials`` each, then the uncertain ones again up to ``refine`` (in the same
    order), last one trial more for a tie."""
    results = {key: bench.put(t.blocks, key) for key, t in keys.items()}
    for key, t in keys.items():
        if refine > trials and 0 < results[key].successes < trials:
            results[key] = results[key].plus(bench.put(t.blocks, key, refine - trials))
    for key, t in keys.items():
        if 2 * results[key].successes == results[key].trials:
            results[key] = results[key].plus(bench.put(t.blocks, key, 1))
    return results


def _interleave(iterators: Sequence[Iterator]) -> Iterator:
    """One item of each in turn, until all are exhausted."""
    live = list(iterators)
    done = object()
    while live:
        for it in list(live):
            item = next(it, done)
            if item is done:
                live.remove(it)
            else:
                yield item


class _Bench:
    """The probe's physics: simulators of block sets, each key run on one that has blocks of its
    geometries (a new simulator, of the key's own block set, only when none has: building a model
    costs more than a put)."""

    def __init__(self, scene: Scene, sets: Sequence[tuple[Block, ...]], seeds: np.random.SeedSequence,
                 trials: int, max_models: int = MAX_MODELS) -> None:
        self._scene, self._sets, self._seeds, self._trials = scene, sets, seeds, trials
        self.max_models = max_models
        self._settings = physics_params(scene.params.get("physics"), scene.source)
        self.jitter = max(PROBE_JITTER, self._settings.jitter)  # as the cell probe: at least its own
        self.sims: list = []  # (simulator, {name: geometry})
        geometries = sorted({(c["shape"], c["size"]) for c in scene.space.combinations()})
        copies = len(scene.blocks)
        if len(geometries) * copies <= UNIVERSAL_MODEL_BLOCKS:  # one model hosts every key
            self._new_sim(tuple(Block(f"g{i}_{k}", "red", *g) for i, g in enumerate(geometries)
                                for k in range(copies)))
        self._stands: dict[tuple[Geometry, ...], bool] = {}
        self.layouts = 0

    def _find(self, wanted: Sequence[Geometry]) -> tuple[object, list[str]] | None:
        """A simulator and distinct blocks of it with the ``wanted`` geometries, in order; None: none has."""
        for sim, geos in self.sims:
            free = dict(geos)
            names = []
            for g in wanted:
                name = next((n for n, h in free.items() if h == g), None)
                if name is None:
                    break
                names.append(name)
                del free[name]
            else:
                return sim, names
        return None

    def hostable(self, index: int, needs: Sequence[Sequence[Geometry]]) -> bool:
        """Whether these needs of block set ``index`` can run: on the models there are, else on the set's
        own model, built now while there are fewer than ``max_models``."""
        if all(self._find(n) is not None for n in needs if len(n) > 1):
            return True
        if len(self.sims) >= self.max_models:
            return False
        self._new_sim(self._sets[index])
        return True

    def _host(self, index: int, wanted: Sequence[Geometry]) -> tuple[object, list[str]]:
        found = self._find(wanted)
        if found is None:
            self._new_sim(self._sets[index])  # its own blocks have the wanted geometries
            found = self._find(wanted)
            assert found is not None
        return found

    def _new_sim(self, blocks: tuple[Block, ...]) -> None:
        from tabletop.sim.simulator import Simulator

        scene = self._scene
        bench = Scene(name=f"{scene.name}-transitions", blocks=blocks,
                      initial=State.all_on_table(b.name for b in blocks), goal=Goal("stack_all"),
                      space=scene.space, source=scene.source)  # no hidden rules: the key gives the verdict
        sim = Simulator(bench,
                        seed=next_seed(self._seeds), jitter=self.jitter,
                        settle_cap_s=self._settings.settle_cap_s, early_settle=self._settings.early_settle,
                        friction_variation=self._settings.friction_variation,
                        mass_variation=self._settings.mass_variation)  # the scenario's, as the cell probe
        self.sims.append((sim, {b.name: (b.shape, b.size) for b in blocks}))

    def stands(self, index: int, tower: tuple[Geometry, ...]) -> bool:
        """Whether a tower of these geometries (bottom to top) stands when laid out alone: in a
        majority of ``trials`` layouts (stopped once decided); a tower on one that falls falls.
        Each block is laid up to the probe's jitter off the centre of the one below, as the puts
        that would build it release it: a layout that stands only when exactly centred (a cube
        balanced on a ball) is no state the robot could be in."""
        if len(tower) < 2:
            return True
        if any(self._stands.get(tower[:k]) is False for k in range(2, len(tower))):
            self._stands[tower] = False
        if tower not in self._stands:
            sim, names = self._host(index, tower)
            everyone = sim.scene.block_names
            want = State(tuple((b, TABLE) for b in everyone if b not in names) + _state([names]).on)
            parked = [b for b in everyone if b not in names]
            ok = failed = 0
            while ok * 2 <= self._trials and failed * 2 < self._trials:
                if sim.reset(want, home=names, parked=parked, layout_jitter=self.jitter) == want:
                    ok += 1
                else:
                    failed += 1
                self.layouts += 1
            self._stands[tower] = ok * 2 > self._trials
        return self._stands[tower]

    def put(self, index: int, key: PutKey, trials: int | None = None) -> _Tally:
        """Execute the key's put ``trials`` times (the probe's by default): x on the table beside the
        tower, the rest parked; its successes and outcomes."""
        sim, members = self._host(index, [key.moved, *key.tower])
        x, target, tower = members[0], members[-1], members[1:]
        everyone = sim.scene.block_names
        parked = [b for b in everyone if b not in members]
        laid = State(tuple((b, TABLE) for b in everyone if b not in tower) + _state([tower]).on)
        outcomes: Counter[tuple] = Counter()
        successes = 0
        trials = self._trials if trials is None else trials
        for _ in range(trials):
            stand_in = False
            for _attempt in range(LAYOUT_ATTEMPTS):
                after = sim.reset(laid, home=members, parked=parked)
                if after == laid:
                    outcome = sim.execute_as_if(Action(x, target), forbidden=key.forbidden_by_rules)
                    after, stand_in = outcome.state_after, outcome.stand_in
                    break
            # else the tower fell as it was laid out, each time (it stood in the stand check): x stays put
            where = after.as_dict()
            outcomes[tuple(members.index(where[m]) if where[m] in members else None for m in members)] += 1
            successes += where[x] == target and not stand_in  # x stays on y (CONTRACT 6b), not beside it
        return _Tally(successes, trials, outcomes)


@dataclass
class _Tally:
    """A put's trials: successes, and how often each outcome came, relative: per participant (0 the
    moved block, 1.. the tower bottom to top) the participant it rests on (``None``: the table)."""

    successes: int
    trials: int
    outcomes: Counter

    def plus(self, more: _Tally) -> _Tally:
        return _Tally(self.successes + more.successes, self.trials + more.trials, self.outcomes + more.outcomes)

    def outcome(self) -> dict[int, int | None]:
        """The most frequent outcome (ties: the one that leaves x on the tower)."""
        last = max(len(o) for o in self.outcomes) - 1
        best = max(self.outcomes.items(), key=lambda kv: (kv[1], kv[0][0] == last))
        return dict(enumerate(best[0]))


def _apply_relative(t: _Transition, relative: dict[int, int | None]) -> State:
    members = [t.action.block, *t.tower]
    mapping = t.state.as_dict()
    for i, on in relative.items():
        mapping[members[i]] = TABLE if on is None else members[on]
    return State.from_mapping(mapping)


# --- scoring ------------------------------------------------------------------------------------

def truth_block_sets(truth: dict) -> list[tuple[Block, ...]]:
    """The block sets of a transition truth (``probe_transitions``), as its rows' ``blocks`` index them."""
    return [tuple(Block(b["name"], b["color"], b["shape"], b["size"]) for b in blocks)
            for blocks in truth["block_sets"]]


def parse_state(atoms: Sequence[str]) -> State:
    """A row's ``state`` (sorted atoms such as ``on(b1,table)``) as a ``State``."""
    return State(tuple(tuple(a[3:-1].split(",")) for a in atoms))  # "on(B,L)"


def score_transitions(rules: Sequence[Rule], truth: dict, *, learned: Sequence[Rule] | None = None
                      ) -> dict[str, float | None]:
    """``transition_precision``, ``transition_recall``, ``transition_f1`` of ``rules`` against the
    transition truth (``probe_transitions``), and ``outcome_accuracy``: the share of its transitions
    where the causal laws of ``rules`` predict the state physics produced (CONTRACT 6c); ``None``
    when ``learned`` (default: ``rules``) holds no causal law."""
    from kb.rule_kinds import split_rules

    executability, causal, _rates = split_rules(rules)
    learned_causal = causal if learned is None else split_rules(learned)[1]
    sets = truth_block_sets(truth)
    by_set: dict[int, list[tuple[int, State, Action]]] = {}
    for i, row in enumerate(truth["rows"]):
        by_set.setdefault(row["blocks"], []).append((i, parse_state(row["state"]), Action.parse(row["action"])))
    predicted: set[int] = set()
    correct = 0
    for index, items in by_set.items():
        queries = [(s, a) for _, s, a in items]
        for (i, _s, _a), verdict in zip(items, forbidden_transitions(sets[index], executability, queries)):
            if verdict:
                predicted.add(i)
        if learned_causal:
            predictor = OutcomePredictor(sets[index], causal)
            for i, state, action in items:
                guess = predictor.predict(state, action)
                correct += guess is not None and guess.atoms() == truth["rows"][i]["outcome"]
    actual = {i for i, row in enumerate(truth["rows"]) if row["forbidden"]}
    precision, recall, f1 = precision_recall_f1(predicted, actual)
    accuracy = round(correct / len(truth["rows"]), 4) if learned_causal and truth["rows"] else None
    if learned_causal and not truth["rows"]:
        accuracy = 1.0
    return {"transition_precision": precision, "transition_recall": recall, "transition_f1": f1,
            "outcome_accuracy": accuracy}
