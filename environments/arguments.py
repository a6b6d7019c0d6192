"""What the runners share about their arguments: types (argparse ``type=``), each
refusing what the run cannot use with a sentence argparse shows after the flag's name
(exit 2); the check of output paths before a run; and writing the outputs after it."""

from __future__ import annotations

import argparse
import math
import os

# What --save and --plot can write (matplotlib picks the format by the extension), and
# --gif.
PICTURE_EXTENSIONS = (".png", ".svg", ".pdf", ".jpg", ".jpeg")
FILM_EXTENSIONS = (".gif",)


def whole(minimum: int):
    """A type: a whole number, ``minimum`` or more."""

    def whole_number(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, not {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be {minimum} or more, not {text!r}")
        return value

    return whole_number


def number(text: str) -> float:
    """A type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, not {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, not {text!r}")
    return value


def fraction(text: str) -> float:
    """A type: a number from 0 to 1 (a rate, a probability, a discount)."""
    value = number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a number from 0 to 1, not {text!r}")
    return value


def check_outputs(fail, outputs) -> None:
    """Call ``fail(message)`` for the first output path that cannot be written.

    ``outputs`` holds ``(flag, path, extensions)``; a path of None is skipped,
    ``extensions`` (lower case, with the dot) None accepts any name. Checked before a
    run, so that a bad path costs no time and leaves no other output behind."""
    seen: dict = {}
    for flag, path, extensions in outputs:
        if path is None:
            continue
        if not path:
            fail(f"{flag}: the path is empty")
        if os.path.isdir(path):
            fail(f"{flag} {path}: that is a folder; give the path of a file to write")
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            fail(f"{flag} {path}: there is no folder {folder}; create it first")
        if not os.access(folder, os.W_OK) or (
            os.path.exists(path) and not os.access(path, os.W_OK)
        ):
            fail(f"{flag} {path}: cannot be written (no permission)")
        if extensions is not None and os.path.splitext(path)[1].lower() not in extensions:
            names = ", ".join(extensions[:-1]) + " or " if len(extensions) > 1 else ""
            fail(f"{flag} {path}: give a name ending in {names}{extensions[-1]}")
        key = os.path.realpath(path)
        if key in seen:
            fail(f"{flag} {path}: {seen[key]} writes the same file")
        seen[key] = flag


class OutputFailed(Exception):
    """An output file that could not be written (not the agent's fault)."""


def write_outputs(outputs) -> None:
    """Write every output to a temporary file beside it, then rename them all into place:
    a failure leaves no output file, whole or partial."""
    temps = []
    try:
        for path, write, _ in outputs:
            folder, name = os.path.split(os.path.abspath(path))
            base, extension = os.path.splitext(name)
            # The extension stays last: matplotlib picks the picture format by it.
            temp = os.path.join(folder, f".{base}.{os.getpid()}.partial{extension}")
            temps.append(temp)
            try:
                write(temp)
            except OSError as error:
                raise OutputFailed(f"cannot write {path}: {error.strerror or error}") from None
        for (path, _, _), temp in zip(outputs, temps):
            os.replace(temp, path)
    finally:
        for temp in temps:
            if os.path.exists(temp):
                os.remove(temp)
