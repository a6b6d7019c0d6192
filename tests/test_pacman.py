"""Pac-Man: the classic's games move for move, the boards, the classic API for agent code."""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import textwrap

import pytest

from environments.classic import util
from environments.classic.featureExtractors import SimpleExtractor, closestFood
from environments.classic.game import Actions, Configuration, Directions, Grid
from environments.loading import load_agent_module
from environments.pacman import agents, engine, ghosts, layout, play

from .conftest import FIXTURES, ROOT

GOLDEN = os.path.join(FIXTURES, "pacman", "classic-games.json")
ISSUE_LAYOUTS = (
    "smallGrid mediumGrid smallClassic mediumClassic originalClassic capsuleClassic "
    "trickyClassic testClassic openClassic"
).split()


def classic_flags(flags: str) -> dict:
    """The few classic pacman.py flags the recorded games use."""
    words = flags.split()
    options = {"-k": "4", "-g": "RandomGhost"}
    while words:
        word = words.pop(0)
        options[word] = True if word in ("-q", "-f") else words.pop(0)
    return options


def play_classic(flags: str):
    options = classic_flags(flags)
    assert options.get("-f") and options.get("-q")
    random.seed("cs188")
    board = layout.load_layout(options["-l"])
    ghost_type = ghosts.GHOST_TYPES[options["-g"]]
    team = [ghost_type(i + 1) for i in range(int(options["-k"]))]
    pacman = agents.PACMAN_AGENTS[options["-p"]]()
    results = play.run_games(board, pacman, team, int(options["-n"]))
    return [{"score": float(r.score), "win": r.win} for r in results]


def golden_setups():
    with open(GOLDEN, encoding="utf-8") as handle:
        return json.load(handle)["setups"]


@pytest.mark.parametrize("setup", golden_setups(), ids=lambda s: s["flags"])
def test_the_classic_games_are_played_move_for_move(setup):
    assert play_classic(setup["flags"]) == setup["games"]


def test_the_golden_file_is_the_shared_one():
    shared = "/work/shared/pacman/classic-games.json"
    if not os.path.exists(shared):
        pytest.skip("the shared data folder is not on this machine")
    with open(shared, encoding="utf-8") as a, open(GOLDEN, encoding="utf-8") as b:
        assert json.load(a) == json.load(b)


# -- boards -----------------------------------------------------------------------------


def test_the_issue_layouts_ship_and_parse():
    names = layout.layout_names()
    for name in ISSUE_LAYOUTS:
        assert name in names
    for name in names:
        board = layout.load_layout(name)
        assert board.walls.count() > 0 and board.food.count() > 0
        assert board.agentPositions[0][0] is True


def test_small_grid_is_read_bottom_up():
    board = layout.load_layout("smallGrid")
    assert (board.width, board.height) == (7, 7)
    assert board.agentPositions == [(True, (2, 5)), (False, (3, 1))]
    assert board.food.asList() == [(1, 1), (3, 3)]
    assert board.walls[0][0] and not board.walls[1][1]
    assert board.getNumGhosts() == 1


def test_capsule_classic_keeps_the_classic_width():
    board = layout.load_layout("capsuleClassic")
    assert board.width == 19 and board.getNumGhosts() == 3


def test_ghosts_are_ordered_by_number_then_position():
    text = "%%%%%%%\n%G2 1G%\n%P    %\n%%%%%%%"
    board = layout.parse_layout(text, "t.lay")
    assert board.agentPositions == [
        (True, (1, 1)),
        (False, (1, 2)),
        (False, (4, 2)),
        (False, (5, 2)),
        (False, (2, 2)),
    ]


def test_a_layout_by_path(tmp_path):
    path = tmp_path / "mine.lay"
    path.write_text("%%%%%\n%P.G%\n%%%%%\n\n", encoding="utf-8")
    board = layout.load_layout(str(path))
    assert board.height == 3 and board.name == "mine"
    assert layout.load_layout(str(tmp_path / "mine")).width == 5


