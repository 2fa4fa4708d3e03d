"""Simulated human feedback: a seeded non-expert trainer, TAMER's H-hat, and reward combiners.

Pure, seeded and symbolic: this package imports only numpy, the standard library
and ``kb.types`` / ``kb.errors``. The learner feeds each physics-executed put to a
``Trainer`` as a ``Transition``, folds the ``FeedbackEvent``s it returns into a
``HumanModel``, and lets a ``Combiner`` mix H with the environment's reward.
"""

from __future__ import annotations

from feedback.combiners import (
    COMBINER_CLASSES,
    COMBINERS,
    ActionBiasing,
    Adaptive,
    Combiner,
    ControlSharing,
    EnvOnly,
    HumanOnly,
    PolicyShaping,
    QAugmentation,
    RewardShaping,
    make_combiner,
)
from feedback.events import FeedbackEvent, Signal, Transition
from feedback.human_model import HumanModel
from feedback.judgment import Judgment, judge
from feedback.policies import boltzmann, epsilon_greedy, feedback_optimality, greedy
from feedback.trainer import Trainer
from feedback.trainer_params import DEFAULT_PRESET, PRESETS, TrainerParams, make_trainer_params

__all__ = [
    "COMBINERS", "COMBINER_CLASSES", "DEFAULT_PRESET", "PRESETS",
    "ActionBiasing", "Adaptive", "Combiner", "ControlSharing", "EnvOnly", "FeedbackEvent", "HumanModel",
    "HumanOnly", "Judgment", "PolicyShaping", "QAugmentation", "RewardShaping", "Signal", "Trainer",
    "TrainerParams", "Transition",
    "boltzmann", "epsilon_greedy", "feedback_optimality", "greedy", "judge", "make_combiner",
    "make_trainer_params",
]
