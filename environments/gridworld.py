"""Gridworld MDPs: the classic layouts, grids from text, an environment and a runner.

Conventions (DESIGN section 3): a state is ``(x, y)`` with ``(0, 0)`` at the bottom left,
or ``'TERMINAL_STATE'``. An open cell offers ``north west south east``; a numbered cell
offers only ``exit``, which leads to ``'TERMINAL_STATE'`` and earns that number. The
intended move happens with probability ``1 - noise`` and each perpendicular move with
``noise / 2``; a move into a wall or off the grid stays put. Every other action earns
the living reward.

Run ``python -m environments.gridworld --help`` for the runner.
"""

from __future__ import annotations

import math
import os
import random

from environments.classic import environment as _environment
from environments.classic import mdp as _mdp

TERMINAL_STATE = "TERMINAL_STATE"
EXIT = "exit"
MOVES = ("north", "west", "south", "east")
_DELTAS = {"north": (0, 1), "south": (0, -1), "east": (1, 0), "west": (-1, 0)}
_PERPENDICULAR = {
    "north": ("west", "east"),
    "south": ("west", "east"),
    "east": ("north", "south"),
    "west": ("north", "south"),
}

WALL = "#"
OPEN = "_"
START = "S"

# Rows from top to bottom, in the text notation of grid files.
LAYOUTS = {
    "BookGrid": ["_ _ _ 1", "_ # _ -1", "S _ _ _"],
    "BridgeGrid": [
        "# -100 -100 -100 -100 -100 #",
        "1 S _ _ _ _ 10",
        "# -100 -100 -100 -100 -100 #",
    ],
    "CliffGrid": ["_ _ _ _ _", "S _ _ _ 10", "-100 -100 -100 -100 -100"],
    "CliffGrid2": ["_ _ _ _ _", "8 S _ _ 10", "-100 -100 -100 -100 -100"],
    "DiscountGrid": [
        "_ _ _ _ _",
        "_ # _ _ _",
        "_ # 1 # 10",
        "S _ _ _ _",
        "-10 -10 -10 -10 -10",
    ],
    "MazeGrid": ["_ _ _ 1", "# # _ #", "_ # _ _", "_ # # _", "S _ _ _"],
}


class GridError(ValueError):
    """A grid that cannot be read: names the source and, where known, line and column."""

    def __init__(self, source: str, message: str, line: int | None = None, column=None):
        self.source = source
        self.line = line
        self.column = column
        where = source
        if line is not None:
            where += f", line {line}"
            if column is not None:
                where += f", column {column}"
        super().__init__(f"{where}: {message}")


def parse_grid(rows, source: str = "<grid>"):
    """Read a grid given as rows of text (top to bottom), or as one string with newlines.

    Returns a list of rows of cells (top row first), each cell ``'_'``, ``'#'``, ``'S'``
    or a float reward. Blank lines are skipped.
    """
    if isinstance(rows, str):
        rows = rows.splitlines()
    if not isinstance(rows, (list, tuple)) or not all(isinstance(r, str) for r in rows):
        raise GridError(source, "a grid is a list of strings, one row each")
    parsed = []
    line_numbers = []
    starts = []
    for line_number, text in enumerate(rows, start=1):
        if not text.strip():
            continue
        cells = []
        position = 0
        for token in text.split():
            column = text.index(token, position) + 1
            position = column - 1 + len(token)
            cells.append(_parse_cell(token, source, line_number, column))
            if token == START:
                starts.append((line_number, column))
        parsed.append(cells)
        line_numbers.append(line_number)
    if not parsed:
        raise GridError(source, "the grid is empty")
    width = len(parsed[0])
    for cells, line_number in zip(parsed, line_numbers):
        if len(cells) != width:
            raise GridError(
                source,
                f"ragged rows: this row has {len(cells)} cells, the first row has {width}",
                line_number,
            )
    if not starts:
        raise GridError(source, "no start cell: mark one open cell with S")
    if len(starts) > 1:
        line, column = starts[1]
        raise GridError(
            source, f"{len(starts)} start cells S; a grid has exactly one", line, column
        )
    return parsed


def _parse_cell(token, source, line, column):
    if token in (OPEN, WALL, START):
        return token
    try:
        value = float(token)
    except ValueError:
        raise GridError(
            source,
            f"unknown cell {token!r} (expected _ for open, # for a wall, S for the start "
            "or a number for an exit)",
            line,
            column,
        ) from None
    if not math.isfinite(value):
        raise GridError(
            source, f"an exit reward must be a finite number, not {token}", line, column
        )
    return value


def load_grid(name_or_path: str):
    """Rows of a grid from a layout name (case-insensitive, 'Grid' optional) or a file."""
    wanted = name_or_path.lower()
    for name, rows in LAYOUTS.items():
        if wanted in (name.lower(), name.lower().removesuffix("grid")):
            return list(rows), name
    if os.path.isfile(name_or_path):
        try:
            with open(name_or_path, encoding="utf-8") as handle:
                return handle.read().splitlines(), name_or_path
        except (OSError, UnicodeDecodeError) as error:
            raise GridError(name_or_path, f"cannot read the grid file: {error}") from None
    raise GridError(
        name_or_path,
        "not a layout name (" + ", ".join(LAYOUTS) + ") and no grid file at that path",
    )


