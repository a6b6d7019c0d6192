"""Pac-Man boards: text files in the classic format, parsed into :class:`Layout`.

A board is rows of characters, top to bottom: ``%`` a wall, ``.`` food, ``o`` a
capsule, ``P`` Pac-Man, ``G`` a ghost (``1`` to ``4``: ghosts in that order), a space an
open cell. The last row is y = 0; x grows to the right. Whitespace at the end of a row
and blank lines after the last row are ignored. The border must be walls, every row as
wide as the first (the classic ignored extra characters past the first row's width; only
walls may stand there here), and there is exactly one Pac-Man. Anything else is refused
with a :class:`LayoutError` naming the file, the line and the column. :func:`check_playable`
also refuses a board that cannot be won (no food, or food out of Pac-Man's reach).

The boards shipped in ``layouts/`` are the classic project's, unchanged (UC Berkeley
CS188, http://ai.berkeley.edu; see ``layouts/README.md``).
"""

from __future__ import annotations

import os

from environments.classic.game import Actions, Directions, Grid

LAYOUT_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "layouts")
SUFFIX = ".lay"

WALL, FOOD, CAPSULE, PACMAN, GHOST, OPEN = "%", ".", "o", "P", "G", " "
NUMBERED_GHOSTS = "1234"
KNOWN = WALL + FOOD + CAPSULE + PACMAN + GHOST + OPEN + NUMBERED_GHOSTS

DIRECTIONS = (
    Directions.NORTH,
    Directions.SOUTH,
    Directions.EAST,
    Directions.WEST,
    Directions.STOP,
)


class LayoutError(ValueError):
    """A board that cannot be played: ``source`` (the file), ``line`` and ``column``
    (1-based, counted in the file; None when the fault has no place), ``reason``."""

    def __init__(self, source: str, reason: str, line: int | None = None, column=None):
        self.source = source
        self.reason = reason
        self.line = line
        self.column = column
        where = source
        if line is not None:
            where += f", line {line}"
            if column is not None:
                where += f", column {column}"
        super().__init__(f"layout {where}: {reason}")


def _read_shipped() -> dict:
    """The text of every shipped board, read when this module is imported: a grader's
    worker imports it before it gives up root, after which the project's folder may be
    unreadable (design-notes item 6)."""
    texts: dict[str, str] = {}
    try:
        names = sorted(os.listdir(LAYOUT_DIR))
    except OSError:
        return texts
    for name in names:
        if name.endswith(SUFFIX):
            try:
                with open(os.path.join(LAYOUT_DIR, name), encoding="utf-8") as handle:
                    texts[name[: -len(SUFFIX)]] = handle.read()
            except (OSError, UnicodeDecodeError):
                pass
    return texts


SHIPPED = _read_shipped()


def layout_names() -> list[str]:
    """The names of the boards shipped with the project, sorted."""
    return sorted(SHIPPED)


def find_layout(name: str) -> str:
    """The file of a board: a shipped name (``smallGrid``), or a path with or without
    ``.lay``. Raises :class:`LayoutError` when there is none."""
    candidates = []
    if os.sep in name or "/" in name or os.path.exists(name) or name.endswith(SUFFIX):
        candidates += [name, name + SUFFIX]
    else:
        candidates += [os.path.join(LAYOUT_DIR, name + SUFFIX), name, name + SUFFIX]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    known = ", ".join(layout_names())
    raise LayoutError(name, f"no such layout file or name (the names: {known})")


def load_layout(name: str) -> Layout:
    """Read and parse a board by name or path (see :func:`find_layout`)."""
    if name in SHIPPED and not os.path.exists(name):
        return parse_layout(SHIPPED[name], source=name + SUFFIX, name=name)
    path = find_layout(name)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except (OSError, UnicodeDecodeError) as error:
        raise LayoutError(path, f"cannot be read ({error})") from None
    label = os.path.basename(path)
    if os.path.dirname(os.path.abspath(path)) != LAYOUT_DIR:
        label = path
    stem = os.path.basename(path)
    if stem.endswith(SUFFIX):
        stem = stem[: -len(SUFFIX)]
    return parse_layout(text, source=label, name=stem)