@pytest.mark.parametrize(
    "text, line, column, words",
    [
        ("%%%%%\n%P.x%\n%%%%%", 2, 4, "unknown character 'x'"),
        ("%%%%%\n%P.G\n%%%%%", 2, 5, "4 characters wide"),
        ("%%%%%\n%P.G \n%%%%%", 2, 5, "4 characters wide"),
        ("%%%%%\n%P.G%.\n%%%%%", 2, 6, "past the first row"),
        ("%%%%%\n P.G%\n%%%%%", 2, 1, "border"),
        ("%%%%%\n%P.G%\n%% %%", 3, 3, "border"),
        ("%%%%%%\n%P.GP%\n%%%%%%", 2, 5, "second Pac-Man"),
        ("%%%%%\n\n%P.G%\n%%%%%", 2, 1, "0 characters wide"),
    ],
)
def test_a_malformed_layout_names_file_line_and_column(tmp_path, text, line, column, words):
    path = tmp_path / "bad.lay"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(layout.LayoutError) as caught:
        layout.load_layout(str(path))
    error = caught.value
    assert (error.line, error.column) == (line, column)
    assert words in str(error)
    assert str(path) in str(error) and f"line {line}, column {column}" in str(error)


def test_layouts_without_pacman_or_rows_and_missing_files(tmp_path):
    empty = tmp_path / "empty.lay"
    empty.write_text("\n\n", encoding="utf-8")
    with pytest.raises(layout.LayoutError, match="no rows"):
        layout.load_layout(str(empty))
    with pytest.raises(layout.LayoutError, match="no Pac-Man"):
        layout.parse_layout("%%%%\n%.G%\n%%%%", "x.lay")
    with pytest.raises(layout.LayoutError, match="smallGrid"):
        layout.load_layout("noSuchBoard")


# -- the classic API --------------------------------------------------------------------


def start(name="smallGrid", ghosts_count=None):
    return engine.initial_state(layout.load_layout(name), ghosts_count)


def test_game_state_methods_on_small_grid():
    state = start()
    assert state.getLegalActions() == ["West", "Stop", "East"]
    assert state.getLegalActions(1) == ["West", "East"]
    assert state.getLegalPacmanActions() == ["West", "Stop", "East"]
    assert state.getPacmanPosition() == (2, 5)
    assert state.getGhostPositions() == [(3, 1)]
    assert state.getGhostPosition(1) == (3, 1)
    assert [g.scaredTimer for g in state.getGhostStates()] == [0]
    assert state.getGhostState(1).configuration == Configuration((3, 1), "Stop")
    assert state.getPacmanState().getDirection() == "Stop"
    assert state.getNumAgents() == 2
    assert state.getNumFood() == 2 and state.getFood().count() == 2
    assert state.hasFood(3, 3) and not state.hasFood(2, 5)
    assert state.hasWall(0, 0) and not state.hasWall(1, 1)
    assert state.getWalls()[2][4] and state.getCapsules() == []
    assert state.getScore() == 0.0 and isinstance(state.getScore(), float)
    assert not state.isWin() and not state.isLose()
    after = state.generateSuccessor(0, "East")
    assert after.getPacmanPosition() == (3, 5) and after.getScore() == -1.0
    assert after.getPacmanState().getDirection() == "East"
    moved = after.generateSuccessor(1, "East")
    assert moved.getGhostPosition(1) == (4.0, 1.0)
    assert state.generatePacmanSuccessor("West").getPacmanPosition() == (1, 5)
    with pytest.raises(engine.IllegalAction, match="legal: West, Stop, East"):
        state.generateSuccessor(0, "North")
    assert "Score: 0" in str(state) and str(state).splitlines()[1] == "% P   %"


def test_equality_and_hashing_follow_the_classic_definition():
    state = start()
    a = state.generateSuccessor(0, "East").generateSuccessor(1, "East")
    b = state.generateSuccessor(0, "East").generateSuccessor(1, "East")
    # Equal states Pac-Man moves from are handed out as one object (engine._interned);
    # a copy is another object, equal by its fields.
    assert a is b and a == b and hash(a) == hash(b)
    assert a.deepCopy() is not a and a.deepCopy() == a and hash(a.deepCopy()) == hash(a)
    counter = util.Counter()
    counter[(a, "West")] += 1.5
    assert counter[(b, "West")] == 1.5
    # The direction is part of a configuration: the same place facing elsewhere differs.
    there = state.generateSuccessor(0, "East").generateSuccessor(1, "East")
    back = there.generateSuccessor(0, "West").generateSuccessor(1, "East")
    stay = state.generateSuccessor(0, "Stop").generateSuccessor(1, "East")
    stay = stay.generateSuccessor(0, "Stop").generateSuccessor(1, "East")
    assert back.getPacmanPosition() == stay.getPacmanPosition()
    assert back.getScore() == stay.getScore()
    assert back != stay
    assert state != None  # noqa: E711 - the classic compares with None


