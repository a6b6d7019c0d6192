"""Messages between the grader and its worker: length-prefixed JSON over pipes.

Only inputs travel to the worker and only outputs come back; expected values never
cross. States travel as JSON (``[x, y]`` or a string) and are turned back into the
tuples agent code uses with :func:`decode_state`.
"""

from __future__ import annotations

import json
import math
import numbers
import struct

_HEADER = struct.Struct(">I")
MAX_MESSAGE = 64 * 1024 * 1024


class ChannelClosed(EOFError):
    pass


def send(stream, message) -> None:
    body = json.dumps(message, separators=(",", ":")).encode("utf-8")
    stream.write(_HEADER.pack(len(body)) + body)
    stream.flush()


def _read_exactly(stream, size: int) -> bytes:
    chunks = []
    while size:
        chunk = stream.read(size)
        if not chunk:
            raise ChannelClosed("the other side closed the channel")
        chunks.append(chunk)
        size -= len(chunk)
    return b"".join(chunks)


def receive(stream):
    (size,) = _HEADER.unpack(_read_exactly(stream, _HEADER.size))
    if size > MAX_MESSAGE:
        raise ValueError(f"message of {size} bytes is larger than the limit")
    return json.loads(_read_exactly(stream, size).decode("utf-8"))


# -- states and values -------------------------------------------------------------
def decode_state(state):
    """JSON state to the agent's: ``[x, y]`` becomes ``(x, y)``; strings stay."""
    if isinstance(state, list):
        return tuple(decode_state(part) for part in state)
    return state


def encode_state(state):
    """The agent's state to JSON: tuples become lists."""
    if isinstance(state, tuple):
        return [encode_state(part) for part in state]
    return state


def state_key(state):
    """A hashable key for a JSON state (lists become tuples)."""
    return decode_state(state)


def show_state(state) -> str:
    """A state as the student would write it: ``(0, 2)`` or ``TERMINAL_STATE``."""
    state = decode_state(state)
    return repr(state) if isinstance(state, tuple) else str(state)


def encode_number(value):
    """A number computed by agent code, made safe for JSON, or a note of what it was."""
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


def is_number(value) -> bool:
    return isinstance(value, float)


def describe_output(value) -> str:
    """How a decoded output reads in a message."""
    if isinstance(value, dict) and "__type__" in value:
        return f"{value['repr']} (a {value['__type__']}, not a number)"
    if isinstance(value, dict) and "__nonfinite__" in value:
        return value["__nonfinite__"]
    if isinstance(value, float):
        return format_number(value)
    return repr(value)


def format_number(value: float) -> str:
    return f"{value:.10g}"
