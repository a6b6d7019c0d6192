"""Training and testing a learning Pac-Man in a form the grader checks by replaying."""

from __future__ import annotations

import os
import re

import pytest

from environments.loading import load_agent_module
from environments.pacman import layout, learning

from .conftest import ROOT


@pytest.fixture(scope="module")
def reference():
    return load_agent_module(os.path.join(ROOT, "reference"), "qlearningAgents")


def test_the_replay_agrees_with_the_games_played(reference):
    board = layout.load_layout("smallGrid")
    agent = reference.PacmanQAgent(numTraining=150)
    outcome = learning.train_and_test(agent, board, 150, 12, seed=3, test_seed=10003)
    assert len(outcome["training"]) == 150 and len(outcome["tests"]) == 12
    replayed = learning.replay_test_games(board, [g["actions"] for g in outcome["tests"]], 10003)
    assert [(g["score"], g["win"]) for g in replayed] == [
        (g["score"], g["win"]) for g in outcome["tests"]
    ]
    assert agent.epsilon == 0.0 and agent.alpha == 0.0
    # The same seeds give the same games.
    again = learning.train_and_test(
        reference.PacmanQAgent(numTraining=150), board, 150, 12, seed=3, test_seed=10003
    )
    assert again == outcome


def test_the_test_ghosts_do_not_depend_on_the_agents_draws(reference):
    """An agent that draws from the global stream more than the reference still meets
    the ghosts the replay computes from the test seed alone."""
    board = layout.load_layout("mediumGrid")

    class Draws(reference.PacmanQAgent):
        def getAction(self, state):
            import random

            random.random()  # an extra draw, every move
            return reference.PacmanQAgent.getAction(self, state)

    outcome = learning.train_and_test(Draws(numTraining=20), board, 20, 5, seed=1, test_seed=7)
    replayed = learning.replay_test_games(board, [g["actions"] for g in outcome["tests"]], 7)
    assert [(g["score"], g["win"]) for g in replayed] == [
        (g["score"], g["win"]) for g in outcome["tests"]
    ]


class Stays:
    def getAction(self, state):
        return "Stop"


def test_a_game_that_does_not_end_is_stopped_and_lost():
    board = layout.parse_layout("%%%%%%%\n%P%. G%\n%%%%%%%", "walled.lay")
    outcome = learning.train_and_test(Stays(), board, 0, 2, seed=0, test_seed=0, max_moves=30)
    assert [g["stopped"] for g in outcome["tests"]] == [True, True]
    assert outcome["tests"][0]["actions"] == "1" * 30
    replayed = learning.replay_test_games(board, ["1" * 30] * 2, 0, max_moves=30)
    assert [(g["win"], g["stopped"], g["moves"]) for g in replayed] == [(False, True, 30)] * 2


@pytest.mark.parametrize(
    "codes, words",
    [
        ("9", "not an action code"),
        ("3", "North is not legal there (legal: West, Stop, East)"),
        ("2", "stops before it ends"),
    ],
)
def test_recorded_moves_that_cannot_be_the_game_are_refused(codes, words):
    board = layout.load_layout("smallGrid")
    with pytest.raises(learning.ReplayError, match=re.escape(words)) as caught:
        learning.replay_test_games(board, [codes], 0)
    assert caught.value.game == 1


def test_moves_left_after_the_end_are_refused():
    board = layout.parse_layout("%%%%%%\n%P.G %\n%%%%%%", "short.lay")
    assert learning.replay_test_games(board, ["2"], 0)[0]["win"]
    with pytest.raises(learning.ReplayError, match="after the game ended"):
        learning.replay_test_games(board, ["22"], 0)


def test_the_simple_extractors_short_way_gives_the_features_of_the_general_one():
    """On the engine's own states SimpleExtractor takes a short way (per-board tables,
    remembered distances); the features, their order and their floats are the general
    code's, which a state of another type takes (here: a subclass, copied from it)."""
    from environments.classic.featureExtractors import SimpleExtractor
    from environments.pacman import engine

    class Other(engine.GameState):
        __slots__ = ()

    extractor = SimpleExtractor()
    compared = 0
    for name, seed in (("mediumGrid", 1), ("smallClassic", 2), ("capsuleClassic", 3)):
        board = layout.load_layout(name)
        for state, _, after, _ in learning.record_transitions(board, 4, seed, limit=150):
            for seen in (state, after):
                for action in ("North", "South", "East", "West", "Stop"):
                    short = extractor.getFeatures(seen, action)
                    general = extractor.getFeatures(Other(seen), action)
                    assert list(short.items()) == list(general.items()), (name, seen, action)
                    compared += 1
    assert compared > 2000
    # Scared ghosts (half-way between cells) are counted alike.
    board = layout.load_layout("capsuleClassic")
    scared = [learning.record_transitions(board, 30, seed, limit=400) for seed in range(4)]
    timers = [s for run in scared for s, _, _, _ in run if any(a[3] for a in s._agents[1:])]
    assert timers
    for state in timers[:50]:
        for action in ("North", "South", "East", "West", "Stop"):
            assert list(extractor.getFeatures(state, action).items()) == list(
                extractor.getFeatures(Other(state), action).items()
            )
