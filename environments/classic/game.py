"""The few game names that agent files in the classic dialect import.

Only names are needed here (``Agent``, ``Directions``, ``Actions``): the Pac-Man game
itself is not part of this project, but classic files that define Pac-Man agents must
still import cleanly.
"""


class Agent:
    """Anything that chooses actions. Subclasses implement ``getAction(state)``."""

    def __init__(self, index=0):
        self.index = index

    def getAction(self, state):
        raise NotImplementedError


class Directions:
    NORTH = "North"
    SOUTH = "South"
    EAST = "East"
    WEST = "West"
    STOP = "Stop"

    LEFT = {NORTH: WEST, WEST: SOUTH, SOUTH: EAST, EAST: NORTH, STOP: STOP}
    RIGHT = {value: key for key, value in LEFT.items()}
    REVERSE = {NORTH: SOUTH, SOUTH: NORTH, EAST: WEST, WEST: EAST, STOP: STOP}


class Actions:
    """Conversions between direction names and unit vectors."""

    _VECTORS = {
        Directions.NORTH: (0, 1),
        Directions.SOUTH: (0, -1),
        Directions.EAST: (1, 0),
        Directions.WEST: (-1, 0),
        Directions.STOP: (0, 0),
    }

    @staticmethod
    def reverseDirection(action):
        return Directions.REVERSE.get(action, action)

    @staticmethod
    def directionToVector(direction, speed=1.0):
        dx, dy = Actions._VECTORS[direction]
        return (dx * speed, dy * speed)

    @staticmethod
    def vectorToDirection(vector):
        dx, dy = vector
        if dy > 0:
            return Directions.NORTH
        if dy < 0:
            return Directions.SOUTH
        if dx < 0:
            return Directions.WEST
        if dx > 0:
            return Directions.EAST
        return Directions.STOP
