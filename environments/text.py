"""Plain-text pictures of a gridworld: values with policy arrows, and Q-values."""

from __future__ import annotations

ARROW = {"north": "^", "south": "v", "east": ">", "west": "<", "exit": "x", None: " "}


def _number(value) -> str:
    return f"{value:.2f}" if isinstance(value, (int, float)) else "  ?  "


def values_grid(gridworld, values: dict, policy: dict | None = None, title: str = "") -> str:
    """Rows top to bottom; each cell the value, the policy's arrow after it."""
    width = 9
    lines = [title] if title else []
    border = "+" + "+".join("-" * width for _ in range(gridworld.width)) + "+"
    lines.append(border)
    for y in reversed(range(gridworld.height)):
        cells = []
        for x in range(gridworld.width):
            kind = gridworld.cell(x, y)
            if kind == "#":
                cells.append("#" * width)
                continue
            text = _number(values.get((x, y)))
            arrow = ARROW.get((policy or {}).get((x, y)), "?") if policy is not None else ""
            mark = "S" if kind == "S" else ("[" if isinstance(kind, float) else " ")
            cells.append(f"{mark}{text:>6}{arrow:<1} "[:width].ljust(width))
        lines.append("|" + "|".join(cells) + "|")
        lines.append(border)
    return "\n".join(lines)


def qvalues_table(gridworld, qvalues: dict, title: str = "") -> str:
    """One line per state: its Q-value for each legal action."""
    lines = [title] if title else []
    for state in gridworld.getStates():
        actions = gridworld.getPossibleActions(state)
        if not actions:
            continue
        parts = [f"{action} {_number(qvalues.get((state, action)))}" for action in actions]
        lines.append(f"  {state!s:<9} " + "  ".join(parts))
    return "\n".join(lines)
