"""Drawing, on matplotlib's Agg canvas only (never pyplot, never a window).

matplotlib is imported inside the functions that draw, so importing this module costs
nothing. Values are coloured with the diverging map ``coolwarm`` (blue for negative,
red for positive, pale at zero): a blue-red contrast stays readable for red-green
colour-blind readers, and every number is also printed in its cell.
"""

from __future__ import annotations

ARROWS = {"north": (0, 1), "south": (0, -1), "east": (1, 0), "west": (-1, 0)}
_WALL = "#444444"


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(figure)
    return figure


def _norm(numbers):
    from matplotlib.colors import TwoSlopeNorm

    numbers = [n for n in numbers if isinstance(n, (int, float))]
    low = min(numbers, default=-1.0)
    high = max(numbers, default=1.0)
    bound = max(abs(low), abs(high), 1e-9)
    return TwoSlopeNorm(vcenter=0.0, vmin=-bound, vmax=bound)


def _short(number) -> str:
    """A number in at most five or six characters, for the small Q-value triangles."""
    if not isinstance(number, (int, float)):
        return "?"
    magnitude = abs(number)
    return (
        f"{number:.2f}"
        if magnitude < 10
        else f"{number:.1f}"
        if magnitude < 100
        else (f"{number:.0f}")
    )


def _text_color(rgba) -> str:
    red, green, blue = rgba[:3]
    return "black" if 0.299 * red + 0.587 * green + 0.114 * blue > 0.5 else "white"


def draw_gridworld(
    gridworld, values=None, qvalues=None, policy=None, title="", path=None, marked=()
):
    """Values with policy arrows (left) and Q-values as the four triangles of each cell
    (right). ``values``: {state: v}; ``qvalues``: {(state, action): q}; ``policy``:
    {state: action}; ``marked``: cells to outline (for instance those that differ).
    Writes a PNG to ``path`` when given and returns the figure."""
    panels = [name for name, data in (("values", values), ("qvalues", qvalues)) if data]
    panels = panels or ["values"]
    cell = 1.1 if max(gridworld.width, gridworld.height) <= 8 else 0.5
    width = max(3.0, gridworld.width * cell) * len(panels) + 0.6
    height = max(2.5, gridworld.height * cell) + 0.8
    figure = _figure(width, height)
    cmap = _colormap()
    numbers = list((values or {}).values()) + list((qvalues or {}).values())
    norm = _norm(numbers)
    for index, panel in enumerate(panels):
        axes = figure.add_subplot(1, len(panels), index + 1)
        _grid_axes(axes, gridworld)
        if panel == "values":
            axes.set_title("values and policy", fontsize=10)
            _draw_values(axes, gridworld, values or {}, policy or {}, cmap, norm)
        else:
            axes.set_title("Q-values", fontsize=10)
            _draw_qvalues(axes, gridworld, qvalues, cmap, norm)
        for state in marked:
            _outline(axes, state)
    if title:
        figure.suptitle(title, fontsize=11)
    figure.tight_layout()
    if path:
        figure.savefig(path)
    return figure


def _colormap():
    import matplotlib

    return matplotlib.colormaps["coolwarm"]


def _grid_axes(axes, gridworld):
    axes.set_xlim(0, gridworld.width)
    axes.set_ylim(0, gridworld.height)
    axes.set_aspect("equal")
    axes.set_xticks([x + 0.5 for x in range(gridworld.width)])
    axes.set_xticklabels([str(x) for x in range(gridworld.width)], fontsize=7)
    axes.set_yticks([y + 0.5 for y in range(gridworld.height)])
    axes.set_yticklabels([str(y) for y in range(gridworld.height)], fontsize=7)
    axes.tick_params(length=0)


def _font(gridworld) -> float:
    return 9 if max(gridworld.width, gridworld.height) <= 8 else 5


