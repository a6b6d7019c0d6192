"""The rules of Pac-Man (``shared/DESIGN.md`` section 5a) and the state agents see.

:class:`GameState` is the classic API agent code calls (camelCase); everything else here
is the engine behind it. A state never changes once made: a move makes a new state that
shares with its parent what did not change (the board, the capsules, the food), and the
hash is computed once. That is what makes keying a ``util.Counter`` by ``(state,
action)`` cheap, which tabular Q-learning on Pac-Man does all the time.

Inside a state each agent is a tuple ``(x, y, direction, scared_timer)``: Pac-Man is
agent 0, the ghosts follow in the board's order. Food is an int whose bit
``x * height + y`` is set where food lies.

The rules, in the order a move applies them:

* Pac-Man (speed 1) moves; on the grid point it reaches it eats food (+10; the last
  food: +500 and a win) and a capsule (every ghost scared for ``SCARED_TIME`` moves);
  then -1 for the move; then every ghost within ``COLLISION_TOLERANCE`` (Manhattan) is
  eaten when scared (+200, back to its start, no longer scared) or eats Pac-Man (-500
  and a loss, unless he has just won).
* A ghost (speed 1, 0.5 when scared) moves; its timer counts down (on its last scared
  move it is put back on the nearest grid point); then if it is within
  ``COLLISION_TOLERANCE`` of Pac-Man it is eaten when still scared, or Pac-Man loses
  (-500).
"""

from __future__ import annotations

from environments.classic.game import AgentState, Configuration, Directions
from environments.pacman.text import board_text

SCARED_TIME = 40
COLLISION_TOLERANCE = 0.7
TIME_PENALTY = 1
FOOD_SCORE = 10
WIN_SCORE = 500
LOSE_PENALTY = 500
GHOST_SCORE = 200
PACMAN_SPEED = 1
GHOST_SPEED = 1.0
SCARED_SPEED = GHOST_SPEED / 2.0

NORTH, SOUTH, EAST, WEST, STOP = (
    Directions.NORTH,
    Directions.SOUTH,
    Directions.EAST,
    Directions.WEST,
    Directions.STOP,
)
VECTORS = {WEST: (-1, 0), STOP: (0, 0), EAST: (1, 0), NORTH: (0, 1), SOUTH: (0, -1)}
# Ghost moves are vectors times GHOST_SPEED (floats), as the classic computes them.
GHOST_VECTORS = {d: (dx * GHOST_SPEED, dy * GHOST_SPEED) for d, (dx, dy) in VECTORS.items()}
SCARED_VECTORS = {d: (dx * SCARED_SPEED, dy * SCARED_SPEED) for d, (dx, dy) in VECTORS.items()}


class GameOver(Exception):
    """A successor was asked of a state that has already been won or lost."""


class IllegalAction(ValueError):
    """An agent chose an action that is not legal in the state: ``agent`` (its index),
    ``action``, ``legal`` (the legal actions), ``state``."""

    def __init__(self, agent: int, action, legal, state):
        self.agent = agent
        self.action = action
        self.legal = list(legal)
        self.state = state
        who = "Pac-Man" if agent == 0 else f"ghost {agent}"
        super().__init__(
            f"{who} chose {action!r}, which is not legal there (legal: {', '.join(self.legal)})"
        )


class Board:
    """What all states of one game share: the layout, its tables, the agents' starts."""

    __slots__ = ("layout", "tables", "starts", "pacman_moves", "ghost_moves", "food_bit")

    def __init__(self, layout, starts):
        self.layout = layout
        self.tables = layout.tables
        self.starts = tuple(starts)
        self.pacman_moves = self.tables.pacman_moves
        self.ghost_moves = self.tables.ghost_moves
        self.food_bit = self.tables.food_bit


_new = object.__new__


def _make(board, agents, food, capsules, score, win, lose, food_grid):
    state = _new(GameState)
    state._board = board
    state._agents = agents
    state._food = food
    state._capsules = capsules
    state._score = score
    state._win = win
    state._lose = lose
    state._hash = None
    state._food_grid = food_grid
    return state


