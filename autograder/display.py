"""How states, numbers and agent outputs read in messages to the student."""

from __future__ import annotations

import re

from autograder.protocol import decode_state


def show_state(state) -> str:
    """A state as the student would write it: ``(0, 2)`` or ``TERMINAL_STATE``."""
    state = decode_state(state)
    return repr(state) if isinstance(state, tuple) else str(state)


def describe_output(value, expected: str = "a number") -> str:
    """How a decoded output reads in a message (``expected``: what it should have been,
    said of an object of another type)."""
    if isinstance(value, dict) and "__type__" in value:
        return f"{value['repr']} (a {value['__type__']}, not {expected})"
    if isinstance(value, dict) and "__nonfinite__" in value:
        return value["__nonfinite__"]
    if isinstance(value, float):
        return format_number(value)
    return repr(value)


def format_number(value: float) -> str:
    return f"{value:.10g}"


# Characters that could rewrite what a report shows (terminal escapes, carriage returns,
# NUL, which also breaks XML, bidirectional overrides, the private-use characters the
# text report marks its own colours with): shown as escapes instead. Newline and tab stay.
_HIDDEN = re.compile(
    "[\x00-\x08\x0b-\x1f\x7f-\x9f\u200b-\u200f\u202a-\u202e\u2060-\u206f\ufeff\ue000-\uf8ff\ufff9-\ufffb]"
)


def _escape(match: re.Match) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def printable(text) -> str:
    """``text`` safe to show in any report: control and formatting characters escaped
    (``\\x1b``, ``\\u202e``), lone surrogates (which no encoder accepts) replaced."""
    text = str(text)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        text = text.encode("utf-16", "surrogatepass").decode("utf-16", "replace")
    return _HIDDEN.sub(_escape, text)


def printable_tree(value):
    """A JSON-like value with :func:`printable` applied to every string in it."""
    if isinstance(value, str):
        return printable(value)
    if isinstance(value, list):
        return [printable_tree(item) for item in value]
    if isinstance(value, dict):
        return {printable(key): printable_tree(item) for key, item in value.items()}
    return value


def plural(count: int, word: str, words: str | None = None) -> str:
    """``1 point``, ``2 points``: the count and the word in the right number."""
    return f"{count} {word if count == 1 else (words or word + 's')}"
