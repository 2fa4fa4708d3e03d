"""A vetoed put is never filed in the relational learner's outcome model (not even as an unattempted
put: it was never tried), so it is never evidence."""
from __future__ import annotations

from feedback import HumanModel, Transition
from kb.types import Action
from learner.memory import TransitionMemory
from learner.outcomes import OutcomeModel
from learner.relational import RelationalSource
from learner.transitions import FeedbackHooks, PhysicsBudget
from tests.learner.symbolic_env import SymbolicEnv
from tests.learner.test_loop import SEED, VetoingTrainer, on_triangle


def test_a_vetoed_step_files_nothing():
    trainer = VetoingTrainer(SEED.blocks)
    model = OutcomeModel()
    env = SymbolicEnv(SEED.blocks, SEED.goal, on_triangle)
    source = RelationalSource(env, SEED.blocks, SEED.goal, TransitionMemory(), model, PhysicsBudget(),
                              feedback=FeedbackHooks(trainer=trainer, human=HumanModel(), transition_type=Transition),
                              heed_advice="always")
    source.start_episode(SEED.initial)
    observed = source.step(SEED.initial, Action("b3", "b2"))  # onto the triangle: vetoed
    assert observed.vetoed and not observed.physical
    assert model._evidence == {}  # no trial, no unattempted put, no evidence of any kind