def test_food_grids_handed_out_do_not_change_the_game():
    state = start()
    food = state.getFood()
    food[3][3] = False
    assert state.hasFood(3, 3) and state.getNumFood() == 2
    assert state.generateSuccessor(0, "East").getNumFood() == 2


def test_grid_and_actions():
    grid = Grid(3, 2)
    grid[1][0] = True
    assert grid.asList() == [(1, 0)] and grid.count() == 1
    assert str(grid) == "FFF\nFTF"
    assert grid.copy() == grid and grid.copy() is not grid
    walls = start().getWalls()
    config = Configuration((2, 5), "Stop")
    assert Actions.getPossibleActions(config, walls) == ["West", "Stop", "East"]
    assert Actions.getPossibleActions(Configuration((2.5, 5), "East"), walls) == ["East"]
    assert Actions.getLegalNeighbors((3.0, 1.0), walls) == [(2, 1), (3, 1), (4, 1)]
    assert Actions.getSuccessor((2, 5), "West") == (1, 5)
    assert Actions.directionToVector("North", 0.5) == (0, 0.5)
    assert Directions.LEFT["North"] == "West" and Directions.REVERSE["East"] == "West"


def test_simple_extractor_on_small_grid():
    state = start()
    features = SimpleExtractor().getFeatures(state, "East")
    # (3, 5): no ghost near; food six moves away either way round; divided by 7 * 7.
    assert dict(features) == pytest.approx(
        {"bias": 0.1, "#-of-ghosts-1-step-away": 0.0, "closest-food": 6 / 49 / 10}
    )
    near = engine.replace(state, agents=[(1, 2, "Stop", 0), (3, 1, "Stop", 0)])
    features = SimpleExtractor().getFeatures(near, "South")
    # (1, 1) has food, but the ghost at (3, 1) cannot reach it in one move: it eats.
    assert features["eats-food"] == pytest.approx(0.1)
    assert features["closest-food"] == 0.0
    ghost_near = engine.replace(state, agents=[(1, 2, "Stop", 0), (2, 1, "Stop", 12)])
    features = SimpleExtractor().getFeatures(ghost_near, "South")
    assert features["#-of-ghosts-1-step-away"] == pytest.approx(0.1)  # scared ones count
    assert "eats-food" not in features
    empty = engine.replace(state, food=0)
    assert "closest-food" not in SimpleExtractor().getFeatures(empty, "East")
    assert closestFood((2, 5), state.getFood(), state.getWalls()) == 5


def test_classic_files_import_the_pacman_names(tmp_path):
    (tmp_path / "pacmanThings.py").write_text(
        textwrap.dedent(
            """
            from game import *
            from pacman import GameState
            from learningAgents import ReinforcementAgent
            from featureExtractors import *
            from ghostAgents import RandomGhost, DirectionalGhost
            from pacmanAgents import GreedyAgent, LeftTurnAgent
            import layout, util
            SEEN = (GameState, Grid, Directions, Actions, Agent, SimpleExtractor,
                    closestFood, RandomGhost, DirectionalGhost, GreedyAgent,
                    layout.getLayout('smallGrid'), layout.getLayout('noSuchLayout'))
            """
        ),
        encoding="utf-8",
    )
    module = load_agent_module(str(tmp_path), "pacmanThings")
    seen = module.SEEN
    assert seen[0] is engine.GameState and seen[5] is SimpleExtractor
    assert seen[7] is ghosts.RandomGhost and seen[9] is agents.GreedyAgent
    assert seen[10].width == 7 and seen[11] is None
    sys.modules.pop("pacmanThings", None)


