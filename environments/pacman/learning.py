"""Training a learning Pac-Man and testing it, in a form a grader can check.

:func:`train_and_test` is the classic's run (``-x TRAINING -n TRAINING+TESTS``) with one
change that makes the test games verifiable: during them the ghosts draw from their own
``random.Random(test_seed)`` instead of Python's global generator, so the test games
depend only on Pac-Man's moves. It returns those moves, one string per test game;
:func:`replay_test_games` plays them again anywhere (in a grader's own process) with
ghosts seeded alike and says how each game ended, without running any agent code.

Training is exactly the classic's: ``random.seed(seed)``, then the games, agent and
ghosts drawing from the one global stream. A test game that has not ended after
``max_moves`` of Pac-Man's moves is stopped and counts as lost.
"""

from __future__ import annotations

import random

from environments.pacman import engine, ghosts, play

ACTION_CODES = {"West": "0", "Stop": "1", "East": "2", "North": "3", "South": "4"}
CODE_ACTIONS = {code: action for action, code in ACTION_CODES.items()}
MAX_TEST_MOVES = 1000


def make_ghosts(ghost: str, count: int, rng=None) -> list:
    team = [ghosts.GHOST_TYPES[ghost](index + 1) for index in range(count)]
    if rng is not None:
        for agent in team:
            agent.rng = rng
    return team


class _Recorder:
    """Wraps the Pac-Man agent during test games, writing down its moves (and passing
    the classic hooks through)."""

    def __init__(self, agent):
        self.agent = agent
        self.moves = []
        for hook in ("registerInitialState", "observationFunction", "final"):
            if hasattr(agent, hook):
                setattr(self, hook, getattr(agent, hook))

    def getAction(self, state):
        action = self.agent.getAction(state)
        self.moves.append(action)
        return action


class TooLong(Exception):
    """A test game that did not end within its move limit."""


def train_and_test(
    agent,
    board,
    training: int,
    tests: int,
    seed,
    test_seed,
    ghost: str = "RandomGhost",
    num_ghosts: int = 4,
    max_moves: int = MAX_TEST_MOVES,
    after_game=None,
) -> dict:
    """Train ``agent`` for ``training`` games and play ``tests`` test games.

    ``{"training": [{"score", "win"}], "tests": [{"actions", "stopped", "score", "win"}]}``;
    a test game's actions are coded one character each (``ACTION_CODES``); its score and
    win are what this process saw (a grader replays the actions instead). Agent errors raise
    :class:`environments.pacman.play.AgentError`. ``after_game(number, result)`` after
    each training game (for progress)."""
    random.seed(seed)
    team = make_ghosts(ghost, num_ghosts)
    outcome: dict[str, list] = {"training": [], "tests": []}
    for number in range(1, training + 1):
        result = play.play_game(board, agent, team, number=number, training=True)
        outcome["training"].append({"score": result.score, "win": result.win})
        if after_game is not None:
            after_game(number, result)
    test_team = make_ghosts(ghost, num_ghosts, random.Random(test_seed))
    for number in range(training + 1, training + tests + 1):
        recorder = _Recorder(agent)
        played = {"actions": "", "stopped": False, "score": None, "win": False}
        try:
            result = play.play_game(
                board, recorder, test_team, number=number, move_limit=max_moves, limit_error=TooLong
            )
            played.update(score=result.score, win=result.win)
        except TooLong:
            played["stopped"] = True
        played["actions"] = "".join(ACTION_CODES.get(a, "?") for a in recorder.moves)
        outcome["tests"].append(played)
    return outcome


class ReplayError(ValueError):
    """Recorded moves that cannot be the game's: ``game`` (1-based among the test
    games), ``move``, ``reason``, ``state`` (where it went wrong)."""

    def __init__(self, game: int, move: int, reason: str, state=None):
        self.game = game
        self.move = move
        self.reason = reason
        self.state = state
        super().__init__(f"test game {game}, move {move}: {reason}")


def replay_test_games(
    board,
    games: list,
    test_seed,
    ghost: str = "RandomGhost",
    num_ghosts: int = 4,
    max_moves: int = MAX_TEST_MOVES,
) -> list:
    """Play recorded test games again: ``[{"score", "win", "moves", "stopped"}]``.

    ``games`` are strings of action codes. Raises :class:`ReplayError` for a code that is
    not an action, an action that is not legal, moves left over after the game ended,
    or a game that stops short of both its end and the move limit."""
    team = make_ghosts(ghost, num_ghosts, random.Random(test_seed))
    results = []
    for number, codes in enumerate(games, start=1):
        state = engine.initial_state(board, num_ghosts)
        agents_count = state.getNumAgents()
        moves = 0
        for code in codes:
            if state.isWin() or state.isLose():
                raise ReplayError(number, moves, "moves are left after the game ended", state)
            action = CODE_ACTIONS.get(code)
            if action is None:
                raise ReplayError(number, moves, f"{code!r} is not an action code", state)
            legal = state.getLegalActions(0)
            if action not in legal:
                raise ReplayError(
                    number,
                    moves,
                    f"{action} is not legal there (legal: {', '.join(legal)})",
                    state,
                )
            state = state.generateSuccessor(0, action)
            moves += 1
            for index in range(1, agents_count):
                if state.isWin() or state.isLose():
                    break
                state = state.generateSuccessor(index, team[index - 1].getAction(state))
        ended = state.isWin() or state.isLose()
        if not ended and moves < max_moves:
            raise ReplayError(number, moves, "the game stops before it ends", state)
        results.append(
            {"score": state._score, "win": state.isWin(), "moves": moves, "stopped": not ended}
        )
    return results


class _Observer:
    """Wraps a Pac-Man agent and writes down the transitions a learning agent would see:
    ``(state, action, nextState, reward)`` between Pac-Man's turns, and the last one into
    the state that ends the game."""

    def __init__(self, agent, transitions):
        self.agent = agent
        self.transitions = transitions
        self.last = None

    def registerInitialState(self, state):
        self.last = None

    def observationFunction(self, state):
        self._close(state)
        return state

    def getAction(self, state):
        action = self.agent.getAction(state)
        self.last = (state, action)
        return action

    def final(self, state):
        self._close(state)

    def _close(self, state):
        if self.last is not None:
            before, action = self.last
            reward = state._score - before._score
            self.transitions.append((before, action, state, reward))
            self.last = None


def record_transitions(
    board,
    games: int,
    seed,
    pacman: str = "RandomAgent",
    ghost: str = "RandomGhost",
    num_ghosts: int = 4,
    limit: int = 400,
) -> list:
    """Transitions ``(state, action, nextState, reward)`` of ``games`` games played by a
    built-in Pac-Man agent (``RandomAgent``, ``GreedyAgent``, ``LeftTurnAgent``) against
    ghosts, everything drawing from ``random.Random(seed)``; at most ``limit`` of them
    (the last game is cut short there). Python's global generator is left as it was."""
    from environments.pacman import agents

    saved = random.getstate()
    random.seed(seed)
    transitions: list = []
    try:
        observer = _Observer(agents.PACMAN_AGENTS[pacman](), transitions)
        team = make_ghosts(ghost, num_ghosts)
        for number in range(1, games + 1):
            try:
                play.play_game(
                    board,
                    observer,
                    team,
                    number=number,
                    move_limit=limit - len(transitions),
                    limit_error=TooLong,
                )
            except TooLong:
                break
            if len(transitions) >= limit:
                break
    finally:
        random.setstate(saved)
    return transitions[:limit]