def _checked_noise(noise) -> float:
    """``noise`` as a float; a ValueError unless it is a probability (NaN is not)."""
    value = float(noise)
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"noise must be a probability from 0 to 1, not {noise!r}")
    return value


class Gridworld(_mdp.MarkovDecisionProcess):
    """A gridworld MDP.

    ``grid`` is a layout name, a path, rows of text or a string; ``noise`` the chance of
    slipping sideways; ``living_reward`` the reward of every non-exit action.
    """

    def __init__(self, grid, noise: float = 0.2, living_reward: float = 0.0, source=None):
        if isinstance(grid, str) and "\n" not in grid and " " not in grid.strip():
            rows, source = load_grid(grid)
        else:
            rows = grid
        self.source = source or "<grid>"
        self.rows = parse_grid(rows, self.source)
        self.height = len(self.rows)
        self.width = len(self.rows[0])
        self.noise = _checked_noise(noise)
        self.livingReward = float(living_reward)
        self._start = None
        cells = []
        for x in range(self.width):
            for y in range(self.height):
                cell = self.cell(x, y)
                if cell == WALL:
                    continue
                cells.append((x, y))
                if cell == START:
                    self._start = (x, y)
        self._states = [TERMINAL_STATE] + cells
        self._open = frozenset(cells)
        self._exits = {c: self.cell(*c) for c in cells if isinstance(self.cell(*c), float)}
        self._actions: dict[object, tuple[str, ...]] = {
            c: (EXIT,) if c in self._exits else MOVES for c in cells
        }
        self._actions[TERMINAL_STATE] = ()
        self._transitions: dict = {}

    # -- the grid ------------------------------------------------------------------
    def cell(self, x: int, y: int):
        """The cell at ``(x, y)``: '_', '#', 'S' or an exit reward."""
        return self.rows[self.height - 1 - y][x]

    def is_exit(self, state) -> bool:
        return state in self._exits

    def grid_text(self) -> list[str]:
        """The grid in the text notation, rows top to bottom."""
        return [" ".join(_format_cell(cell) for cell in row) for row in self.rows]

    # -- the classic setters -------------------------------------------------------
    def setNoise(self, noise):
        self.noise = _checked_noise(noise)
        self._transitions.clear()

    def setLivingReward(self, reward):
        self.livingReward = float(reward)

    # -- the MDP interface ---------------------------------------------------------
    def getStates(self):
        return list(self._states)

    def getStartState(self):
        return self._start

    def getPossibleActions(self, state):
        try:
            return self._actions[state]
        except (KeyError, TypeError):
            raise ValueError(f"{state!r} is not a state of this gridworld") from None

    def getTransitionStatesAndProbs(self, state, action):
        key = (state, action)
        cached = self._transitions.get(key)
        if cached is None:
            cached = self._transitions[key] = tuple(self._compute_transitions(state, action))
        return list(cached)

    def _compute_transitions(self, state, action):
        if action not in self.getPossibleActions(state):
            raise ValueError(f"{action!r} is not a legal action in state {state!r}")
        if action == EXIT:
            return [(TERMINAL_STATE, 1.0)]
        side_a, side_b = _PERPENDICULAR[action]
        outcomes = {}
        for move, probability in (
            (action, 1.0 - self.noise),
            (side_a, self.noise / 2.0),
            (side_b, self.noise / 2.0),
        ):
            if probability <= 0.0:
                continue
            target = self._move(state, move)
            outcomes[target] = outcomes.get(target, 0.0) + probability
        return list(outcomes.items())

    def _move(self, state, move):
        dx, dy = _DELTAS[move]
        target = (state[0] + dx, state[1] + dy)
        return target if target in self._open else state

    def getReward(self, state, action, nextState):
        reward = self._exits.get(state)
        if reward is not None:
            return reward
        return 0.0 if state == TERMINAL_STATE else self.livingReward

    def isTerminal(self, state):
        return state == TERMINAL_STATE


def _format_cell(cell):
    if isinstance(cell, float):
        return str(int(cell)) if cell.is_integer() else repr(cell)
    return cell


def pick_outcome(outcomes, draw: float):
    """The next state that a uniform ``draw`` in [0, 1) selects from ``(state,
    probability)`` pairs, taken in their order."""
    cumulative = 0.0
    for next_state, probability in outcomes:
        cumulative += probability
        if draw < cumulative:
            return next_state
    return outcomes[-1][0]


class GridworldEnvironment(_environment.Environment):
    """A gridworld as an environment: an agent acts, the MDP's noise decides the outcome.

    ``rng`` is the source of randomness (a ``random.Random``); by default the ``random``
    module itself, as in the classic project.
    """

    def __init__(self, gridworld: Gridworld, rng=None):
        self.gridWorld = gridworld
        self.rng = rng if rng is not None else random
        self.reset()

    def getCurrentState(self):
        return self.state

    def getPossibleActions(self, state):
        return self.gridWorld.getPossibleActions(state)

    def doAction(self, action):
        state = self.state
        nextState = self.sample_next_state(state, action)
        reward = self.gridWorld.getReward(state, action, nextState)
        self.state = nextState
        return nextState, reward

    def sample_next_state(self, state, action):
        outcomes = self.gridWorld.getTransitionStatesAndProbs(state, action)
        return pick_outcome(outcomes, self.rng.random())

    def reset(self):
        self.state = self.gridWorld.getStartState()


if __name__ == "__main__":
    from environments.gridworld_runner import main

    raise SystemExit(main())
