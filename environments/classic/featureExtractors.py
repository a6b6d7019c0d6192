"""Feature extractors for approximate Q-learning: ``getFeatures(state, action)``.

``IdentityExtractor``, ``CoordinateExtractor`` and ``ScaledCoordinateExtractor`` work on
any state; ``SimpleExtractor`` describes a Pac-Man state by four features (see its
docstring), with ``closestFood``.
"""

import sys
from collections import deque

from environments.classic import util
from environments.classic.game import Actions


class FeatureExtractor:
    def getFeatures(self, state, action):
        """A ``util.Counter`` of feature values for the pair ``(state, action)``."""
        raise NotImplementedError


class IdentityExtractor(FeatureExtractor):
    """One indicator feature per state-action pair: the tabular case."""

    def getFeatures(self, state, action):
        features = util.Counter()
        features[(state, action)] = 1.0
        return features


class CoordinateExtractor(FeatureExtractor):
    """For a gridworld state ``(x, y)``: indicators of the state, its x, its y, the action."""

    def getFeatures(self, state, action):
        features = util.Counter()
        features[state] = 1.0
        if isinstance(state, tuple) and len(state) == 2:
            features[f"x={state[0]}"] = 1.0
            features[f"y={state[1]}"] = 1.0
        features[f"action={action}"] = 1.0
        return features


class ScaledCoordinateExtractor(FeatureExtractor):
    """For a gridworld state ``(x, y)``: features whose values are not 1, so that an
    update must weigh each weight's step by its feature's value. A bias of 0.5, the
    state's indicator (1.0), and per action the scaled coordinates ``(x + 1) / 4`` and
    ``(y + 1) / 4``; a state that is not a pair of coordinates gets the bias and the
    state's indicator only."""

    def getFeatures(self, state, action):
        features = util.Counter()
        features["bias"] = 0.5
        features[state] = 1.0
        if isinstance(state, tuple) and len(state) == 2:
            features[(action, "x")] = (state[0] + 1) / 4
            features[(action, "y")] = (state[1] + 1) / 4
        return features


def closestFood(pos, food, walls):
    """The number of moves from ``pos`` to the nearest food (breadth-first over open
    cells); None when no food can be reached."""
    start = (int(pos[0]), int(pos[1]))
    frontier = deque([(start, 0)])
    seen = {start}
    while frontier:
        (x, y), distance = frontier.popleft()
        if food[x][y]:
            return distance
        for neighbour in Actions.getLegalNeighbors((x, y), walls):
            if neighbour not in seen:
                seen.add(neighbour)
                frontier.append((neighbour, distance + 1))
    return None


class SimpleExtractor(FeatureExtractor):
    """Four features of a Pac-Man state and action, each divided by 10:

    * ``bias``: 1.0;
    * ``#-of-ghosts-1-step-away``: how many ghosts could reach, in one move, the cell
      Pac-Man moves to (the ghost's own cell or one of its legal neighbours; scared
      ghosts count too);
    * ``eats-food``: 1.0 when no ghost is that close and the cell has food;
    * ``closest-food``: the distance from that cell to the nearest food, divided by the
      board's width times its height (absent when no food can be reached).
    """

    def getFeatures(self, state, action):
        engine = sys.modules.get("environments.pacman.engine")
        if engine is not None and type(state) is engine.GameState:
            features = _simple_features(state, action)
            if features is not None:
                return features
        food = state.getFood()
        walls = state.getWalls()
        ghosts = state.getGhostPositions()
        features = util.Counter()
        features["bias"] = 1.0
        x, y = state.getPacmanPosition()
        dx, dy = Actions.directionToVector(action)
        target = (int(x + dx), int(y + dy))
        features["#-of-ghosts-1-step-away"] = sum(
            target in Actions.getLegalNeighbors(ghost, walls) for ghost in ghosts
        )
        if not features["#-of-ghosts-1-step-away"] and food[target[0]][target[1]]:
            features["eats-food"] = 1.0
        distance = closestFood(target, food, walls)
        if distance is not None:
            features["closest-food"] = float(distance) / (walls.width * walls.height)
        features.divideAll(10.0)
        return features


# -- SimpleExtractor on the engine's own states, without a Grid or a search per call ---
#
# The same features, in the same order, with the same floats as the code above; what a
# board never changes (which cells neighbour which) is computed once per board, and the
# distance to the nearest food once per (cell, food) pair: a Q-learning step asks for
# the features of one state and action three times (choosing, updating, choosing again),
# and the food changes only when Pac-Man eats. The state's food is read from the state
# itself, not from a Grid that agent code may have changed.

_MISSING = object()
DISTANCES_KEPT = 50_000  # remembered distances per board (cleared when full: a few MB)


class _BoardFeatures:
    """One board's neighbours (``Actions.getLegalNeighbors`` of every cell) and the
    distances to the nearest food found so far."""

    __slots__ = ("neighbours", "neighbour_sets", "food_bit", "cells", "distances")

    def __init__(self, tables):
        walls = tables.walls
        self.food_bit = tables.food_bit
        self.cells = walls.width * walls.height
        self.neighbours = {
            cell: tuple(Actions.getLegalNeighbors(cell, walls)) for cell in tables.food_bit
        }
        self.neighbour_sets = {cell: set(near) for cell, near in self.neighbours.items()}
        self.distances: dict = {}

    def distance(self, start, food):
        """``closestFood(start, ...)`` for the food mask ``food``."""
        key = (start, food)
        known = self.distances.get(key, _MISSING)
        if known is not _MISSING:
            return known
        bits, neighbours = self.food_bit, self.neighbours
        found = None
        frontier = deque([(start, 0)])
        seen = {start}
        while frontier:
            cell, distance = frontier.popleft()
            if food & bits[cell]:
                found = distance
                break
            for neighbour in neighbours[cell]:
                if neighbour not in seen:
                    seen.add(neighbour)
                    frontier.append((neighbour, distance + 1))
        if len(self.distances) >= DISTANCES_KEPT:
            self.distances.clear()
        self.distances[key] = found
        return found


def _simple_features(state, action):
    """SimpleExtractor's features of an engine state, or None where the general code
    must answer (an action that is not a direction, a target off the board)."""
    vector = Actions._VECTORS.get(action) if isinstance(action, str) else None
    if vector is None:
        return None
    tables = state._board.tables
    board = getattr(tables, "simple_features", None)
    if board is None:
        board = tables.simple_features = _BoardFeatures(tables)
    x, y = state.getPacmanPosition()
    dx, dy = vector
    target = (int(x + dx), int(y + dy))
    bit = board.food_bit.get(target)
    if bit is None:
        return None
    near = board.neighbour_sets
    ghosts = 0
    for gx, gy, _, _ in state._agents[1:]:
        cell = (int(gx + 0.5), int(gy + 0.5))
        around = near.get(cell)
        if around is None:
            return None
        ghosts += target in around
    # Each value divided by 10.0 as it is stored: what divideAll(10.0) gives, bit for bit.
    features = util.Counter()
    features["bias"] = 1.0 / 10.0
    features["#-of-ghosts-1-step-away"] = ghosts / 10.0
    food = state._food
    if not ghosts and food & bit:
        features["eats-food"] = 1.0 / 10.0
    distance = board.distance(target, food)
    if distance is not None:
        features["closest-food"] = float(distance) / board.cells / 10.0
    return features