def parse_layout(text: str, source: str = "<layout>", name: str | None = None) -> Layout:
    """Parse the text of a board (see the module's docstring for the rules)."""
    rows = []
    for number, raw in enumerate(text.splitlines(), start=1):
        rows.append((number, raw.rstrip()))
    while rows and not rows[-1][1]:
        rows.pop()
    if not rows:
        raise LayoutError(source, "the file holds no board (no rows)")
    width = len(rows[0][1])
    if width == 0:
        raise LayoutError(source, "the first row is empty", rows[0][0], 1)
    height = len(rows)
    grid_rows = []
    for index, (number, row) in enumerate(rows):
        for col, char in enumerate(row):
            if char not in KNOWN:
                raise LayoutError(
                    source,
                    f"unknown character {char!r} (a board holds % . o P G 1-4 and spaces)",
                    number,
                    col + 1,
                )
        if len(row) < width:
            raise LayoutError(
                source,
                f"the row is {len(row)} characters wide, the first row {width}",
                number,
                len(row) + 1,
            )
        for col in range(width, len(row)):
            if row[col] != WALL:
                raise LayoutError(
                    source,
                    f"{row[col]!r} past the first row's width ({width}); "
                    "only walls may stand there",
                    number,
                    col + 1,
                )
        last = index in (0, height - 1)
        for col in range(width):
            border = last or col in (0, width - 1)
            if border and row[col] != WALL:
                raise LayoutError(
                    source,
                    f"the border must be walls ('%'), found {row[col]!r}",
                    number,
                    col + 1,
                )
        grid_rows.append(row[:width])
    places = [
        (number, col + 1)
        for number, row in rows
        for col, char in enumerate(row[:width])
        if char == PACMAN
    ]
    if not places:
        raise LayoutError(source, "the board has no Pac-Man ('P')")
    if len(places) > 1:
        raise LayoutError(source, "a second Pac-Man ('P'); a board has one", *places[1])
    return Layout(grid_rows, name=name or source, source=source)


def check_playable(board: Layout) -> None:
    """Refuse (:class:`LayoutError`) a board whose game cannot be won: one with no food,
    or with food Pac-Man cannot walk to (with no ghost its game would never end). The
    runner asks this of a board; the engine plays any board."""
    rows = board.layoutText  # line index + 1 in the file: parse_layout drops no first row
    food = [
        (index, col)
        for index, row in enumerate(rows)
        for col, char in enumerate(row)
        if char == FOOD
    ]
    if not food:
        raise LayoutError(
            board.source,
            "the board has no food ('.'): Pac-Man wins by eating all of it, so he could never win",
        )
    start = next(
        (index, col)
        for index, row in enumerate(rows)
        for col, char in enumerate(row)
        if char == PACMAN
    )
    seen = {start}
    todo = [start]
    while todo:  # the cells Pac-Man can walk to (the border is walls)
        index, col = todo.pop()
        for cell in ((index + 1, col), (index - 1, col), (index, col + 1), (index, col - 1)):
            if cell not in seen and rows[cell[0]][cell[1]] != WALL:
                seen.add(cell)
                todo.append(cell)
    for index, col in food:
        if (index, col) not in seen:
            raise LayoutError(
                board.source,
                "Pac-Man cannot reach this food, so he could never win",
                index + 1,
                col + 1,
            )