def test_a_classic_solved_file_plays_and_learns():
    module = load_agent_module(os.path.join(FIXTURES, "classic_solution"), "qlearningAgents")
    random.seed("cs188")
    agent = module.PacmanQAgent(numTraining=300)
    board = layout.load_layout("smallGrid")
    results = play.run_games(board, agent, [ghosts.RandomGhost(1)], 320, 300)
    assert agent.epsilon == 0.0 and agent.alpha == 0.0
    assert len(results) == 320 and all(r.score > -1000 for r in results)
    approximate = module.ApproximateQAgent(extractor="SimpleExtractor", numTraining=5)
    play.run_games(layout.load_layout("mediumGrid"), approximate, [ghosts.RandomGhost(1)], 8, 5)
    weights = approximate.getWeights()
    assert set(weights) == {"bias", "#-of-ghosts-1-step-away", "eats-food", "closest-food"}


# -- agent code that fails --------------------------------------------------------------


class Returns:
    def __init__(self, value):
        self.value = value

    def getAction(self, state):
        return self.value


class Raises:
    def __init__(self, method):
        self.method = method
        self.moves = 0

    def getAction(self, state):
        self.moves += 1
        if self.method == "getAction" and self.moves == 3:
            raise ZeroDivisionError("oops")
        return "Stop"

    def final(self, state):
        if self.method == "final":
            raise KeyError("done")


def test_an_illegal_action_names_the_game_the_move_and_the_legal_actions():
    board = layout.load_layout("smallGrid")
    with pytest.raises(play.AgentError) as caught:
        play.run_games(board, Returns(None), [ghosts.RandomGhost(1)], 2)
    error = caught.value
    assert (error.game, error.move, error.agent, error.method) == (1, 0, 0, "getAction")
    assert error.legal == ["West", "Stop", "East"]
    assert "returned None" in str(error) and "West, Stop, East" in str(error)
    assert error.state == start()


def test_an_exception_in_agent_code_is_reported_with_its_place():
    board = layout.load_layout("smallGrid")
    with pytest.raises(play.AgentError) as caught:
        play.play_game(board, Raises("getAction"), [ghosts.RandomGhost(1)], number=4)
    assert (caught.value.game, caught.value.move, caught.value.method) == (4, 2, "getAction")
    assert "ZeroDivisionError: oops" in str(caught.value)
    assert isinstance(caught.value.cause, ZeroDivisionError)
    random.seed(1)
    with pytest.raises(play.AgentError, match="final"):
        play.play_game(board, Raises("final"), [ghosts.DirectionalGhost(1)])


# -- determinism ------------------------------------------------------------------------

DETERMINISM = textwrap.dedent(
    """
    import json, random, sys
    sys.path.insert(0, {root!r})
    from environments.loading import load_agent_module
    from environments.pacman import ghosts, layout, play
    module = load_agent_module({reference!r}, "qlearningAgents")
    random.seed("cs188")
    agent = module.PacmanQAgent(numTraining=150)
    board = layout.load_layout("smallGrid")
    games = play.run_games(board, agent, [ghosts.RandomGhost(1)], 170, 150)
    approximate = module.ApproximateQAgent(extractor="SimpleExtractor", numTraining=3)
    games += play.run_games(layout.load_layout("smallClassic"), approximate,
                            [ghosts.DirectionalGhost(i + 1) for i in range(2)], 4, 3)
    print(json.dumps([[g.score, g.win, g.moves] for g in games]))
    print(json.dumps(sorted(approximate.getWeights().items())))
    """
)


def test_same_seed_same_games_across_processes_and_hash_seeds():
    code = DETERMINISM.format(root=ROOT, reference=os.path.join(ROOT, "reference"))
    outputs = set()
    for hash_seed in ("0", "1", "4242", "random"):
        env = dict(os.environ, PYTHONHASHSEED=hash_seed)
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
        )
        assert done.returncode == 0, done.stderr
        outputs.add(done.stdout)
    assert len(outputs) == 1
    games = json.loads(outputs.pop().splitlines()[0])
    assert len(games) == 174 and len({score for score, _, _ in games}) > 10
