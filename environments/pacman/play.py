"""Playing games: the classic game loop, headless.

One game: every agent that has ``registerInitialState`` gets the start state; then
Pac-Man (agent 0) and the ghosts take turns, each agent with an
``observationFunction`` seeing the state through it first (that is where a learning
agent observes the reward of its last move); the game ends on a win or a loss, and
every agent with a ``final`` gets the last state. :func:`run_games` plays several games
with the same agent objects (a learning agent learns across them), the first
``training`` of them counted as training, exactly as the classic ``runGames`` does.

Agent code can fail in many ways; every failure becomes an :class:`AgentError` naming
the game, the move, the agent, the method, the state and the legal actions.
"""

from __future__ import annotations

from environments.pacman import engine


class GameResult:
    """How one game ended: ``score``, ``win``, ``moves`` (Pac-Man's), ``training``;
    ``history`` (when recorded) the states from the start, one per turn. A plain class:
    :mod:`dataclasses` would cost every Pac-Man worker its imports (``inspect``, ``ast``,
    ``dis``, ``tokenize``), about 8 ms before its first game."""

    __slots__ = ("score", "win", "moves", "training", "history")
    __match_args__ = __slots__

    def __init__(self, score: int, win: bool, moves: int, training: bool = False, history=None):
        self.score = score
        self.win = win
        self.moves = moves
        self.training = training
        self.history: list = [] if history is None else history

    def _values(self) -> tuple:
        return (self.score, self.win, self.moves, self.training, self.history)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        assert isinstance(other, GameResult)
        return self._values() == other._values()

    __hash__ = None  # type: ignore[assignment]  # compares by value

    def __repr__(self) -> str:
        shown = ", ".join(
            f"{name}={value!r}" for name, value in zip(self.__slots__, self._values())
        )
        return f"GameResult({shown})"


class AgentError(Exception):
    """Agent code failed: ``game`` (1-based), ``move`` (Pac-Man's moves so far),
    ``agent`` (its index), ``method``, ``state`` (the state it was given), ``legal``
    (the legal actions there), ``reason`` (a sentence), ``cause`` (the exception, if
    any), ``place`` ("file, line N" where agent code raised it, or "")."""

    def __init__(self, game, move, agent, method, state, reason, cause=None):
        self.game = game
        self.move = move
        self.agent = agent
        self.method = method
        self.state = state
        self.reason = reason
        self.cause = cause
        self.place = ""
        if cause is not None:
            from environments.crawler_runner import agent_place

            self.place = agent_place(cause)
        try:
            self.legal = state.getLegalActions(agent) if state is not None else []
        except Exception:  # a broken state cannot stop the report
            self.legal = []
        who = "Pac-Man" if agent == 0 else f"ghost {agent}"
        where = f" ({self.place})" if self.place else ""
        super().__init__(f"game {game}, move {move}: {who}'s {method}: {reason}{where}")


def _describe(value) -> str:
    try:
        text = repr(value)
    except Exception:  # agent code's object with a broken __repr__
        text = f"<a {type(value).__name__}>"
    return text if len(text) <= 80 else text[:77] + "..."


def play_game(
    layout,
    pacman,
    ghosts,
    number=1,
    training=False,
    record=False,
    move_limit=None,
    limit_error=None,
) -> GameResult:
    """Play one game on ``layout`` (at most ``len(ghosts)`` ghosts). With ``move_limit``,
    ``limit_error()`` is raised when Pac-Man is about to make one move more (the classic
    has no limit)."""
    state = engine.initial_state(layout, len(ghosts))
    agents = [pacman, *ghosts[: state.getNumAgents() - 1]]
    history = [state] if record else []
    moves = 0

    def fail(index, method, seen, error):
        if isinstance(error, AgentError):
            raise error
        reason = f"{type(error).__name__}: {error}"
        raise AgentError(number, moves, index, method, seen, reason, error) from error

    for index, agent in enumerate(agents):
        hook = getattr(agent, "registerInitialState", None)
        if hook is not None:
            try:
                hook(state.deepCopy())
            except Exception as error:
                fail(index, "registerInitialState", state, error)
    observers = [getattr(agent, "observationFunction", None) for agent in agents]
    count = len(agents)
    index = 0
    while True:
        if index == 0 and move_limit is not None and moves >= move_limit:
            raise limit_error()
        agent = agents[index]
        observe = observers[index]
        seen = state
        if observe is not None:
            try:
                seen = observe(state)
            except Exception as error:
                fail(index, "observationFunction", state, error)
        try:
            action = agent.getAction(seen)
        except Exception as error:
            fail(index, "getAction", state, error)
        try:
            state = state.generateSuccessor(index, action)
        except engine.IllegalAction as error:
            legal = ", ".join(error.legal) or "none"
            reason = f"returned {_describe(action)}, which is not a legal action (legal: {legal})"
            raise AgentError(number, moves, index, "getAction", error.state, reason) from None
        if record:
            history.append(state)
        if index == 0:
            moves += 1
        if state._win or state._lose:
            break
        index += 1
        if index == count:
            index = 0
    for index, agent in enumerate(agents):
        hook = getattr(agent, "final", None)
        if hook is not None:
            try:
                hook(state)
            except Exception as error:
                fail(index, "final", state, error)
    return GameResult(state._score, state._win, moves, training, history)


def run_games(
    layout,
    pacman,
    ghosts,
    games: int,
    training: int = 0,
    record=False,
    on_game=None,
) -> list[GameResult]:
    """Play ``games`` games with the same agents; the first ``training`` are training
    games. ``record`` is True (every game), False, or a set of game numbers (1-based)
    whose states to keep; ``on_game(number, result)`` after each game."""
    results = []
    for number in range(1, games + 1):
        keep = record is True or (record and number in record)
        result = play_game(
            layout, pacman, ghosts, number=number, training=number <= training, record=keep
        )
        results.append(result)
        if on_game is not None:
            on_game(number, result)
    return results
