"""The gridworld MDP: DESIGN section 3's semantics, layouts and grid errors."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from environments.gridworld import (
    LAYOUTS,
    MOVES,
    TERMINAL_STATE,
    GridError,
    Gridworld,
    GridworldEnvironment,
    load_grid,
)

from .strategies import grids


@pytest.mark.parametrize("name", sorted(LAYOUTS))
@pytest.mark.parametrize("noise", [0.0, 0.2, 0.5])
def test_probabilities_sum_to_one_on_every_layout(name, noise):
    mdp = Gridworld(name, noise=noise)
    for state in mdp.getStates():
        for action in mdp.getPossibleActions(state):
            outcomes = mdp.getTransitionStatesAndProbs(state, action)
            assert math.isclose(sum(p for _, p in outcomes), 1.0)
            assert all(p > 0 for _, p in outcomes)
            assert len({s for s, _ in outcomes}) == len(outcomes), "outcomes are merged"


@given(grids(), st.floats(0.0, 1.0))
def test_probabilities_sum_to_one_on_random_grids(rows, noise):
    mdp = Gridworld(rows, noise=noise)
    states = set(mdp.getStates())
    for state in states:
        for action in mdp.getPossibleActions(state):
            outcomes = mdp.getTransitionStatesAndProbs(state, action)
            assert math.isclose(sum(p for _, p in outcomes), 1.0)
            assert {s for s, _ in outcomes} <= states


def test_walls_and_edges_keep_you_in_place():
    mdp = Gridworld(["_ _ _ 1", "_ # _ -1", "S _ _ _"], noise=0.0)
    assert mdp.getTransitionStatesAndProbs((0, 0), "south") == [((0, 0), 1.0)]
    assert mdp.getTransitionStatesAndProbs((0, 0), "west") == [((0, 0), 1.0)]
    assert mdp.getTransitionStatesAndProbs((1, 0), "north") == [((1, 0), 1.0)]  # wall above
    assert mdp.getTransitionStatesAndProbs((0, 1), "east") == [((0, 1), 1.0)]  # wall right
    assert mdp.getTransitionStatesAndProbs((0, 0), "north") == [((0, 1), 1.0)]


def test_noise_splits_between_the_perpendicular_moves():
    mdp = Gridworld("BookGrid", noise=0.2)
    outcomes = dict(mdp.getTransitionStatesAndProbs((2, 0), "north"))
    assert outcomes == pytest.approx({(2, 1): 0.8, (1, 0): 0.1, (3, 0): 0.1})
    # Into the corner: the west slip stays put, and merges with nothing else.
    outcomes = dict(mdp.getTransitionStatesAndProbs((0, 0), "south"))
    assert outcomes == pytest.approx({(0, 0): 0.9, (1, 0): 0.1})


def test_exits_lead_to_the_terminal_state_with_the_cell_reward():
    mdp = Gridworld("BookGrid", living_reward=-0.04)
    assert mdp.getPossibleActions((3, 2)) == ("exit",)
    assert mdp.getTransitionStatesAndProbs((3, 2), "exit") == [(TERMINAL_STATE, 1.0)]
    assert mdp.getReward((3, 2), "exit", TERMINAL_STATE) == 1.0
    assert mdp.getReward((3, 1), "exit", TERMINAL_STATE) == -1.0
    assert mdp.getReward((0, 0), "north", (0, 1)) == -0.04
    assert mdp.getPossibleActions(TERMINAL_STATE) == ()
    assert mdp.isTerminal(TERMINAL_STATE) and not mdp.isTerminal((3, 2))
    assert mdp.getPossibleActions((0, 0)) == MOVES


def test_order_of_states():
    mdp = Gridworld("BookGrid")
    assert mdp.getStates() == [
        TERMINAL_STATE,
        (0, 0),
        (0, 1),
        (0, 2),
        (1, 0),
        (1, 2),
        (2, 0),
        (2, 1),
        (2, 2),
        (3, 0),
        (3, 1),
        (3, 2),
    ]
    assert mdp.getStartState() == (0, 0)


@pytest.mark.parametrize(
    "rows, fragment",
    [
        (["_ _ 1", "_ _"], "line 2: ragged rows"),
        (["_ _ 1", "_ _ _"], "no start cell"),
        (["S _ 1", "_ x _"], "line 2, column 3: unknown cell 'x'"),
        (["S _ 1", "_ S _"], "line 2, column 3: 2 start cells"),
        (["S _ nan"], "finite"),
        ([], "empty"),
    ],
)
def test_grid_errors_name_line_and_column(rows, fragment):
    with pytest.raises(GridError) as error:
        Gridworld(rows, source="my.grid")
    assert fragment in str(error.value)
    assert str(error.value).startswith("my.grid")


def test_layouts_by_name_and_grids_from_files(tmp_path):
    assert load_grid("bookgrid")[1] == "BookGrid"
    assert load_grid("maze")[1] == "MazeGrid"
    path = tmp_path / "corridor.grid"
    path.write_text("S _ 5\n")
    mdp = Gridworld(str(path))
    assert mdp.getStates() == [TERMINAL_STATE, (0, 0), (1, 0), (2, 0)]
    with pytest.raises(GridError, match="not a layout name"):
        Gridworld("NoSuchGrid")


def test_environment_samples_with_its_own_random_source():
    import random

    mdp = Gridworld("BookGrid", noise=0.2)
    runs = []
    for _ in range(2):
        env = GridworldEnvironment(mdp, rng=random.Random(7))
        runs.append([env.doAction("north") for _ in range(20)])
        env.reset()
        assert env.getCurrentState() == (0, 0)
    assert runs[0] == runs[1]
    env = GridworldEnvironment(Gridworld(["S 1"], noise=0.0), rng=random.Random(0))
    env.doAction("east")
    assert env.doAction("exit") == (TERMINAL_STATE, 1.0)
    assert env.isTerminal()
