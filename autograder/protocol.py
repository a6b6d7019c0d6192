"""How values cross between the grader and its worker: JSON, with the agent's tuples,
odd numbers and odd actions made explicit. (The framing of the messages is
:mod:`autograder.sandbox.channel`; how values read in messages, :mod:`autograder.display`.)

States travel as JSON (``[x, y]`` or a string) and are turned back into the tuples agent
code uses with :func:`decode_state`; a number agent code computed travels as a float or,
when it is not a finite real number, as a note of what it was.
"""

from __future__ import annotations

import math
import numbers


def decode_state(state):
    """JSON state to the agent's: ``[x, y]`` becomes ``(x, y)``; strings stay. The result
    is hashable, so it also serves as a key."""
    if type(state) is list and len(state) == 2:  # the usual grid cell, without recursion
        x, y = state
        if type(x) is int and type(y) is int:
            return (x, y)
    if isinstance(state, list):
        return tuple(decode_state(part) for part in state)
    return state


def encode_state(state):
    """The agent's state to JSON: tuples become lists."""
    if type(state) is tuple and len(state) == 2:  # the usual grid cell, without recursion
        x, y = state
        if type(x) is int and type(y) is int:
            return [x, y]
    if isinstance(state, tuple):
        return [encode_state(part) for part in state]
    return state


def encode_number(value):
    """A number computed by agent code, made safe for JSON, or a note of what it was."""
    if type(value) is float and math.isfinite(value):  # the usual case, at once
        return value
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        try:
            number = float(value)
        except (TypeError, ValueError, OverflowError):
            pass
        else:
            if math.isfinite(number):
                return number
            return {"__nonfinite__": repr(number)}
    return {"__type__": type(value).__name__, "repr": _short_repr(value)}


def encode_action(value):
    if value is None or isinstance(value, str):
        return value
    return {"__type__": type(value).__name__, "repr": _short_repr(value)}


def _short_repr(value) -> str:
    try:
        text = repr(value)
    except Exception:  # a hostile __repr__
        text = f"<{type(value).__name__}>"
    return text if len(text) <= 80 else text[:77] + "..."