class GameState:
    """A Pac-Man game state, with the methods of the classic ``pacman.GameState``.

    Two states are equal when the agents' positions, directions and scared timers, the
    food, the capsules and the score are equal; the hash agrees (and is computed once).
    States are immutable: ``generateSuccessor`` returns a new one; ``getFood()`` returns a
    Grid you may change without changing the game.
    """

    __slots__ = (
        "_board",
        "_agents",
        "_food",
        "_capsules",
        "_score",
        "_win",
        "_lose",
        "_hash",
        "_food_grid",
    )

    def __init__(self, prevState=None):
        if prevState is None:
            self._board = None
            self._agents = ()
            self._food = 0
            self._capsules = ()
            self._score = 0
            self._win = self._lose = False
            self._hash = None
            self._food_grid = None
        else:
            for name in GameState.__slots__:
                setattr(self, name, getattr(prevState, name))
            self._food_grid = None

    # -- the classic API ---------------------------------------------------------------

    def initialize(self, layout, numGhostAgents=1000):
        """Set this state to the start of a game on ``layout`` with at most
        ``numGhostAgents`` ghosts."""
        start = initial_state(layout, numGhostAgents)
        for name in GameState.__slots__:
            setattr(self, name, getattr(start, name))

    def getLegalActions(self, agentIndex=0):
        """The legal actions of agent ``agentIndex`` (0 is Pac-Man), in the order West,
        Stop, East, North, South; none once the game is won or lost."""
        if self._win or self._lose:
            return []
        return list(self._legal(agentIndex))

    def getLegalPacmanActions(self):
        return self.getLegalActions(0)

    def generateSuccessor(self, agentIndex, action):
        """The state after agent ``agentIndex`` takes ``action``."""
        if self._win or self._lose:
            raise GameOver("the game is over: a won or lost state has no successor")
        if agentIndex == 0:
            return self._pacman_moves(action)
        return self._ghost_moves(agentIndex, action)

    def generatePacmanSuccessor(self, action):
        return self.generateSuccessor(0, action)

    def getPacmanState(self):
        return self._agent_state(0)

    def getPacmanPosition(self):
        x, y, _, _ = self._agents[0]
        return (x, y)

    def getGhostStates(self):
        return [self._agent_state(index) for index in range(1, len(self._agents))]

    def getGhostState(self, agentIndex):
        if agentIndex == 0 or agentIndex >= len(self._agents):
            raise IndexError(f"no ghost with index {agentIndex}")
        return self._agent_state(agentIndex)

    def getGhostPosition(self, agentIndex):
        if agentIndex == 0:
            raise IndexError("Pac-Man's index (0) is not a ghost's")
        x, y, _, _ = self._agents[agentIndex]
        return (x, y)

    def getGhostPositions(self):
        return [(x, y) for x, y, _, _ in self._agents[1:]]

    def getNumAgents(self):
        return len(self._agents)

    def getScore(self):
        return float(self._score)

    def getCapsules(self):
        return list(self._capsules)

    def getNumFood(self):
        return self._food.bit_count()

    def getFood(self):
        """The food as a Grid (``food[x][y]`` is True where food lies)."""
        grid = self._food_grid
        if grid is None:
            grid = self._food_grid = self._board.tables.food_grid(self._food)
        return grid

    def getWalls(self):
        return self._board.tables.walls

    def hasFood(self, x, y):
        return bool(self._food & self._board.food_bit.get((x, y), 0))

    def hasWall(self, x, y):
        return self._board.tables.walls[x][y]

    def isWin(self):
        return self._win

    def isLose(self):
        return self._lose

    def deepCopy(self):
        state = _make(
            self._board,
            self._agents,
            self._food,
            self._capsules,
            self._score,
            self._win,
            self._lose,
            None,
        )
        state._hash = self._hash
        return state

    def __eq__(self, other):
        # Dicts call this only for keys of equal hash that are not the same object.
        if type(other) is not GameState:
            return NotImplemented
        return (
            self._score == other._score
            and self._food == other._food
            and self._agents == other._agents
            and self._capsules == other._capsules
        )

    def __hash__(self):
        value = self._hash
        if value is None:
            value = self._hash = hash((self._agents, self._food, self._capsules, self._score))
        return value

    def __str__(self):
        return board_text(self)

    def __repr__(self):
        x, y, _, _ = self._agents[0] if self._agents else (None, None, None, None)
        return f"<GameState Pac-Man at {(x, y)}, score {self._score}>"

    @property
    def data(self):
        """A read-only view with the classic ``state.data`` attributes."""
        return StateData(self)

    # -- the engine --------------------------------------------------------------------

    def _legal(self, index):
        x, y, facing, _ = self._agents[index]
        if index == 0:
            moves = self._board.pacman_moves.get((x, y))
        else:
            moves = self._board.ghost_moves.get((x, y, facing))
        if moves is None:  # between grid points: keep going
            return (facing,)
        return moves

    def _agent_state(self, index):
        x, y, facing, timer = self._agents[index]
        start = self._board.starts[index]
        return AgentState(
            Configuration(start, STOP), index == 0, Configuration((x, y), facing), timer
        )

    def _pacman_moves(self, action):
        board = self._board
        agents = self._agents
        x, y, facing, _ = agents[0]
        moves = board.pacman_moves.get((x, y))
        if moves is None:
            moves = (facing,)
        if action not in moves:
            raise IllegalAction(0, action, moves, self)
        dx, dy = VECTORS[action]
        x += dx * PACMAN_SPEED
        y += dy * PACMAN_SPEED
        if action != STOP:
            facing = action
        food = self._food
        capsules = self._capsules
        food_grid = self._food_grid
        ghosts = agents[1:]
        change = -TIME_PENALTY
        win = False
        col, row = int(x + 0.5), int(y + 0.5)
        if abs(col - x) + abs(row - y) <= 0.5:
            bit = board.food_bit.get((col, row), 0)
            if food & bit:
                food ^= bit
                food_grid = None
                change += FOOD_SCORE
                if not food:
                    change += WIN_SCORE
                    win = True
            if capsules and (col, row) in capsules:
                capsules = tuple(c for c in capsules if c != (col, row))
                ghosts = tuple((gx, gy, gd, SCARED_TIME) for gx, gy, gd, _ in ghosts)
        lose = False
        for i, (gx, gy, _, timer) in enumerate(ghosts):
            if abs(gx - x) + abs(gy - y) <= COLLISION_TOLERANCE:
                if timer > 0:
                    change += GHOST_SCORE
                    ghosts = ghosts[:i] + ((*board.starts[i + 1], STOP, 0),) + ghosts[i + 1 :]
                elif not win:
                    change -= LOSE_PENALTY
                    lose = True
        state = _make(
            board,
            ((x, y, facing, 0), *ghosts),
            food,
            capsules,
            self._score + change,
            win,
            lose,
            food_grid,
        )
        return state if ghosts or win or lose else _interned(state)

    def _ghost_moves(self, index, action):
        board = self._board
        agents = self._agents
        x, y, facing, timer = agents[index]
        moves = board.ghost_moves.get((x, y, facing))
        if moves is None:
            moves = (facing,)
        if action not in moves and not (action == STOP and not moves):
            raise IllegalAction(index, action, moves, self)
        dx, dy = (SCARED_VECTORS if timer > 0 else GHOST_VECTORS)[action]
        x += dx
        y += dy
        if action != STOP:
            facing = action
        if timer == 1:
            x, y = int(x + 0.5), int(y + 0.5)
        if timer > 0:
            timer -= 1
        change = 0
        lose = False
        px, py, _, _ = agents[0]
        if abs(x - px) + abs(y - py) <= COLLISION_TOLERANCE:
            if timer > 0:
                change = GHOST_SCORE
                x, y = board.starts[index]
                facing, timer = STOP, 0
            else:
                change = -LOSE_PENALTY
                lose = True
        state = _make(
            board,
            agents[:index] + ((x, y, facing, timer),) + agents[index + 1 :],
            self._food,
            self._capsules,
            self._score + change,
            False,
            lose,
            self._food_grid,
        )
        return state if lose or index < len(agents) - 1 else _interned(state)