class Layout:
    """A parsed board, with the classic attributes agent code reads.

    ``width``, ``height``, ``walls`` and ``food`` (:class:`Grid`), ``capsules`` (a list
    of ``(x, y)``), ``agentPositions`` (``(isPacman, (x, y))``, Pac-Man first, then the
    ghosts by number, ``G`` ghosts by position), ``numGhosts``, ``layoutText``.
    """

    def __init__(self, layoutText, name="<layout>", source="<layout>"):
        self.layoutText = list(layoutText)
        self.name = name
        self.source = source
        self.width = len(self.layoutText[0])
        self.height = len(self.layoutText)
        self.walls = Grid(self.width, self.height, False)
        self.food = Grid(self.width, self.height, False)
        self.capsules = []
        positions = []
        for y in range(self.height):
            row = self.layoutText[self.height - 1 - y]
            for x in range(self.width):
                char = row[x]
                if char == WALL:
                    self.walls[x][y] = True
                elif char == FOOD:
                    self.food[x][y] = True
                elif char == CAPSULE:
                    self.capsules.append((x, y))
                elif char == PACMAN:
                    positions.append((0, (x, y)))
                elif char == GHOST:
                    positions.append((1, (x, y)))
                elif char in NUMBERED_GHOSTS:
                    positions.append((int(char), (x, y)))
        positions.sort()
        self.agentPositions = [(order == 0, position) for order, position in positions]
        self.numGhosts = sum(1 for order, _ in positions if order > 0)
        self._tables = None

    def getNumGhosts(self):
        return self.numGhosts

    def isWall(self, pos):
        x, y = pos
        return self.walls[x][y]

    def deepCopy(self):
        return Layout(self.layoutText, self.name, self.source)

    def __str__(self):
        return "\n".join(self.layoutText)

    @property
    def tables(self) -> BoardTables:
        """What the engine precomputes once per board (shared by all its states)."""
        if self._tables is None:
            self._tables = BoardTables(self)
        return self._tables


class BoardTables:
    """Precomputed moves and food bits of one board.

    * ``pacman_moves[(x, y)]``: Pac-Man's legal actions on that grid point, in the order
      West, Stop, East, North, South, minus walls;
    * ``ghost_moves[(x, y, direction)]``: a ghost's legal actions there when it faces
      ``direction`` (no Stop; no reverse unless it is the only move);
    * ``food_bit[(x, y)]``: the bit of that cell in a state's food mask (``x * height + y``).
    """

    def __init__(self, layout: Layout):
        walls = layout.walls
        self.width = layout.width
        self.height = layout.height
        self.walls = walls
        self.open_cells = [
            (x, y) for x in range(layout.width) for y in range(layout.height) if not walls[x][y]
        ]
        self.pacman_moves = {}
        self.ghost_moves = {}
        for x, y in self.open_cells:
            possible = tuple(
                direction
                for direction, (dx, dy) in Actions._directionsAsList
                if not walls[x + dx][y + dy]
            )
            self.pacman_moves[(x, y)] = possible
            for facing in DIRECTIONS:
                moves = [d for d in possible if d != Directions.STOP]
                reverse = Directions.REVERSE[facing]
                if reverse in moves and len(moves) > 1:
                    moves.remove(reverse)
                self.ghost_moves[(x, y, facing)] = tuple(moves)
        self.food_bit = {
            (x, y): 1 << (x * layout.height + y)
            for x in range(layout.width)
            for y in range(layout.height)
        }
        self.initial_food = 0
        for position in layout.food.asList():
            self.initial_food |= self.food_bit[position]
        self._grids: dict[int, Grid] = {}
        self.interned: dict = {}  # engine._interned's states

    def food_grid(self, mask: int) -> Grid:
        """A fresh :class:`Grid` of the food in ``mask``."""
        height = self.height
        grid = Grid(self.width, height, False)
        column_mask = (1 << height) - 1
        for x in range(self.width):
            bits = (mask >> (x * height)) & column_mask
            if bits:
                grid.data[x] = [bool(bits >> y & 1) for y in range(height)]
        return grid

    def food_positions(self, mask: int) -> list:
        """The cells with food, column by column (the order of ``Grid.asList``)."""
        positions = []
        height = self.height
        while mask:
            low = mask & -mask
            index = low.bit_length() - 1
            positions.append((index // height, index % height))
            mask ^= low
        return positions
