"""Tabular Q-learning on ``tabletop/seed-triangle-v0``, choosing only puts the knowledge base allows.

    .venv/bin/python examples/gym_tabular.py [--episodes N] [--kb RULES] [--seed S]

``--kb`` is passed to ``gymnasium.make`` as ``kb=``: a rule file or rule text. Prints
one line: episodes, the mean return of the first and last ten, the return of one
greedy episode after training, and the wall time.
"""

import argparse
import time
from collections import defaultdict

import gymnasium as gym
import numpy as np

import tabletop  # noqa: F401  (registers the tabletop/<scenario>-v0 ids)
from kb.errors import InputError


def episode(env, q, rng, seed, epsilon, alpha=0.5, gamma=0.95):
    """One episode of epsilon-greedy Q-learning over info["kb_action_mask"]; its return."""
    obs, info = env.reset(seed=seed)
    state, total, done = tuple(obs["on"]), 0.0, False
    while not done:
        allowed = np.flatnonzero(info["kb_action_mask"])
        best = allowed[np.argmax(q[state][allowed])]
        action = rng.choice(allowed) if rng.random() < epsilon else best
        obs, reward, terminated, truncated, info = env.step(action)
        after, later = tuple(obs["on"]), np.flatnonzero(info["kb_action_mask"])
        future = 0.0 if terminated or not later.size else gamma * q[after][later].max()
        q[state][action] += alpha * (reward + future - q[state][action])
        state, total, done = after, total + reward, terminated or truncated
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--kb", default=None, help="rule file or rule text, passed as kb=")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    start = time.perf_counter()
    try:
        env = gym.make("tabletop/seed-triangle-v0", kb=args.kb, max_episode_steps=10)
    except InputError as error:  # a missing or bad rule file: one line, as the tabletop commands say it
        parser.exit(2, f"error: {error}\n")
    q = defaultdict(lambda: np.zeros(env.action_space.n))
    rng = np.random.default_rng(args.seed)
    returns = [episode(env, q, rng, args.seed + k, epsilon=0.2) for k in range(args.episodes)]
    greedy = episode(env, q, rng, args.seed + args.episodes, epsilon=0.0)
    print(f"episodes {args.episodes}  first-10 mean {np.mean(returns[:10]):.1f}  "
          f"last-10 mean {np.mean(returns[-10:]):.1f}  greedy return {greedy:.1f}  "
          f"wall {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