class StateData:
    """The classic ``state.data``: ``layout``, ``agentStates``, ``food``, ``capsules``,
    ``score``, ``_win``, ``_lose`` (a snapshot; changing it changes nothing)."""

    def __init__(self, state: GameState):
        self.layout = state._board.layout
        self.agentStates = [state._agent_state(i) for i in range(len(state._agents))]
        self.food = state.getFood().copy()
        self.capsules = list(state._capsules)
        self.score = state._score
        self._win = state._win
        self._lose = state._lose


INTERNED_KEPT = 100_000  # states remembered per board (forgotten all at once when full)


def _interned(state: GameState) -> GameState:
    """The state Pac-Man is about to see, or an equal one made before on the same board.

    A learning agent keys its table by ``(state, action)``: a key that is the same object
    as the one stored is found without calling ``GameState.__eq__`` (a Python call, most
    of a lookup's cost), so equal states are handed out as one object. Only the states
    Pac-Man moves from are looked up (not the ones between the ghosts' moves, nor the
    last of a game); the table is the board's, shared by every game on it."""
    key = (state._agents, state._food, state._capsules, state._score)
    table = state._board.tables.interned
    known = table.get(key)
    if known is not None and not (known._win or known._lose):
        return known
    if len(table) >= INTERNED_KEPT:
        table.clear()
    state._hash = hash(key)  # what __hash__ computes
    table[key] = state
    return state


