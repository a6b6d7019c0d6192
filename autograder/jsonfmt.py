"""JSON written for people to read and for diffs to be small: one entry per line.

Objects and arrays that fit on a line of ``width`` characters are written on one line;
larger ones are broken one item per line. Numbers use Python's shortest round-tripping
form, so the output is the same on every platform.
"""

from __future__ import annotations

import json


def dumps(value, width: int = 96) -> str:
    return _format(value, 0, width) + "\n"


def _format(value, indent: int, width: int) -> str:
    flat = json.dumps(value, separators=(", ", ": "), allow_nan=False)
    if len(flat) + indent <= width or not isinstance(value, (dict, list)) or not value:
        return flat
    pad = " " * (indent + 2)
    if isinstance(value, dict):
        items = [
            f"{pad}{json.dumps(key)}: {_format(item, indent + 2, width).lstrip()}"
            for key, item in value.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    items = [pad + _format(item, indent + 2, width) for item in value]
    return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"
