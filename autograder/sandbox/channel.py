"""The framing of the messages between the grader and its worker: length-prefixed JSON
over a pair of pipes. What the messages hold is the kinds' business (values are encoded
with :mod:`autograder.protocol`); only inputs travel to the worker and only outputs come
back, never an expected value."""

from __future__ import annotations

import json
import struct

_HEADER = struct.Struct(">I")
MAX_MESSAGE = 64 * 1024 * 1024


class ChannelClosed(EOFError):
    pass


def encode(message) -> bytes:
    """``message`` framed: its length, then its JSON."""
    body = json.dumps(message, separators=(",", ":")).encode("utf-8")
    return _HEADER.pack(len(body)) + body


def send(stream, message) -> None:
    stream.write(encode(message))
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


# -- progress ---------------------------------------------------------------------------
# Between a request and its response the worker may send progress messages: the unit of
# work done so far ({"progress": {"done": 180, "total": 400, "unit": "episode"}}), or an
# agent file it starts or ends loading ({"progress": {"loading": "qlearningAgents"}},
# {"progress": {"loaded": ...}}). They come from the worker, where agent code runs, so
# they are the agent's word: the grader reads them with :func:`read_progress`, which
# keeps only numbers in range, a unit of its own list and a module name, and nothing of
# them can change a score (the progress line on a terminal, and which file was loading
# when a test ran out of time, are all they feed).
PROGRESS_UNITS = ("episode", "step", "action", "game", "iteration", "update", "state")
PROGRESS_EVERY_S = 0.25  # the worker sends at most this often
_MAX_COUNT = 10**9


def is_progress(message) -> bool:
    return isinstance(message, dict) and "progress" in message and "ok" not in message


def read_progress(message) -> dict | None:
    """The progress a message reports, checked, or None when it is not well formed."""
    inner = message.get("progress") if isinstance(message, dict) else None
    if not isinstance(inner, dict):
        return None
    for key in ("loading", "loaded"):
        name = inner.get(key)
        if name is not None:
            ok = isinstance(name, str) and name.isidentifier() and name.isascii()
            return {key: name} if ok and len(name) <= 40 else None
    done, total, unit = inner.get("done"), inner.get("total"), inner.get("unit")
    if not all(isinstance(n, int) and not isinstance(n, bool) for n in (done, total)):
        return None
    assert isinstance(done, int) and isinstance(total, int)  # for the type checker
    if not 0 <= done <= total <= _MAX_COUNT or unit not in PROGRESS_UNITS:
        return None
    return {"done": done, "total": total, "unit": unit}


def describe_progress(progress: dict) -> str:
    """A checked progress as a few words: ``episode 180 of 400``, ``loading analysis.py``."""
    if "loading" in progress:
        return f"loading {progress['loading']}.py"
    if "loaded" in progress:
        return ""
    return f"{progress['unit']} {progress['done']:,} of {progress['total']:,}"
