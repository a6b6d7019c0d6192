"""Recording experience for replay tests (at generation time only, never when grading).

The recorded ``(state, action, nextState, reward)`` sequences are stored in the test
files, so grading never depends on a random number generator, a Python version or a
platform. Recording uses its own ``random.Random(seed)``: the same spec records the same
sequence everywhere.
"""

from __future__ import annotations

import random

from autograder.protocol import encode_state


def record_gridworld(mdp, seed: int, steps: int) -> list:
    """Explore ``mdp`` with uniformly random legal actions for ``steps`` transitions.

    An episode that reaches the terminal state starts again from the start state. The
    outcome of each action follows the MDP's noise.
    """
    from environments.gridworld import GridworldEnvironment

    rng = random.Random(seed)
    environment = GridworldEnvironment(mdp, rng=rng)
    transitions: list = []
    while len(transitions) < steps:
        state = environment.getCurrentState()
        actions = environment.getPossibleActions(state)
        if not actions:
            environment.reset()
            continue
        action = rng.choice(list(actions))
        next_state, reward = environment.doAction(action)
        transitions.append([encode_state(state), action, encode_state(next_state), reward])
    return transitions


def record_crawler(environment: dict, seed: int, steps: int) -> list:
    """Drive the simulated crawler with uniformly random legal actions.

    The rewards are the physics engine's displacements, rounded to 1e-9 to keep the
    files short. (The stored file is what grading uses: the physics never runs then.)"""
    from environments.crawler import CrawlerStateSpace, CrawlingRobot, CrawlingRobotEnvironment

    space = CrawlerStateSpace(environment["arm_buckets"], environment["hand_buckets"])
    env = CrawlingRobotEnvironment(
        CrawlingRobot(space), invert_reward=environment.get("invert_reward", False)
    )
    rng = random.Random(seed)
    transitions = []
    for _ in range(steps):
        state = env.getCurrentState()
        action = rng.choice(list(env.getPossibleActions(state)))
        next_state, reward = env.doAction(action)
        transitions.append([list(state), action, list(next_state), round(reward, 9)])
    return transitions