def initial_state(layout, num_ghosts: int | None = None) -> GameState:
    """The start of a game on ``layout``, with at most ``num_ghosts`` ghosts (all the
    board's ghosts when None)."""
    starts = []
    ghosts = 0
    for is_pacman, position in layout.agentPositions:
        if not is_pacman:
            if num_ghosts is not None and ghosts >= num_ghosts:
                continue
            ghosts += 1
        starts.append(position)
    board = Board(layout, starts)
    agents = tuple((x, y, STOP, 0) for x, y in starts)
    return _interned(
        _make(
            board, agents, layout.tables.initial_food, tuple(layout.capsules), 0, False, False, None
        )
    )


def agents_of(state: GameState) -> tuple:
    """The agents of a state as ``(x, y, direction, scared_timer)`` tuples."""
    return state._agents


def food_mask(state: GameState) -> int:
    return state._food


def board_of(state: GameState) -> Board:
    return state._board


def replace(state: GameState, **fields) -> GameState:
    """A state like ``state`` with some of ``agents``, ``food`` (a mask), ``capsules``,
    ``score``, ``win``, ``lose`` replaced (for tests and recorded states)."""
    return _make(
        state._board,
        tuple(fields.get("agents", state._agents)),
        fields.get("food", state._food),
        tuple(fields.get("capsules", state._capsules)),
        fields.get("score", state._score),
        fields.get("win", state._win),
        fields.get("lose", state._lose),
        None,
    )


def state_to_record(state: GameState) -> dict:
    """A JSON-ready description of a state (the board's layout is stored apart)."""
    record = {
        "agents": [[x, y, facing, timer] for x, y, facing, timer in state._agents],
        "food": [list(p) for p in state._board.tables.food_positions(state._food)],
        "capsules": [list(p) for p in state._capsules],
        "score": state._score,
    }
    if state._win:
        record["result"] = "win"
    elif state._lose:
        record["result"] = "lose"
    return record


class RecordError(ValueError):
    """A recorded state that does not fit its board: ``field`` names the part."""

    def __init__(self, field: str, reason: str):
        self.field = field
        super().__init__(f"{field}: {reason}")


def state_from_record(record: dict, layout, num_ghosts: int | None = None) -> GameState:
    """The state a :func:`state_to_record` dict describes, on ``layout``."""
    start = initial_state(layout, num_ghosts)
    board = start._board
    tables = board.tables
    raw_agents = record.get("agents")
    if not isinstance(raw_agents, list) or len(raw_agents) != len(start._agents):
        raise RecordError("agents", f"{len(start._agents)} agents expected, Pac-Man first")
    agents = []
    for index, item in enumerate(raw_agents):
        where = f"agents[{index}]"
        if not (isinstance(item, list) and len(item) == 4):
            raise RecordError(where, "[x, y, direction, scared_timer] expected")
        x, y, facing, timer = item
        for value in (x, y):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise RecordError(where, "x and y must be numbers")
            if value * 2 != int(value * 2):
                raise RecordError(where, "x and y must be whole or half numbers")
        if facing not in VECTORS:
            raise RecordError(where, f"unknown direction {facing!r}")
        if isinstance(timer, bool) or not isinstance(timer, int) or timer < 0:
            raise RecordError(where, "the scared timer must be an integer >= 0")
        col, row = int(x + 0.5), int(y + 0.5)
        if not (0 <= col < tables.width and 0 <= row < tables.height) or tables.walls[col][row]:
            raise RecordError(where, f"({x}, {y}) is not an open cell of the board")
        if index == 0 and (x != col or y != row or timer):
            raise RecordError(where, "Pac-Man stands on a grid point and is never scared")
        agents.append((x, y, facing, timer))
    food = 0
    for position in _positions(record.get("food"), "food"):
        if position not in tables.food_bit or tables.walls[position[0]][position[1]]:
            raise RecordError("food", f"{list(position)} is not an open cell of the board")
        food |= tables.food_bit[position]
    capsules = []
    for position in _positions(record.get("capsules"), "capsules"):
        if position not in tables.food_bit or tables.walls[position[0]][position[1]]:
            raise RecordError("capsules", f"{list(position)} is not an open cell of the board")
        capsules.append(position)
    score = record.get("score")
    if isinstance(score, bool) or not isinstance(score, int):
        raise RecordError("score", "an integer expected")
    result = record.get("result")
    if result not in (None, "win", "lose"):
        raise RecordError("result", "'win', 'lose' or absent")
    return _make(
        board,
        tuple(agents),
        food,
        tuple(capsules),
        score,
        result == "win",
        result == "lose",
        None,
    )


def _positions(value, field):
    if not isinstance(value, list):
        raise RecordError(field, "a list of [x, y] expected")
    positions = []
    for item in value:
        if not (
            isinstance(item, list)
            and len(item) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in item)
        ):
            raise RecordError(field, f"{item!r} is not [x, y] with integers")
        positions.append((item[0], item[1]))
    return positions
