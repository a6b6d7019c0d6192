"""Feedback for failed grid tests: a PNG of expected against actual, and a compact text
diff for the terminal. Made only for failures (and never for hidden tests, whose
expectations stay secret), so a passing run never imports matplotlib."""

from __future__ import annotations

import os

from autograder import compare
from autograder.display import plural, show_state
from autograder.protocol import decode_state


def _tables(checkpoint: dict) -> dict:
    return {
        "values": {decode_state(e["state"]): e["value"] for e in checkpoint.get("values", [])},
        "qvalues": {
            (decode_state(e["state"]), e["action"]): e["value"]
            for e in checkpoint.get("qvalues", [])
        },
        "policy": {decode_state(e["state"]): e["actions"][0] for e in checkpoint.get("policy", [])},
    }


def _numbers_only(table: dict) -> dict:
    return {key: value for key, value in table.items() if isinstance(value, float)}


def applies(test, details: dict) -> bool:
    return (
        not getattr(test, "hidden", False)
        and test.data.get("environment", {}).get("type") == "gridworld"
        and "checkpoint" in details
        and "actual" in details
        and "checkpoints" in test.data
    )


def compare_tables(test, details: dict):
    from autograder.kinds._common import check_gridworld

    data = test.data
    checkpoint = data["checkpoints"][details["checkpoint"]]
    expected = _tables(checkpoint)
    raw = compare.index_outputs(details["actual"])
    actual = {
        "values": _numbers_only(raw["values"]),
        "qvalues": _numbers_only(raw["qvalues"]),
        "policy": {k: v for k, v in raw["policy"].items() if isinstance(v, str)},
    }
    marked = cells_of(_mismatches(test, details))
    return check_gridworld(data["environment"], ""), checkpoint, expected, actual, marked


GRID_MISMATCHES = ("value", "qvalue", "policy")  # the rest (weights, model) are not cells


def cells_of(mismatches) -> list:
    """The grid cells that differ, each once, in the order the differences are reported
    (the first is the one the message names). Only values, Q-values and actions are about
    cells: a weight's feature may be anything an extractor made, so keys are never sorted
    or compared with one another."""
    cells = []
    for mismatch in mismatches:
        state = mismatch.state
        is_cell = (
            isinstance(state, tuple)
            and len(state) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in state)
        )
        if mismatch.what in GRID_MISMATCHES and is_cell and state not in cells:
            cells.append(state)
    return cells


def _mismatches(test, details: dict) -> list:
    """The differences the message reports, in its order (the kind gives them; a kind
    that does not has them found again)."""
    if details.get("mismatches") is not None:
        return details["mismatches"]
    checkpoint = test.data["checkpoints"][details["checkpoint"]]
    raw = compare.index_outputs(details["actual"])
    return compare.compare_checkpoint(checkpoint, raw, compare.tolerance_of(test.data))


def label(checkpoint: dict) -> str:
    if "iterations" in checkpoint:
        return f"after {plural(checkpoint['iterations'], 'iteration')}"
    if "after" in checkpoint:
        return f"after {plural(checkpoint['after'], 'update')}"
    return "after ? updates"


def recent_transitions(test, checkpoint: dict, count: int = 5) -> list[str]:
    after = checkpoint.get("after")
    transitions = test.data.get("transitions")
    if after is None or not transitions:
        return []
    lines = []
    for index in range(max(0, after - count), after):
        s, a, s2, r = transitions[index]
        lines.append(f"{index + 1:>5}: {show_state(s)} --{a}--> {show_state(s2)}  reward {r:g}")
    return lines


def write_picture(test, details: dict, folder: str, name: str) -> str:
    from environments import render

    mdp, checkpoint, expected, actual, marked = compare_tables(test, details)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{name}.png")
    recent = recent_transitions(test, checkpoint)
    caption = ("the last updates before this checkpoint:\n" + "\n".join(recent)) if recent else ""
    title = f"{test.id}, {label(checkpoint)}\nexpected (top) and yours (bottom)"
    if marked:
        title += "; the cells that differ are outlined"
    render.draw_comparison(mdp, expected, actual, marked, title, caption, path)
    from autograder.report import output_mode

    os.chmod(path, output_mode())  # like the reports it goes with
    return path


def text_diff(test, details: dict) -> list[str]:
    """Expected and actual values side by side, as text grids (two decimals, the greedy
    action after each number), then the cells that differ beyond the tolerance."""
    from environments.text import values_grid

    mdp, checkpoint, expected, actual, marked = compare_tables(test, details)
    left = values_grid(mdp, expected["values"], expected["policy"], "expected").splitlines()
    right = values_grid(mdp, actual["values"], actual["policy"], "yours").splitlines()
    width = max(len(line) for line in left)
    lines = [f"{label(checkpoint)}:"]
    lines += [f"{a:<{width}}   {b}" for a, b in zip(left, right)]
    if marked:
        lines.append(differ_line(len(_mismatches(test, details)), marked))
    return lines


SHOWN_CELLS = 12


def differ_line(count: int, cells: list) -> str:
    """``13 differences, in 3 cells: (1, 1), (0, 1), (2, 1)``: the count the message gives
    (its first difference and the "N more"), then the cells, the message's first first."""
    shown = ", ".join(show_state(cell) for cell in cells[:SHOWN_CELLS])
    if len(cells) > SHOWN_CELLS:
        shown += f" and {plural(len(cells) - SHOWN_CELLS, 'more cell')}"
    return f"{plural(count, 'difference')}, in {plural(len(cells), 'cell')}: {shown}"