def _draw_values(axes, gridworld, values, policy, cmap, norm):
    from matplotlib.patches import FancyArrow, Rectangle

    font = _font(gridworld)
    for x in range(gridworld.width):
        for y in range(gridworld.height):
            kind = gridworld.cell(x, y)
            if kind == "#":
                axes.add_patch(Rectangle((x, y), 1, 1, color=_WALL))
                continue
            value = values.get((x, y))
            color = cmap(norm(value)) if isinstance(value, (int, float)) else (1, 1, 1, 1)
            axes.add_patch(Rectangle((x, y), 1, 1, facecolor=color, edgecolor="white"))
            ink = _text_color(color)
            label = f"{value:.2f}" if isinstance(value, (int, float)) else "?"
            if isinstance(kind, float):
                axes.add_patch(
                    Rectangle((x + 0.08, y + 0.08), 0.84, 0.84, fill=False, edgecolor=ink, lw=1)
                )
            axes.text(x + 0.5, y + 0.5, label, ha="center", va="center", fontsize=font, color=ink)
            if kind == "S":
                axes.text(
                    x + 0.08,
                    y + 0.9,
                    "S",
                    ha="left",
                    va="top",
                    fontsize=font - 1,
                    color=ink,
                    weight="bold",
                )
            action = policy.get((x, y))
            if action in ARROWS:
                dx, dy = ARROWS[action]
                axes.add_patch(
                    FancyArrow(
                        x + 0.5 + dx * 0.22,
                        y + 0.5 + dy * 0.22,
                        dx * 0.18,
                        dy * 0.18,
                        width=0.03,
                        head_width=0.12,
                        head_length=0.08,
                        color=ink,
                    )
                )


def _draw_qvalues(axes, gridworld, qvalues, cmap, norm):
    from matplotlib.patches import Polygon, Rectangle

    font = _font(gridworld) - 1
    for x in range(gridworld.width):
        for y in range(gridworld.height):
            kind = gridworld.cell(x, y)
            if kind == "#":
                axes.add_patch(Rectangle((x, y), 1, 1, color=_WALL))
                continue
            centre = (x + 0.5, y + 0.5)
            if isinstance(kind, float):
                q = qvalues.get(((x, y), "exit"))
                color = cmap(norm(q)) if isinstance(q, (int, float)) else (1, 1, 1, 1)
                axes.add_patch(Rectangle((x, y), 1, 1, facecolor=color, edgecolor="white"))
                label = _short(q)
                axes.text(
                    *centre,
                    f"exit\n{label}",
                    ha="center",
                    va="center",
                    fontsize=font,
                    color=_text_color(color),
                )
                continue
            corners = {
                "north": [(x, y + 1), (x + 1, y + 1)],
                "south": [(x, y), (x + 1, y)],
                "east": [(x + 1, y), (x + 1, y + 1)],
                "west": [(x, y), (x, y + 1)],
            }
            for action, (a, b) in corners.items():
                q = qvalues.get(((x, y), action))
                color = cmap(norm(q)) if isinstance(q, (int, float)) else (1, 1, 1, 1)
                axes.add_patch(
                    Polygon([a, b, centre], closed=True, facecolor=color, edgecolor="white", lw=0.8)
                )
                dx, dy = ARROWS[action]
                label = _short(q)
                axes.text(
                    x + 0.5 + dx * 0.3,
                    y + 0.5 + dy * 0.32,
                    label,
                    ha="center",
                    va="center",
                    fontsize=font,
                    color=_text_color(color),
                )


def _outline(axes, state):
    from matplotlib.patches import Rectangle

    if isinstance(state, tuple):
        x, y = state
        axes.add_patch(
            Rectangle(
                (x + 0.03, y + 0.03),
                0.94,
                0.94,
                fill=False,
                edgecolor="black",
                lw=2.5,
                linestyle="--",
            )
        )


# -- the crawler -------------------------------------------------------------------------
class CrawlerDrawing:
    """The crawler on one figure, its artists updated in place (creating new artists per
    frame, or pymunk's deprecated matplotlib drawing, is about ten times slower)."""

    def __init__(self, width: float = 6.0, height: float = 2.6, view: float = 420.0):
        from matplotlib.lines import Line2D
        from matplotlib.patches import Polygon

        self.figure = _figure(width, height)
        self.axes = self.figure.add_axes((0.02, 0.12, 0.96, 0.8))
        self.axes.set_aspect("equal")
        self.axes.set_yticks([])
        self.view = view
        self.axes.set_ylim(-15, 150)
        self.axes.axhline(0, color="#555555", lw=2)
        self.body = Polygon([(0, 0)] * 4, closed=True, facecolor="#3b6fb6", edgecolor="black")
        self.axes.add_patch(self.body)
        self.limbs = Line2D([], [], color="#e08a1e", lw=4, solid_capstyle="round")
        self.axes.add_line(self.limbs)
        self.text = self.axes.text(0.01, 0.92, "", transform=self.axes.transAxes, fontsize=9)
        self.start_x = None

    def update(self, robot, caption: str = "") -> None:
        points = robot.limb_points()
        if self.start_x is None:
            self.start_x = robot.x
        self.body.set_xy(robot.body_corners())
        self.limbs.set_data([p[0] for p in points], [p[1] for p in points])
        centre = robot.x
        self.axes.set_xlim(centre - self.view / 2, centre + self.view / 2)
        distance = robot.x - self.start_x
        self.text.set_text(f"{caption}  distance {distance:+.0f}")

    def rgb_array(self):
        return figure_rgb_array(self.figure)


