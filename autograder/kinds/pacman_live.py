"""Q-learning on Pac-Man, live: the student's agent trains for ``training`` games and
plays ``tests`` test games; it passes with at least ``min_wins`` wins.

The agent (``PacmanQAgent``, or ``ApproximateQAgent`` with its ``extractor``) is built
with the classic's defaults unless the file sets ``epsilon``, ``alpha`` or
``discount``, and ``numTraining`` = ``training``. Training is the classic's run: Python's
``random`` seeded with ``seed``, the agent and the ghosts drawing from it. In the test
games the ghosts draw from their own ``random.Random(test_seed)``
(``environments.pacman.learning``): the worker answers only Pac-Man's moves in each test
game, and the grader plays the games again on its own board with ghosts seeded alike, so
the wins are the grader's count, not the worker's word. A test game that has not ended
after ``max_moves`` of Pac-Man's moves counts as lost. ``min_wins`` was calibrated with
``bench/pacman_calibration.py`` (the file's ``calibration`` says how).
"""

from __future__ import annotations

from autograder.errors import GraderError
from autograder.kinds import _common, _pacman
from autograder.results import Outcome, TestFailed
from environments.pacman import learning, play  # loaded before a worker gives up root

MAX_GAMES = 10_000
MAX_CODES = 100_000
DEFAULT_MAX_MOVES = 1000


def answer_schema() -> dict:
    codes = {"type": "string", "maxLength": MAX_CODES}
    return {
        "type": "object",
        "properties": {"games": {"type": "array", "items": codes, "maxItems": MAX_GAMES}},
        "required": ["games"],
    }


def check(data: dict, where: str) -> None:
    _pacman.board_of(data["environment"], where)
    if data["min_wins"] > data["tests"]:
        raise GraderError(
            f"{data['min_wins']} wins asked of {data['tests']} test games", where, "min_wins"
        )
    if data.get("max_moves", DEFAULT_MAX_MOVES) > MAX_CODES:
        raise GraderError(f"at most {MAX_CODES} moves a game", where, "max_moves")
    if data["tests"] > MAX_GAMES:
        raise GraderError(f"at most {MAX_GAMES} test games", where, "tests")


def payload(data: dict) -> dict:
    keys = ("environment", "agent", "training", "tests", "seed", "test_seed", "max_moves")
    return {key: data[key] for key in keys if key in data}


def work(payload: dict, ctx) -> dict:
    environment = payload["environment"]
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    board = _pacman.board_of(environment)
    training = payload["training"]
    agent = _pacman.make_agent(ctx, cls, payload["agent"], training)
    try:
        outcome = learning.train_and_test(
            agent,
            board,
            training,
            payload["tests"],
            payload["seed"],
            payload["test_seed"],
            ghost=_pacman.ghost_type(environment),
            num_ghosts=_pacman.num_ghosts(environment),
            max_moves=payload.get("max_moves", DEFAULT_MAX_MOVES),
        )
    except play.AgentError as error:
        _pacman.reraise(error, ctx, training)
    return {"games": [game["actions"] for game in outcome["tests"]]}


def replayed(data: dict, result: dict) -> list:
    """The test games the answer's moves make, played by the grader (TestFailed for an
    answer that lacks a game or holds moves no game can have)."""
    training = data["training"]
    games = result["games"]
    _common.require_items(
        [None] * data["tests"], games, "test game", lambda i: f"game {training + i + 1}"
    )
    environment = data["environment"]
    try:
        return learning.replay_test_games(
            _pacman.board_of(environment),
            games,
            data["test_seed"],
            ghost=_pacman.ghost_type(environment),
            num_ghosts=_pacman.num_ghosts(environment),
            max_moves=data.get("max_moves", DEFAULT_MAX_MOVES),
        )
    except learning.ReplayError as error:
        raise TestFailed(
            f"your agent's answer holds moves that test game {error.game} (game "
            f"{training + error.game}) cannot have: after {error.move} moves, {error.reason}"
        ) from None


def board_name(data: dict) -> str:
    board = data["environment"]["layout"]
    return board if isinstance(board, str) else "the test's board"


def grade(test, session) -> Outcome:
    data = test.data
    result = session.run(test, payload(data))
    games = replayed(data, result)
    wins = sum(game["win"] for game in games)
    if wins >= data["min_wins"]:
        return Outcome(True)
    stopped = sum(game["stopped"] for game in games)
    average = sum(game["score"] for game in games) / len(games)
    wanted = "" if session.hide_expected else f" (at least {data['min_wins']} are needed)"
    message = (
        f"after {data['training']} training games, Pac-Man won {wins} of the "
        f"{data['tests']} test games on {board_name(data)}{wanted}; average score "
        f"{average:.1f}"
    )
    if stopped:
        limit = data.get("max_moves", DEFAULT_MAX_MOVES)
        message += (
            f"\nhint: {stopped} test game{'s' if stopped != 1 else ''} did not end within "
            f"{limit} moves (counted as lost): the greedy policy keeps Pac-Man where no ghost "
            "reaches him (Stop, or back and forth); is the learned Q-value of Stop too high?"
        )
    return Outcome(False, message)


def generate(data: dict, run) -> dict:
    games = replayed(data, run(payload(data)))
    wins = sum(game["win"] for game in games)
    if wins < data["min_wins"]:
        raise ValueError(
            f"the reference wins {wins} of {data['tests']} test games, fewer than min_wins "
            f"{data['min_wins']}"
        )
    return data


def exception_hint(error: dict) -> str:
    if error.get("class") in ("timeout", "cpu_limit"):
        return (
            "the reference trains and tests in a few seconds here; a getAction, update or "
            "final that never returns, or a training game that never ends (Pac-Man "
            "stopping forever where no ghost can reach him), runs into the time limit"
        )
    message = error.get("message", "")
    if message.startswith("KeyError"):
        return "a plain dict raises KeyError for a pair it has never seen; util.Counter() gives 0"
    return ""


CALIBRATED_SEEDS = 1000
TEST_SEED_OFFSET = 10_000


def hidden_variant(data: dict, rng) -> dict:
    """A hidden sibling: another training seed among those calibrated (seeds 0 to 999,
    test seeds 10,000 more), so the stated false-failure rate holds for it too."""
    seed = rng.randrange(CALIBRATED_SEEDS)
    return {**data, "seed": seed, "test_seed": TEST_SEED_OFFSET + seed}