class CrawlerAnimation:
    """Frames of the crawler (a :class:`CrawlerDrawing`) written to a GIF with
    PillowWriter."""

    def __init__(
        self, path: str, fps: int = 20, width: float = 6.0, height: float = 2.6, view: float = 420.0
    ):
        from matplotlib.animation import PillowWriter

        self.drawing = CrawlerDrawing(width, height, view)
        self.figure = self.drawing.figure
        self.writer = PillowWriter(fps=fps)
        self.writer.setup(self.figure, path, dpi=80)
        self.frames = 0

    def frame(self, robot, caption: str = "") -> None:
        self.drawing.update(robot, caption)
        self.writer.grab_frame()
        self.frames += 1

    def close(self) -> None:
        self.writer.finish()


def figure_rgb_array(figure):
    """A drawn figure as a height x width x 3 array of uint8."""
    import numpy

    figure.canvas.draw()
    return numpy.asarray(figure.canvas.buffer_rgba())[:, :, :3].copy()


def learning_curve(curve: list, path: str, title: str = "") -> None:
    """Velocity (average reward per action over each window) against training steps."""
    figure = _figure(6.0, 3.2)
    axes = figure.add_subplot(1, 1, 1)
    steps = [point["step"] for point in curve]
    velocity = [point["velocity"] for point in curve]
    axes.plot(steps, velocity, color="#3b6fb6", lw=1.8)
    axes.axhline(0, color="#888888", lw=0.8)
    axes.set_xlabel("training steps (actions)")
    axes.set_ylabel("velocity (units per action)")
    axes.grid(alpha=0.3)
    if title:
        axes.set_title(title, fontsize=10)
    figure.tight_layout()
    figure.savefig(path)


def draw_comparison(
    gridworld, expected: dict, actual: dict, marked=(), title="", caption="", path=None
):
    """Expected (top row) against actual (bottom row): values with policy arrows, and
    Q-values as triangles; ``marked`` cells (those that differ) are outlined in both.
    ``expected`` and ``actual`` hold ``values``, ``qvalues`` and ``policy`` tables."""
    cell = 1.0 if max(gridworld.width, gridworld.height) <= 8 else 0.5
    panel_w = max(3.2, gridworld.width * cell)
    panel_h = max(2.4, gridworld.height * cell)
    figure = _figure(2 * panel_w + 0.8, 2 * panel_h + 1.4 + (0.3 if caption else 0))
    cmap = _colormap()
    numbers = [
        v
        for table in (expected, actual)
        for name in ("values", "qvalues")
        for v in table.get(name, {}).values()
        if isinstance(v, (int, float))
    ]
    norm = _norm(numbers)
    for row, (label, table) in enumerate((("expected", expected), ("yours", actual))):
        for col, panel in enumerate(("values", "qvalues")):
            axes = figure.add_subplot(2, 2, 2 * row + col + 1)
            _grid_axes(axes, gridworld)
            if panel == "values":
                axes.set_title(f"{label}: values and greedy actions", fontsize=9)
                _draw_values(
                    axes, gridworld, table.get("values", {}), table.get("policy", {}), cmap, norm
                )
            else:
                axes.set_title(f"{label}: Q-values", fontsize=9)
                _draw_qvalues(axes, gridworld, table.get("qvalues", {}), cmap, norm)
            for state in marked:
                _outline(axes, state)
    if title:
        figure.suptitle(title, fontsize=9)
    if caption:
        figure.text(0.01, 0.01, caption, fontsize=7, family="monospace", va="bottom")
    figure.tight_layout(rect=(0, 0.06 if caption else 0, 1, 0.95))
    if path:
        figure.savefig(path)
    return figure
